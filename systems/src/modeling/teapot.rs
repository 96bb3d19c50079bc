//! The Utah teapot: Martin Newell's 32 bicubic Bézier patches (University of Utah, 1975),
//! embedded from `systems/assets/teapot/` (see its `LICENSE.txt`), so that
//! `shapes::teapot` works from any directory.
//!
//! The file lists 306 control points once and each patch as 16 indices into them, so patches
//! that share an edge share its four control points; `BezierPatch::grid_point` evaluates
//! such an edge identically from both patches, which keeps the mesh free of cracks. The
//! data is z-up; limner is y-up, so `(x, y, z)` becomes `(x, z, −y)` (a rotation, exact in
//! floating point). The lid's apex and the bottom's centre are collapsed control rows
//! (poles); their normals are the limits from inside and their degenerate triangles are
//! dropped.

use super::surfaces::BezierPatch;
use super::tessellate::MeshBuilder;
use glam::Vec3;
use limner_engine::Mesh;
use limner_engine::error::{LimnerError, Result};
use std::path::PathBuf;

/// Newell's patch file: the patch count, 32 lines of 16 one-based indices, the vertex
/// count, then one `x,y,z` line per vertex.
const TEAPOT: &str = include_str!("../../assets/teapot/teapot");

/// The teapot's control data: 32 patches of 16 indices (zero-based, row-major as in the
/// file) into `vertices` (already turned y-up).
#[derive(Debug, Clone, PartialEq)]
pub struct TeapotData {
    /// Per patch, its 4 × 4 control points as indices into `vertices`.
    pub patches: Vec<[usize; 16]>,
    /// The control points, y up.
    pub vertices: Vec<Vec3>,
}

fn parse_error(line: usize, message: String) -> LimnerError {
    LimnerError::Scene {
        path: PathBuf::from("systems/assets/teapot/teapot (embedded)"),
        location: format!("line {}", line + 1),
        message,
    }
}

/// Parses the embedded patch file.
pub fn teapot_data() -> Result<TeapotData> {
    let mut lines = TEAPOT
        .lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty());
    let mut next = |what: &str| {
        lines
            .next()
            .ok_or_else(|| parse_error(usize::MAX - 1, format!("missing {what}")))
    };
    let count = |(n, l): (usize, &str)| {
        l.trim()
            .parse::<usize>()
            .map_err(|e| parse_error(n, format!("not a count: {e}")))
    };
    let patch_count = count(next("the patch count")?)?;
    let mut patches = Vec::with_capacity(patch_count);
    for _ in 0..patch_count {
        let (n, l) = next("a patch")?;
        let idx: Vec<usize> = l
            .split(',')
            .map(|s| s.trim().parse::<usize>())
            .collect::<std::result::Result<_, _>>()
            .map_err(|e| parse_error(n, format!("bad index: {e}")))?;
        let arr: [usize; 16] = idx
            .try_into()
            .map_err(|v: Vec<usize>| parse_error(n, format!("{} indices, expected 16", v.len())))?;
        if arr.contains(&0) {
            return Err(parse_error(n, "indices are one-based".into()));
        }
        patches.push(arr.map(|i| i - 1));
    }
    let vertex_count = count(next("the vertex count")?)?;
    let mut vertices = Vec::with_capacity(vertex_count);
    for _ in 0..vertex_count {
        let (n, l) = next("a vertex")?;
        let c: Vec<f32> = l
            .split(',')
            .map(|s| s.trim().parse::<f32>())
            .collect::<std::result::Result<_, _>>()
            .map_err(|e| parse_error(n, format!("bad coordinate: {e}")))?;
        let [x, y, z]: [f32; 3] = c
            .try_into()
            .map_err(|_| parse_error(n, "expected x,y,z".into()))?;
        vertices.push(Vec3::new(x, z, -y));
    }
    if let Some(bad) = patches.iter().flatten().find(|&&i| i >= vertices.len()) {
        return Err(parse_error(0, format!("index {} out of range", bad + 1)));
    }
    Ok(TeapotData { patches, vertices })
}

/// The 32 patches, oriented so that `S_u × S_v` points out of the teapot (the file's
/// rows run along v in limner's convention, so each patch is transposed).
pub fn teapot_patches() -> Result<Vec<BezierPatch>> {
    let data = teapot_data()?;
    data.patches
        .iter()
        .map(|idx| {
            let points = idx.map(|i| data.vertices[i]);
            Ok(BezierPatch::bicubic(&points)?.transposed())
        })
        .collect()
}

/// The teapot as one mesh: each patch a `resolution × resolution` grid of quads (two
/// triangles each, in patch order; those collapsed at the lid's and the bottom's poles
/// dropped), with normals from the patch derivatives. `resolution` in `1..=256`. About
/// 3.2 units tall, spout along +X.
pub fn teapot(resolution: u32) -> Result<Mesh> {
    if !(1..=256).contains(&resolution) {
        return Err(LimnerError::InvalidParameter {
            name: "resolution",
            value: resolution.to_string(),
            expected: "quads per patch side in 1..=256",
        });
    }
    let mut b = MeshBuilder::default();
    for patch in teapot_patches()? {
        b.append_grid(&patch, resolution, resolution);
    }
    b.build()
}
