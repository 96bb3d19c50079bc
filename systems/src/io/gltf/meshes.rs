//! glTF mesh primitives to limner meshes: every accessor kind (through the `gltf` reader:
//! normalized integers, interleaved views, sparse substitutions), strips and fans turned
//! into lists, flat normals where a primitive has none, tangents where a normal map needs
//! them.

use super::scene_error;
use glam::{Vec2, Vec3, Vec4};
use gltf::mesh::Mode;
use limner_engine::{Mesh, Result};
use std::path::Path;

/// Checks that an accessor's elements (and its sparse parts) lie inside their buffer
/// views and the views inside their buffers, so that reading it can never run past the
/// data.
pub(crate) fn check_accessor(
    path: &Path,
    accessor: &gltf::Accessor,
    buffers: &[gltf::buffer::Data],
) -> Result<()> {
    let location = format!("accessors[{}]", accessor.index());
    let fail = |message: String| Err(scene_error(path, &location, message));
    // Every sum and product below is checked: the numbers come from the file, and an
    // overflow would wrap (release) or panic (debug) instead of failing the check.
    let view_fits = |view: &gltf::buffer::View, what: &str| -> std::result::Result<(), String> {
        let buffer_len = buffers.get(view.buffer().index()).map_or(0, |b| b.len());
        if view
            .offset()
            .checked_add(view.length())
            .is_none_or(|end| end > buffer_len)
        {
            return Err(format!(
                "{what}: bufferViews[{}] (offset {}, length {}) runs past buffers[{}] ({} bytes)",
                view.index(),
                view.offset(),
                view.length(),
                view.buffer().index(),
                buffer_len
            ));
        }
        Ok(())
    };
    let count = accessor.count();
    let limit = limner_engine::limits::MAX_ACCESSOR_ELEMENTS;
    if (count as u64) > limit {
        return fail(format!(
            "declares {count} elements, more than the limit of {limit}"
        ));
    }
    let size = accessor.size();
    if let Some(view) = accessor.view() {
        if let Err(m) = view_fits(&view, "data") {
            return fail(m);
        }
        let stride = view.stride().unwrap_or(size);
        if stride < size && view.stride().is_some() {
            return fail(format!(
                "byteStride {stride} is smaller than an element ({size} bytes)"
            ));
        }
        let end = match count {
            0 => Some(0),
            _ => stride
                .checked_mul(count - 1)
                .and_then(|n| n.checked_add(accessor.offset()))
                .and_then(|n| n.checked_add(size)),
        };
        if end.is_none_or(|end| end > view.length()) {
            return fail(format!(
                "{count} elements of {size} bytes (stride {stride}, offset {}) need more than the {} bytes of bufferViews[{}]",
                accessor.offset(),
                view.length(),
                view.index(),
            ));
        }
    }
    if let Some(sparse) = accessor.sparse() {
        let n = sparse.count();
        if n > count {
            return fail(format!(
                "sparse.count {n} exceeds the accessor's count {count}"
            ));
        }
        let indices = sparse.indices();
        let index_size = match indices.index_type() {
            gltf::accessor::sparse::IndexType::U8 => 1,
            gltf::accessor::sparse::IndexType::U16 => 2,
            gltf::accessor::sparse::IndexType::U32 => 4,
        };
        for (view, offset, elem, what) in [
            (
                indices.view(),
                indices.offset(),
                index_size,
                "sparse.indices",
            ),
            (
                sparse.values().view(),
                sparse.values().offset(),
                size,
                "sparse.values",
            ),
        ] {
            if let Err(m) = view_fits(&view, what) {
                return fail(m);
            }
            let end = elem.checked_mul(n).and_then(|b| b.checked_add(offset));
            if end.is_none_or(|end| end > view.length()) {
                return fail(format!(
                    "{what}: {n} entries of {elem} bytes at offset {offset} run past bufferViews[{}] ({} bytes)",
                    view.index(),
                    view.length()
                ));
            }
        }
    }
    Ok(())
}

/// Index lists for each topology, from a primitive's indices (or `0..count`).
fn triangle_list(mode: Mode, idx: &[u32]) -> Vec<u32> {
    match mode {
        Mode::TriangleStrip => (0..idx.len().saturating_sub(2))
            .flat_map(|i| {
                // Every other triangle of a strip flips its first two corners so that all
                // keep the strip's winding (glTF §3.7.2.1).
                if i % 2 == 0 {
                    [idx[i], idx[i + 1], idx[i + 2]]
                } else {
                    [idx[i + 1], idx[i], idx[i + 2]]
                }
            })
            .collect(),
        Mode::TriangleFan => (1..idx.len().saturating_sub(1))
            .flat_map(|i| [idx[i], idx[i + 1], idx[0]])
            .collect(),
        _ => idx[..idx.len() - idx.len() % 3].to_vec(),
    }
}

fn line_list(mode: Mode, idx: &[u32]) -> Vec<u32> {
    match mode {
        Mode::LineStrip | Mode::LineLoop => {
            let mut out: Vec<u32> = idx.windows(2).flat_map(|w| [w[0], w[1]]).collect();
            if mode == Mode::LineLoop && idx.len() > 2 {
                out.extend([idx[idx.len() - 1], idx[0]]);
            }
            out
        }
        _ => idx[..idx.len() - idx.len() % 2].to_vec(),
    }
}

