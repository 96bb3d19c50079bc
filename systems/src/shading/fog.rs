//! Fog ([`Fog`], the book's 9.5.1) on the CPU: the last system of Shading blends every
//! opaque and alpha-tested pixel it shaded towards the fog color by its distance from the
//! eye; the blend pass fogs each transparent fragment itself ([`fog_fragment`], shared in
//! [`crate::lighting::fog`]) before
//! composing it. The GPU's fragment shader applies the same formula (`fog` in
//! `shader.wgsl`). Without a `Fog` resource nothing runs.

use crate::ROWS_PER_TASK;
use crate::lighting::fog::fog_fragment;
use crate::surface::{DrawAssets, surface_of};
use bevy_ecs::prelude::*;
use limner_engine::pipeline::{
    ActiveView, ColorBuffer, NO_TRIANGLE, ProjectedGeometry, VisibilityBuffer,
};
use limner_engine::{Fog, Profiler, Stage, WorkerPool};
use rayon::prelude::*;

/// Blends the pixels Shading drew in the [`ColorBuffer`] towards the fog color (the clear
/// color where no triangle is stays as it is).
#[allow(clippy::too_many_arguments)]
pub fn fog_surfaces(
    fog: Option<Res<Fog>>,
    pool: Res<WorkerPool>,
    profiler: Res<Profiler>,
    view: Res<ActiveView>,
    vis: Res<VisibilityBuffer>,
    geometry: Res<ProjectedGeometry>,
    assets: DrawAssets,
    mut color: ResMut<ColorBuffer>,
) {
    let (Some(fog), Some(view)) = (fog, view.0) else {
        return;
    };
    let fog = *fog;
    let draws = assets.inputs();
    let width = vis.width as usize;
    let (vis, geometry, draws) = (&*vis, &*geometry, &draws);
    let eye = view.eye;
    let out = &mut *color;
    pool.install(|| {
        out.color
            .par_chunks_mut(width * ROWS_PER_TASK)
            .enumerate()
            .for_each(|(task, rows)| {
                let _timing = profiler.task(Stage::Shading);
                for (row, pixels) in rows.chunks_exact_mut(width).enumerate() {
                    let y = task * ROWS_PER_TASK + row;
                    for x in vis.spans[y].range() {
                        let i = y * width + x;
                        let id = vis.triangle[i];
                        if id == NO_TRIANGLE {
                            continue;
                        }
                        let Some(surface) = surface_of(geometry, draws, id, vis.barycentrics[i])
                        else {
                            continue;
                        };
                        pixels[x] = fog_fragment(&fog, geometry, &surface, eye, pixels[x]);
                    }
                }
            })
    });
}
