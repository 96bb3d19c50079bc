//! Stage **Projection**: visible meshes to a screen-space triangle stream. Vertices are
//! transformed once per frame (world space for shading, clip space for rasterizing); each
//! triangle is clipped in homogeneous coordinates against the near and far planes and the
//! guard band, back faces are culled, and the perspective divide and viewport transform
//! give 24.8 fixed-point pixel positions.

pub mod clip;
mod lines;
pub mod shadows;
mod vertices;

use bevy_ecs::prelude::*;
use clip::{ClipPlane, ClipVertex, Polygon};
use glam::{Mat4, Vec3, Vec4};
use limner_engine::camera::Viewport;
use limner_engine::pipeline::{
    ActiveView, Corners, DrawEntry, DrawRecord, DrawTable, FrameErrors, ProjectedGeometry,
    RenderStats, SUBPIXEL_ONE, ScreenTriangle, TriangleSource, VisibleSet, normal_matrix,
};
use limner_engine::{Assets, Material, Mesh, Profiler, Stage, Texture, Topology, WorkerPool};
use rayon::prelude::*;

/// How far (in pixels) beyond each side of the viewport triangles may reach before they
/// are clipped at the sides. Inside it, the rasterizer's scissor does the work more cheaply;
/// the bound keeps fixed-point coordinates and edge-function products in range.
pub const GUARD_BAND_PIXELS: f32 = 8192.0;

/// The guard band as a multiple of `w` in clip space, for x and y.
fn guard_band(viewport: &Viewport) -> (f32, f32) {
    let gx = 1.0 + 2.0 * GUARD_BAND_PIXELS / viewport.width as f32;
    let gy = 1.0 + 2.0 * GUARD_BAND_PIXELS / viewport.height as f32;
    (gx, gy)
}

/// Placeholder entries while the frame's arrays are resized (all are overwritten).
const UNUSED_TRIANGLE: ScreenTriangle = ScreenTriangle {
    x: [0; 3],
    y: [0; 3],
    z: [0.0; 3],
    inv_w: [0.0; 3],
};
const UNUSED_SOURCE: TriangleSource = TriangleSource {
    draw: 0,
    triangle: 0,
    vertices: [0; 3],
    corners: Corners::Same,
    back_facing: false,
};

/// A vertex on screen: 24.8 fixed-point pixel coordinates (y down), depth and `1/w`.
pub(crate) type ScreenVertex = ([i32; 2], f32, f32);

/// Clip-space position to 24.8 fixed-point pixel coordinates (y down), depth and `1/w`.
fn to_screen(p: Vec4, viewport: &Viewport) -> ScreenVertex {
    ScreenMap::of(viewport).to_screen(p)
}

/// The viewport as floats, converted once (`u32` to `f32` is several instructions on x86).
#[derive(Debug, Clone, Copy)]
struct ScreenMap {
    x: f32,
    y: f32,
    width: f32,
    height: f32,
}

impl ScreenMap {
    fn of(viewport: &Viewport) -> Self {
        Self {
            x: viewport.x as f32,
            y: viewport.y as f32,
            width: viewport.width as f32,
            height: viewport.height as f32,
        }
    }

    /// Clip-space position to 24.8 fixed-point pixel coordinates (y down), depth and `1/w`.
    #[inline]
    fn to_screen(self, p: Vec4) -> ScreenVertex {
        let inv_w = 1.0 / p.w;
        let ndc = p.truncate() * inv_w;
        let sx = self.x + (ndc.x + 1.0) * 0.5 * self.width;
        let sy = self.y + (1.0 - ndc.y) * 0.5 * self.height;
        let fixed = |v: f32| round_to_i32(v * SUBPIXEL_ONE as f32);
        ([fixed(sx), fixed(sy)], ndc.z.clamp(0.0, 1.0), inv_w)
    }
}