/// One primitive as a limner mesh. `normal_map_uvs`: the uv set of its material's normal
/// map, if it has one (tangents are generated from it when the file gives none).
pub(crate) fn primitive_mesh(
    path: &Path,
    mesh_index: usize,
    primitive: &gltf::Primitive,
    buffers: &[gltf::buffer::Data],
    normal_map_uvs: Option<u32>,
) -> Result<Mesh> {
    let location = format!("meshes[{mesh_index}].primitives[{}]", primitive.index());
    let at = |what: &str| format!("{location}.{what}");
    let reader = primitive.reader(|b| buffers.get(b.index()).map(|d| &d.0[..]));
    let positions: Vec<Vec3> = reader
        .read_positions()
        .ok_or_else(|| {
            scene_error(
                path,
                at("attributes"),
                "primitive has no POSITION attribute",
            )
        })?
        .map(Vec3::from)
        .collect();
    let count = positions.len();
    use gltf::mesh::util::ReadIndices;
    // The largest value of the index type is the primitive-restart marker, which glTF forbids.
    let (indices, restart): (Vec<u32>, u32) = match reader.read_indices() {
        Some(ReadIndices::U8(i)) => (i.map(u32::from).collect(), u32::from(u8::MAX)),
        Some(ReadIndices::U16(i)) => (i.map(u32::from).collect(), u32::from(u16::MAX)),
        Some(ReadIndices::U32(i)) => (i.collect(), u32::MAX),
        None => ((0..count as u32).collect(), u32::MAX),
    };
    if let Some(bad) = indices.iter().position(|&i| i == restart) {
        return Err(scene_error(
            path,
            at("indices"),
            format!(
                "index [{bad}] is {restart}, the primitive-restart value, which glTF does not allow"
            ),
        ));
    }
    if let Some(bad) = indices.iter().position(|&i| i as usize >= count) {
        return Err(scene_error(
            path,
            at("indices"),
            format!(
                "index [{bad}] = {} is out of range: the primitive has {count} vertices",
                indices[bad]
            ),
        ));
    }
    let mode = primitive.mode();
    let to_scene = |what: &str| {
        let location = at(what);
        move |e: limner_engine::LimnerError| scene_error(path, location.clone(), e.to_string())
    };
    let mut mesh = match mode {
        Mode::Points => Mesh::points(positions, &indices),
        Mode::Lines | Mode::LineStrip | Mode::LineLoop => {
            Mesh::lines(positions, &line_list(mode, &indices))
        }
        Mode::Triangles | Mode::TriangleStrip | Mode::TriangleFan => {
            Mesh::new(positions, triangle_list(mode, &indices))
        }
    }
    .map_err(to_scene("indices"))?;
    let normals = reader
        .read_normals()
        .map(|n| n.map(Vec3::from).collect::<Vec<_>>());
    if let Some(normals) = &normals {
        mesh = mesh
            .with_normals(normals.clone())
            .map_err(to_scene("attributes.NORMAL"))?;
    }
    if let Some(uvs) = reader.read_tex_coords(0) {
        let uvs = uvs.into_f32().map(Vec2::from).collect();
        mesh = mesh
            .with_uvs(uvs)
            .map_err(to_scene("attributes.TEXCOORD_0"))?;
    }
    if let Some(uvs) = reader.read_tex_coords(1) {
        let uvs = uvs.into_f32().map(Vec2::from).collect();
        mesh = mesh
            .with_uvs1(uvs)
            .map_err(to_scene("attributes.TEXCOORD_1"))?;
    }
    if let Some(colors) = reader.read_colors(0) {
        let colors = colors.into_rgba_f32().map(Vec4::from).collect();
        mesh = mesh
            .with_colors(colors)
            .map_err(to_scene("attributes.COLOR_0"))?;
    }
    let tangents = reader
        .read_tangents()
        .map(|t| t.map(Vec4::from).collect::<Vec<_>>());
    if let Some(tangents) = tangents.clone() {
        mesh = mesh
            .with_tangents(tangents)
            .map_err(to_scene("attributes.TANGENT"))?;
    }
    if let (Some(joints), Some(weights)) = (reader.read_joints(0), reader.read_weights(0)) {
        let joints = joints.into_u16().collect();
        let weights = weights.into_f32().map(Vec4::from).collect();
        mesh = mesh
            .with_skin_weights(joints, weights)
            .map_err(to_scene("attributes.JOINTS_0"))?;
    }
    let triangles = matches!(
        mode,
        Mode::Triangles | Mode::TriangleStrip | Mode::TriangleFan
    );
    // glTF: without normals, flat normals (each triangle its own face normal).
    if triangles && normals.is_none() {
        mesh = mesh.unwelded();
    }
    if let (true, Some(set), None) = (triangles, normal_map_uvs, &tangents) {
        mesh = mesh.with_generated_tangents(set);
    }
    Ok(mesh)
}
