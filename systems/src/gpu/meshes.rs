//! Mesh upload: vertex and index buffers per mesh asset, made again only when the asset's
//! version changes. Lines and points, stored in a [`Mesh`] as degenerate triangles, get
//! index buffers for wgpu's `LineList` (`[a, b]` per segment) and `PointList` (`[a]`).

use super::GpuContext;
use bytemuck::{Pod, Zeroable};
use glam::{Vec3, Vec4};
use limner_engine::{Assets, Handle, Mesh, Topology};
use std::collections::HashMap;
use wgpu::util::DeviceExt;

/// One vertex as the shader reads it.
#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
pub(super) struct GpuVertex {
    position: [f32; 3],
    normal: [f32; 3],
    uv: [f32; 2],
    /// Texture-coordinate set 1 (a copy of set 0 when the mesh has none, as `Mesh::uv_set`).
    uv1: [f32; 2],
    color: [f32; 4],
    /// Model-space tangent and handedness (zero when the mesh has none).
    tangent: [f32; 4],
    /// Flat shading: the triangle's centroid (the mesh is uploaded de-indexed); lines and
    /// points: the vertex position.
    centroid: [f32; 3],
}

/// The shader locations of [`GpuVertex`]'s fields.
pub(super) const VERTEX_ATTRIBUTES: [wgpu::VertexAttribute; 7] = wgpu::vertex_attr_array![
    0 => Float32x3, 1 => Float32x3, 2 => Float32x2, 3 => Float32x2, 4 => Float32x4,
    5 => Float32x4, 6 => Float32x3
];

/// The vertex buffer layout of [`GpuVertex`].
pub(super) fn vertex_layout() -> wgpu::VertexBufferLayout<'static> {
    wgpu::VertexBufferLayout {
        array_stride: std::mem::size_of::<GpuVertex>() as u64,
        step_mode: wgpu::VertexStepMode::Vertex,
        attributes: &VERTEX_ATTRIBUTES,
    }
}

/// A mesh as uploaded: the handle, and whether it is the de-indexed copy for flat shading.
pub(super) type MeshKey = (Handle<Mesh>, bool);

/// An uploaded mesh.
pub(super) struct GpuMesh {
    version: u32,
    pub(super) vertices: wgpu::Buffer,
    pub(super) indices: wgpu::Buffer,
    pub(super) index_count: u32,
}

/// Uploaded meshes, by [`MeshKey`].
#[derive(Default)]
pub(super) struct MeshCache {
    meshes: HashMap<MeshKey, GpuMesh>,
}

impl MeshCache {
    /// Uploads `mesh` under `key` unless the version uploaded is current.
    pub(super) fn ensure(&mut self, ctx: &GpuContext, key: MeshKey, mesh: &Mesh, version: u32) {
        if self.meshes.get(&key).is_none_or(|m| m.version != version) {
            self.meshes.insert(key, upload(ctx, mesh, key.1, version));
        }
    }

    /// Drops the uploads of meshes no longer in the store.
    pub(super) fn evict_removed(&mut self, meshes: &Assets<Mesh>) {
        self.meshes.retain(|key, _| meshes.contains(key.0));
    }

    /// Meshes held on the device.
    pub(super) fn len(&self) -> usize {
        self.meshes.len()
    }

    /// The uploaded mesh, if any.
    pub(super) fn get(&self, key: &MeshKey) -> Option<&GpuMesh> {
        self.meshes.get(key)
    }
}

fn upload(ctx: &GpuContext, mesh: &Mesh, flat: bool, version: u32) -> GpuMesh {
    let (vertices, indices) = mesh_data(mesh, flat);
    let buffer = |label, bytes: &[u8], empty: &'static [u8], usage| {
        ctx.device
            .create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some(label),
                contents: if bytes.is_empty() { empty } else { bytes },
                usage: usage | wgpu::BufferUsages::COPY_DST,
            })
    };
    GpuMesh {
        version,
        vertices: buffer(
            "limner vertices",
            bytemuck::cast_slice(&vertices),
            &[0; 64],
            wgpu::BufferUsages::VERTEX,
        ),
        indices: buffer(
            "limner indices",
            bytemuck::cast_slice(&indices),
            &[0; 16],
            wgpu::BufferUsages::INDEX,
        ),
        index_count: indices.len() as u32,
    }
}