/// `v.round() as i32` (half away from zero) without libm's `roundf`, which is a function
/// call per coordinate on the baseline x86-64 target. Exact: below 2²³ the fraction
/// `v − trunc(v)` is computed without rounding, and above it every `f32` is whole.
#[inline]
pub fn round_to_i32(v: f32) -> i32 {
    let whole = v as i32; // toward zero, saturating; NaN gives 0 like `round`
    let fraction = v - whole as f32;
    whole
        .saturating_add(i32::from(fraction >= 0.5))
        .saturating_sub(i32::from(fraction <= -0.5))
}

/// Twice the signed area of a fixed-point triangle, in y-down screen coordinates. Negative
/// for triangles that are counter-clockwise in NDC (front faces).
pub fn signed_area2(x: [i32; 3], y: [i32; 3]) -> i64 {
    let (x0, y0) = (i64::from(x[0]), i64::from(y[0]));
    (i64::from(x[1]) - x0) * (i64::from(y[2]) - y0)
        - (i64::from(x[2]) - x0) * (i64::from(y[1]) - y0)
}

/// Bit per plane that a clip-space point is outside of: the real frustum sides (for trivial
/// rejection) and near/far (which are clipped).
fn outcode(p: Vec4) -> u8 {
    (u8::from(p.x < -p.w))
        | (u8::from(p.x > p.w) << 1)
        | (u8::from(p.y < -p.w) << 2)
        | (u8::from(p.y > p.w) << 3)
        | (u8::from(p.z < 0.0) << 4)
        | (u8::from(p.z > p.w) << 5)
}

/// What one triangle became.
enum Fate {
    Outside,
    Degenerate,
    BackFace,
    Emitted { clipped: bool },
}

/// Screen triangles with their sources and the weights of the clipped ones.
#[derive(Default)]
pub(crate) struct Stream {
    triangles: Vec<ScreenTriangle>,
    sources: Vec<TriangleSource>,
    clip_weights: Vec<[Vec3; 3]>,
}

impl Stream {
    fn clear(&mut self) {
        self.triangles.clear();
        self.sources.clear();
        self.clip_weights.clear();
    }
}

/// What projecting one draw produced, kept between frames so its vectors are reused.
#[derive(Default)]
pub struct DrawOutput {
    clip: Vec<Vec4>,
    /// Per vertex inside every clip plane: its outcode and screen position, converted
    /// once for all the triangles that share it.
    screen: Vec<Option<(u8, ScreenVertex)>>,
    stream: Stream,
    counts: Counts,
}

/// Per-draw triangle counters, added into `RenderStats`.
#[derive(Default, Clone, Copy)]
struct Counts {
    outside: u64,
    degenerate: u64,
    backface: u64,
    clipped: u64,
}

/// A draw that passed validation, with where its vertices go.
struct Job<'a> {
    mesh: &'a Mesh,
    world: glam::Affine3A,
    key: TriangleKey,
}

/// Reusable per-frame scratch memory: one output per draw, and the allocations of the
/// frame's job lists (empty between frames, see [`crate::recycle`]).
#[derive(Default)]
pub struct ProjectionScratch {
    outputs: Vec<DrawOutput>,
    jobs: Vec<Job<'static>>,
    slices: Vec<VertexSlices<'static>>,
    pieces: Vec<Piece<'static>>,
}

/// One draw's world-space positions and normals.
type VertexSlices<'a> = (&'a mut [Vec3], &'a mut [Vec3]);

/// One draw's output and its part of the merged stream (triangles, sources, the first of
/// its clipped weights).
type Piece<'a> = (
    &'a DrawOutput,
    &'a mut [ScreenTriangle],
    &'a mut [TriangleSource],
    u32,
);

