//! Projection for the shadow views: each view's casters transformed straight to the map's
//! clip space (positions only: a depth-only view needs no attributes), clipped against the
//! near and far planes and the guard band like the camera's triangles, and converted to
//! the map's 24.8 fixed-point screen space. Both faces are kept (a closed mesh's back
//! faces cast the same shadow, and a single-sided plane must cast one from either side);
//! lines and points cast none, and neither do alpha-blended materials.

use super::{clip_planes, clip_triangle, guard_band, outcode, signed_area2, to_screen};
use bevy_ecs::prelude::*;
use glam::{Mat4, Vec4};
use limner_engine::camera::Viewport;
use limner_engine::pipeline::{RenderStats, ScreenTriangle, ShadowGeometry, ShadowViews};
use limner_engine::{AlphaMode, Assets, Material, Mesh, Profiler, Stage, Topology, WorkerPool};
use rayon::prelude::*;

/// One caster of one view.
struct Job<'a> {
    view: usize,
    mesh: &'a Mesh,
    model_to_clip: Mat4,
    viewport: Viewport,
}

/// Projection's per-caster outputs, kept between frames.
#[derive(Default)]
pub struct ShadowScratch {
    outputs: Vec<(Vec<Vec4>, Vec<ScreenTriangle>)>,
    /// The job list's allocation, empty between frames ([`crate::recycle`]).
    jobs: Vec<Job<'static>>,
    /// Triangle lists of views that went away, kept for views that come.
    spare_views: Vec<Vec<ScreenTriangle>>,
    /// Triangles per view this frame.
    totals: Vec<usize>,
}

/// Projects every shadow view's casters into [`ShadowGeometry`]; casters in parallel,
/// concatenated per view in caster order, so the result does not depend on the thread count.
#[allow(clippy::too_many_arguments)]
pub fn project_shadow_casters(
    pool: Res<WorkerPool>,
    profiler: Res<Profiler>,
    views: Res<ShadowViews>,
    meshes: Res<Assets<Mesh>>,
    materials: Res<Assets<Material>>,
    mut out: ResMut<ShadowGeometry>,
    mut stats: ResMut<RenderStats>,
    mut scratch: Local<ShadowScratch>,
) {
    let (out, scratch) = (&mut *out, &mut *scratch);
    // One triangle list per view; lists of views that went away wait in `spare_views`.
    let wanted = views.views.len();
    while out.views.len() > wanted {
        scratch.spare_views.extend(out.views.pop());
    }
    while out.views.len() < wanted {
        out.views
            .push(scratch.spare_views.pop().unwrap_or_default());
    }
    out.views.iter_mut().for_each(Vec::clear);
    if views.views.is_empty() {
        return;
    }
    let mut jobs: Vec<Job<'_>> = crate::recycle::recycle(std::mem::take(&mut scratch.jobs));
    for (v, view) in views.views.iter().enumerate() {
        let viewport = Viewport {
            x: 0,
            y: 0,
            width: view.size,
            height: view.size,
        };
        for draw in &view.casters {
            let Some(mesh) = meshes.get(draw.mesh) else {
                continue; // reported by the Transform stage
            };
            let blended = draw
                .material
                .and_then(|h| materials.get(h))
                .is_some_and(|m| m.alpha_mode == AlphaMode::Blend);
            if blended || mesh.topology() != Topology::Triangles {
                continue;
            }
            jobs.push(Job {
                view: v,
                mesh,
                model_to_clip: view.view_projection * Mat4::from(draw.world),
                viewport,
            });
        }
    }
    if scratch.outputs.len() < jobs.len() {
        scratch.outputs.resize_with(jobs.len(), Default::default);
    }
    // Casters change places among the jobs as they move between views (cube faces,
    // cascades): every slot is made large enough for the largest caster, not the one it
    // holds this frame, so that a steady scene in motion stops allocating.
    let most_vertices = jobs.iter().map(|j| j.mesh.positions().len()).max();
    let most_triangles = jobs.iter().map(|j| j.mesh.indices().len() / 3).max();
    for (clip, triangles) in &mut scratch.outputs {
        clip.clear();
        triangles.clear();
        clip.reserve(most_vertices.unwrap_or(0));
        triangles.reserve(most_triangles.unwrap_or(0));
    }
    let outputs = &mut scratch.outputs[..jobs.len()];
    pool.install(|| {
        jobs.par_iter()
            .zip(outputs.par_iter_mut())
            .for_each(|(job, (clip, triangles))| {
                let _timing = profiler.shadow_task(Stage::Projection, job.view as u32);
                project_caster(job, clip, triangles);
            });
    });
    // Each view's list made as large as the fullest view's: casters moving from one view
    // to another (a cube face, a cascade) then need no new memory.
    scratch.totals.clear();
    scratch.totals.resize(out.views.len(), 0);
    for (job, (_, triangles)) in jobs.iter().zip(outputs.iter()) {
        scratch.totals[job.view] += triangles.len();
    }
    let fullest = scratch.totals.iter().copied().max().unwrap_or(0);
    for list in &mut out.views {
        list.reserve(fullest);
    }
    for (job, (_, triangles)) in jobs.iter().zip(outputs.iter()) {
        out.views[job.view].extend_from_slice(triangles);
        stats.shadow_triangles += triangles.len() as u64;
    }
    scratch.jobs = crate::recycle::recycle(jobs);
}

/// One caster's triangles in its view's map.
fn project_caster(job: &Job, clip: &mut Vec<Vec4>, triangles: &mut Vec<ScreenTriangle>) {
    clip.clear();
    triangles.clear();
    clip.extend(
        job.mesh
            .positions()
            .iter()
            .map(|p| job.model_to_clip * p.extend(1.0)),
    );
    let guard = guard_band(&job.viewport);
    for tri in job.mesh.indices().chunks_exact(3) {
        let corners = [0, 1, 2].map(|k| clip[tri[k] as usize]);
        shadow_triangle(corners, &job.viewport, guard, triangles);
    }
}

/// Clips one triangle and appends its pieces with positive area (any facing).
fn shadow_triangle(
    corners: [Vec4; 3],
    viewport: &Viewport,
    guard: (f32, f32),
    out: &mut Vec<ScreenTriangle>,
) {
    if !corners.iter().all(|c| c.is_finite()) {
        return;
    }
    let codes = corners.map(outcode);
    if codes[0] & codes[1] & codes[2] != 0 {
        return;
    }
    let planes = clip_planes(guard);
    let needs_clip = planes
        .iter()
        .any(|plane| corners.iter().any(|&c| plane.distance(c) < 0.0));
    let mut push = |positions: [Vec4; 3]| {
        let screen = positions.map(|c| to_screen(c, viewport));
        let mut s = screen;
        let area = signed_area2(s.map(|v| v.0[0]), s.map(|v| v.0[1]));
        if area == 0 {
            return;
        }
        if area < 0 {
            s.swap(1, 2);
        }
        out.push(ScreenTriangle {
            x: s.map(|v| v.0[0]),
            y: s.map(|v| v.0[1]),
            z: s.map(|v| v.1),
            inv_w: s.map(|v| v.2),
        });
    };
    if !needs_clip {
        push(corners);
        return;
    }
    let polygon = clip_triangle(corners, &planes);
    let vs = polygon.vertices();
    for i in 1..vs.len().saturating_sub(1) {
        push([vs[0].position, vs[i].position, vs[i + 1].position]);
    }
}