/// The index list wgpu draws for `mesh`'s topology: the triangle list as it is, `[a, b]`
/// for each line triple `[a, b, b]`, `[a]` for each point triple `[a, a, a]`.
pub(super) fn primitive_indices(mesh: &Mesh) -> Vec<u32> {
    let triples = mesh.indices().chunks_exact(3);
    match mesh.topology() {
        Topology::Triangles => mesh.indices().to_vec(),
        Topology::Lines => triples.flat_map(|t| [t[0], t[1]]).collect(),
        Topology::Points => triples.map(|t| t[0]).collect(),
    }
}

/// Builds the vertex and index data of a mesh; `flat` (triangles only) de-indexes it so
/// every triangle has its own vertices carrying the face normal and centroid.
pub(super) fn mesh_data(mesh: &Mesh, flat: bool) -> (Vec<GpuVertex>, Vec<u32>) {
    let colors = mesh.colors();
    let tangents = mesh.tangents();
    let uv1 = mesh.uv_set(1);
    let vertex = |i: usize, normal: Vec3, centroid: Vec3| GpuVertex {
        position: mesh.positions()[i].to_array(),
        normal: normal.to_array(),
        uv: mesh.uvs()[i].to_array(),
        uv1: uv1[i].to_array(),
        color: colors.map_or([1.0; 4], |c| c[i].to_array()),
        tangent: tangents.map_or(Vec4::ZERO, |t| t[i]).to_array(),
        centroid: centroid.to_array(),
    };
    if mesh.topology() == Topology::Lines && mesh.line_width() > 1.0 {
        return wide_line_data(mesh, &vertex);
    }
    if !flat || mesh.topology() != Topology::Triangles {
        let vertices = (0..mesh.positions().len())
            .map(|i| vertex(i, mesh.normals()[i], mesh.positions()[i]))
            .collect();
        return (vertices, primitive_indices(mesh));
    }
    let p = mesh.positions();
    let mut vertices = Vec::with_capacity(mesh.indices().len());
    for tri in mesh.indices().chunks_exact(3) {
        let [a, b, c] = [tri[0], tri[1], tri[2]].map(|i| i as usize);
        let normal = (p[b] - p[a]).cross(p[c] - p[a]).normalize_or_zero();
        let centroid = (p[a] + p[b] + p[c]) / 3.0;
        vertices.extend([a, b, c].map(|i| vertex(i, normal, centroid)));
    }
    let indices = (0..vertices.len() as u32).collect();
    (vertices, indices)
}

/// Lines wider than a pixel: per segment `a → b` a quad of four vertices, the endpoints
/// twice each, that the vertex shader (`WIDE_LINES`) pushes half the width to either side
/// in screen space, as the CPU's quads (`projection/lines.rs`): each vertex's `tangent`
/// holds the segment's other endpoint and, in `w`, half the width signed by its side
/// (measured towards the other endpoint).
fn wide_line_data(
    mesh: &Mesh,
    vertex: &impl Fn(usize, Vec3, Vec3) -> GpuVertex,
) -> (Vec<GpuVertex>, Vec<u32>) {
    let half = 0.5 * mesh.line_width();
    let p = mesh.positions();
    let mut vertices = Vec::new();
    let mut indices = Vec::new();
    for t in mesh.indices().chunks_exact(3) {
        let (a, b) = (t[0] as usize, t[1] as usize);
        let first = vertices.len() as u32;
        // Seen from b the segment runs the other way: its sides swap.
        for (this, other, facing) in [(a, b, 1.0), (b, a, -1.0)] {
            for side in [1.0, -1.0] {
                let mut v = vertex(this, mesh.normals()[this], p[this]);
                v.tangent = p[other].extend(facing * side * half).to_array();
                vertices.push(v);
            }
        }
        // a₊ a₋ b₊ and a₋ b₋ b₊, the CPU's two triangles.
        indices.extend([first, first + 1, first + 2, first + 1, first + 3, first + 2]);
    }
    (vertices, indices)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lines_and_points_get_their_own_index_lists() {
        let p = vec![Vec3::ZERO, Vec3::X, Vec3::Y];
        let lines = Mesh::lines(p.clone(), &[0, 1, 1, 2]).unwrap();
        assert_eq!(primitive_indices(&lines), [0, 1, 1, 2]);
        let points = Mesh::points(p.clone(), &[2, 0]).unwrap();
        assert_eq!(primitive_indices(&points), [2, 0]);
        let tri = Mesh::new(p, vec![0, 1, 2]).unwrap();
        assert_eq!(primitive_indices(&tri), [0, 1, 2]);
        // Flat shading never de-indexes lines.
        assert_eq!(mesh_data(&lines, true).1, [0, 1, 1, 2]);
    }
}