/// Projects every visible draw into [`ProjectedGeometry`], draws in parallel; the results
/// are concatenated in draw order, so the stream does not depend on the thread count.
#[allow(clippy::too_many_arguments)]
pub fn project_triangles(
    pool: Res<WorkerPool>,
    profiler: Res<Profiler>,
    view: Res<ActiveView>,
    visible: Res<VisibleSet>,
    meshes: Res<Assets<Mesh>>,
    materials: Res<Assets<Material>>,
    textures: Res<Assets<Texture>>,
    mut out: ResMut<ProjectedGeometry>,
    mut table: ResMut<DrawTable>,
    mut stats: ResMut<RenderStats>,
    mut errors: ResMut<FrameErrors>,
    mut scratch: Local<ProjectionScratch>,
) {
    let out = &mut *out;
    out.draws.clear();
    table.draws.clear();
    out.clip_weights.clear();
    // The vertex, triangle and source arrays keep last frame's length: the loops below
    // overwrite every entry, so they only grow or shrink by the difference (no serial fill).
    let Some(view) = view.0 else {
        out.world_positions.clear();
        out.world_normals.clear();
        out.triangles.clear();
        out.sources.clear();
        return;
    };
    let guard = guard_band(&view.viewport);

    let scratch = &mut *scratch;
    // Validate the draws and lay out their vertices (sequential, cheap).
    let mut jobs: Vec<Job<'_>> = crate::recycle::recycle(std::mem::take(&mut scratch.jobs));
    let mut vertex_count = 0usize;
    for draw in &visible.draws {
        let Some(mesh) = meshes.get(draw.mesh) else {
            continue; // reported by the Transform stage
        };
        let material = match draw
            .material
            .map(|h| materials.require(h, "material", draw.entity))
            .map(|m| m.and_then(|m| m.validate().map(|()| m)))
        {
            None => &*crate::surface::DEFAULT_MATERIAL,
            Some(Ok(m)) => m,
            Some(Err(e)) => {
                errors.push(e);
                continue;
            }
        };
        let double_sided = material.double_sided;
        if !draw.world.is_finite() {
            continue; // reported by the Transform stage
        }
        table.draws.push(DrawEntry {
            mesh: draw.mesh,
            material: resolved_material(material, &textures, draw.entity, &mut errors),
        });
        let mirrored = draw.world.matrix3.determinant() < 0.0;
        let draw_index = out.draws.len() as u32;
        out.draws.push(DrawRecord {
            entity: draw.entity,
            mesh: draw.mesh,
            first_vertex: vertex_count as u32,
            mirrored,
            world: draw.world,
        });
        vertex_count += mesh.positions().len();
        stats.triangles_in += mesh.triangle_count() as u64;
        jobs.push(Job {
            mesh,
            world: draw.world,
            key: TriangleKey {
                draw: draw_index,
                triangle: 0,
                vertices: [0; 3],
                double_sided,
                mirrored,
                faceless: mesh.topology() != Topology::Triangles,
            },
        });
    }
    // The frame's arrays are sized from these counts: refuse absurd ones before that.
    let submitted: u64 = jobs.iter().map(|j| j.mesh.triangle_count() as u64).sum();
    if let Err(e) = limner_engine::limits::check_triangles(submitted) {
        errors.push(e);
        jobs.clear();
        vertex_count = 0;
        out.draws.clear();
        table.draws.clear();
    }
    out.world_positions.resize(vertex_count, Vec3::ZERO);
    out.world_normals.resize(vertex_count, Vec3::ZERO);
    if scratch.outputs.len() < jobs.len() {
        scratch.outputs.resize_with(jobs.len(), DrawOutput::default);
    }

    // Each draw's slice of the world-space vertex arrays.
    let mut positions = out.world_positions.as_mut_slice();
    let mut normals = out.world_normals.as_mut_slice();
    let mut slices: Vec<VertexSlices<'_>> =
        crate::recycle::recycle(std::mem::take(&mut scratch.slices));
    for job in &jobs {
        let n = job.mesh.positions().len();
        let (p, rest_p) = positions.split_at_mut(n);
        let (q, rest_q) = normals.split_at_mut(n);
        (positions, normals) = (rest_p, rest_q);
        slices.push((p, q));
    }
    let view_projection = view.view_projection;
    let viewport = view.viewport;
    // One hand-over to the workers: projection, then the merge of its streams.
    pool.install(|| {
        jobs.par_iter()
            .zip(slices.par_iter_mut())
            .zip(scratch.outputs.par_iter_mut())
            .for_each(|((job, (world_positions, world_normals)), output)| {
                let _timing = profiler.task(Stage::Projection);
                project_draw(
                    job,
                    world_positions,
                    world_normals,
                    output,
                    &view_projection,
                    &viewport,
                    guard,
                );
            });
        // Concatenate the per-draw streams in draw order, in parallel: each draw copies into its
        // own slice of the frame's arrays. Clipped weights are numbered per draw and renumbered.
        let outputs = &scratch.outputs[..jobs.len()];
        let total: usize = outputs.iter().map(|o| o.stream.triangles.len()).sum();
        out.triangles.resize(total, UNUSED_TRIANGLE);
        out.sources.resize(total, UNUSED_SOURCE);
        let mut pieces: Vec<Piece<'_>> =
            crate::recycle::recycle(std::mem::take(&mut scratch.pieces));
        let (mut triangles, mut sources) =
            (out.triangles.as_mut_slice(), out.sources.as_mut_slice());
        for output in outputs {
            let n = output.stream.triangles.len();
            let (t, rest_t) = triangles.split_at_mut(n);
            let (s, rest_s) = sources.split_at_mut(n);
            (triangles, sources) = (rest_t, rest_s);
            pieces.push((output, t, s, out.clip_weights.len() as u32));
            out.clip_weights
                .extend_from_slice(&output.stream.clip_weights);
            let c = output.counts;
            stats.triangles_outside += c.outside;
            stats.triangles_degenerate += c.degenerate;
            stats.triangles_backface_culled += c.backface;
            stats.triangles_clipped += c.clipped;
        }
        pieces
            .par_iter_mut()
            .for_each(|(output, triangles, sources, base)| {
                let (stream, base) = (&output.stream, *base);
                crate::streaming::copy_triangles(triangles, &stream.triangles);
                for (to, from) in sources.iter_mut().zip(&stream.sources) {
                    *to = match from.corners {
                        Corners::Clipped(i) => TriangleSource {
                            corners: Corners::Clipped(base + i),
                            ..*from
                        },
                        _ => *from,
                    };
                }
            });
        scratch.pieces = crate::recycle::recycle(pieces);
    });
    scratch.slices = crate::recycle::recycle(slices);
    scratch.jobs = crate::recycle::recycle(jobs);
    stats.triangles_rasterized += out.triangles.len() as u64;
}

/// A copy of `material` whose texture slots all hold textures that exist: a dangling slot
/// is emptied and reported (the draw is then drawn as if it had no such texture).
fn resolved_material(
    material: &Material,
    textures: &Assets<Texture>,
    entity: Entity,
    errors: &mut FrameErrors,
) -> Material {
    let mut resolved = material.clone();
    for slot in [
        &mut resolved.base_color_texture,
        &mut resolved.metallic_roughness_texture,
        &mut resolved.normal_texture,
        &mut resolved.occlusion_texture,
        &mut resolved.emissive_texture,
    ] {
        if let Some(s) = slot
            && let Err(e) = textures.require(s.texture, "texture", entity)
        {
            errors.push(e);
            *slot = None;
        }
    }
    resolved
}

/// Transforms one draw's vertices once (world space for shading, clip space for
/// rasterizing) and projects its triangles.
fn project_draw(
    job: &Job<'_>,
    world_positions: &mut [Vec3],
    world_normals: &mut [Vec3],
    output: &mut DrawOutput,
    view_projection: &Mat4,
    viewport: &Viewport,
    guard: (f32, f32),
) {
    let mesh = job.mesh;
    let normal_matrix = normal_matrix(&job.world);
    output.clip.clear();
    output.screen.clear();
    output.stream.clear();
    output.counts = Counts::default();
    let planes = clip_planes(guard);
    let transform = vertices::VertexTransform {
        world: &job.world,
        normal_matrix: &normal_matrix,
        view_projection,
        screen: ScreenMap::of(viewport),
        guard,
    };
    transform.transform_all(
        (mesh.positions(), mesh.normals()),
        (world_positions, world_normals),
        &mut output.clip,
        &mut output.screen,
    );
    let topology = mesh.topology();
    for (t, tri) in mesh.indices().chunks_exact(3).enumerate() {
        let key = TriangleKey {
            triangle: t as u32,
            vertices: [tri[0], tri[1], tri[2]],
            ..job.key
        };
        let stream = &mut output.stream;
        let (i0, i1, i2) = (tri[0] as usize, tri[1] as usize, tri[2] as usize);
        let screen = (output.screen[i0], output.screen[i1], output.screen[i2]);
        let fate = match (topology, screen) {
            // Needs no clipping: what `project_one` does, from the converted vertices.
            (Topology::Triangles, (Some(a), Some(b), Some(c))) => {
                if a.0 & b.0 & c.0 != 0 {
                    Fate::Outside
                } else {
                    emit([a.1, b.1, c.1], None, key, stream, false)
                }
            }
            _ => {
                let clip = &output.clip;
                let corners = [clip[i0], clip[i1], clip[i2]];
                let kind = (topology, mesh.line_width());
                project_corners(kind, corners, key, viewport, guard, &planes, stream)
            }
        };
        match fate {
            Fate::Outside => output.counts.outside += 1,
            Fate::Degenerate => output.counts.degenerate += 1,
            Fate::BackFace => output.counts.backface += 1,
            Fate::Emitted { clipped } => output.counts.clipped += u64::from(clipped),
        }
    }
}

/// Projects one primitive of a mesh (of this topology and line width) from its clip-space
/// corners.
fn project_corners(
    (topology, line_width): (Topology, f32),
    corners: [Vec4; 3],
    key: TriangleKey,
    viewport: &Viewport,
    guard: (f32, f32),
    planes: &[ClipPlane; 6],
    stream: &mut Stream,
) -> Fate {
    match topology {
        Topology::Triangles => project_one(corners, key, viewport, guard, stream),
        Topology::Lines => {
            let segment = [corners[0], corners[1]];
            lines::project_segment(segment, line_width, key, viewport, planes, stream)
        }
        Topology::Points => lines::project_point(corners[0], key, viewport, planes, stream),
    }
}

/// Which triangle is being projected, and how its facing is judged.
#[derive(Clone, Copy)]
struct TriangleKey {
    draw: u32,
    triangle: u32,
    /// The triangle's vertex indices in its mesh.
    vertices: [u32; 3],
    /// Keep back faces (the material is double-sided).
    double_sided: bool,
    /// The world matrix mirrors (negative determinant), which reverses the winding.
    mirrored: bool,
    /// Lines and points: their screen rectangles have no front or back (never culled,
    /// normals never flipped).
    faceless: bool,
}

/// The planes triangles are clipped against: near, far and the guard band.
fn clip_planes((gx, gy): (f32, f32)) -> [ClipPlane; 6] {
    [
        ClipPlane::Near,
        ClipPlane::Far,
        ClipPlane::Left(gx),
        ClipPlane::Right(gx),
        ClipPlane::Bottom(gy),
        ClipPlane::Top(gy),
    ]
}

/// A triangle clipped (Sutherland–Hodgman) against each of `planes` that a vertex is
/// outside of; each vertex keeps its weights over the three corners.
fn clip_triangle(corners: [Vec4; 3], planes: &[ClipPlane; 6]) -> Polygon {
    let identity = [Vec3::X, Vec3::Y, Vec3::Z];
    let mut polygon = Polygon::triangle([0, 1, 2].map(|i| ClipVertex {
        position: corners[i],
        weights: identity[i],
    }));
    for &plane in planes {
        if polygon
            .vertices()
            .iter()
            .any(|v| plane.distance(v.position) < 0.0)
        {
            polygon = polygon.clip(plane);
        }
    }
    polygon
}

fn project_one(
    corners: [Vec4; 3],
    key: TriangleKey,
    viewport: &Viewport,
    (gx, gy): (f32, f32),
    stream: &mut Stream,
) -> Fate {
    if !corners.iter().all(|c| c.is_finite()) {
        return Fate::Outside; // coordinates beyond f32 range: nothing sensible to draw
    }
    let codes = corners.map(outcode);
    if codes[0] & codes[1] & codes[2] != 0 {
        return Fate::Outside; // all three beyond the same plane
    }
    let planes = clip_planes((gx, gy));
    let needs = |plane: ClipPlane| corners.iter().any(|&c| plane.distance(c) < 0.0);
    if !planes.iter().any(|&p| needs(p)) {
        let screen = corners.map(|c| to_screen(c, viewport));
        return emit(screen, None, key, stream, false);
    }
    let polygon = clip_triangle(corners, &planes);
    let vs = polygon.vertices();
    if vs.len() < 3 {
        return Fate::Outside;
    }
    // Fan-triangulate the clipped convex polygon; all pieces share the source's facing.
    let mut fate = Fate::Outside;
    for i in 1..vs.len() - 1 {
        let pick = [vs[0], vs[i], vs[i + 1]];
        let screen = pick.map(|v| to_screen(v.position, viewport));
        let piece = emit(screen, Some(pick.map(|v| v.weights)), key, stream, true);
        if !matches!(fate, Fate::Emitted { .. }) {
            fate = piece;
        }
    }
    fate
}

/// Culls back faces and degenerate triangles, orders the vertices so the signed area is
/// positive (what the rasterizer expects) and appends the triangle. `weights` are the screen
/// vertices' weights over the source triangle's vertices, `None` when they are those
/// vertices themselves. Inlined into every caller: as a call per triangle, with its
/// 48 bytes of vertices passed by value, it cost 10 % of Projection.
#[inline(always)]
fn emit(
    screen: [([i32; 2], f32, f32); 3],
    weights: Option<[Vec3; 3]>,
    key: TriangleKey,
    stream: &mut Stream,
    clipped: bool,
) -> Fate {
    let mut s = screen;
    let area = signed_area2(s.map(|v| v.0[0]), s.map(|v| v.0[1]));
    if area == 0 {
        return Fate::Degenerate; // edge-on: covers no pixel center
    }
    let back_facing = !key.faceless && (area > 0) != key.mirrored;
    if back_facing && !key.double_sided {
        return Fate::BackFace;
    }
    let swapped = area < 0;
    if swapped {
        s.swap(1, 2);
    }
    stream.triangles.push(ScreenTriangle {
        x: s.map(|v| v.0[0]),
        y: s.map(|v| v.0[1]),
        z: s.map(|v| v.1),
        inv_w: s.map(|v| v.2),
    });
    let corners = match weights {
        None if swapped => Corners::Swapped,
        None => Corners::Same,
        Some(mut weights) => {
            if swapped {
                weights.swap(1, 2);
            }
            match weights {
                [Vec3::X, Vec3::Y, Vec3::Z] => Corners::Same,
                [Vec3::X, Vec3::Z, Vec3::Y] => Corners::Swapped,
                _ => {
                    stream.clip_weights.push(weights);
                    Corners::Clipped(stream.clip_weights.len() as u32 - 1)
                }
            }
        }
    };
    stream.sources.push(TriangleSource {
        draw: key.draw,
        triangle: key.triangle,
        vertices: key.vertices,
        corners,
        back_facing,
    });
    Fate::Emitted { clipped }
}

#[cfg(test)]
mod tests {
    use super::round_to_i32;

    #[test]
    fn rounding_matches_the_standard_library() {
        let special = [
            0.0,
            -0.0,
            0.5,
            -0.5,
            1.5,
            -1.5,
            2.5,
            0.499_999_97,
            -0.499_999_97,
            8_388_607.5,
            -8_388_607.5,
            8_388_608.0,
            16_777_217.0,
            3.0e9,
            -3.0e9,
            f32::INFINITY,
            f32::NEG_INFINITY,
            f32::NAN,
        ];
        for v in special {
            assert_eq!(round_to_i32(v), v.round() as i32, "{v}");
        }
        // Every quarter step over the guard band's fixed-point range, and their neighbours.
        let mut v = -5.0e6f32;
        while v < 5.0e6 {
            for w in [v, v.next_up(), v.next_down()] {
                assert_eq!(round_to_i32(w), w.round() as i32, "{w}");
            }
            v += 0.25 + 37.0;
        }
    }
}
