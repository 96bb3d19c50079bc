//! Stage **Texturing**: base-color textures applied to the lit color. Shading wrote every
//! pixel's lit color into the [`ColorBuffer`], and for pixels of textured classic materials
//! also its diffuse and specular parts into the [`ShadedBuffer`]. For those pixels the
//! texture coordinates are interpolated (perspective-correct), wrapped (repeat, clamp,
//! mirror) and filtered (nearest, bilinear), and `final = diffuse · texture + specular`
//! replaces the lit color. Frames without base-color textures are left as Shading wrote them.

use crate::ROWS_PER_TASK;
pub use crate::sampling::{SRGB_TO_LINEAR, sample, wrap};
use crate::surface::{DrawAssets, DrawInputs, surface_at};
use bevy_ecs::prelude::*;
use limner_engine::WorkerPool;
use limner_engine::pipeline::{
    ActiveView, ColorBuffer, NO_TRIANGLE, ProjectedGeometry, RenderStats, ShadedBuffer,
    VisibilityBuffer,
};
use limner_engine::{Profiler, Stage};
use rayon::prelude::*;

/// Applies base-color textures to the lit colors of the [`ColorBuffer`].
#[allow(clippy::too_many_arguments)]
pub fn apply_textures(
    pool: Res<WorkerPool>,
    profiler: Res<Profiler>,
    view: Res<ActiveView>,
    vis: Res<VisibilityBuffer>,
    geometry: Res<ProjectedGeometry>,
    shaded: Res<ShadedBuffer>,
    assets: DrawAssets,
    mut out: ResMut<ColorBuffer>,
    mut stats: ResMut<RenderStats>,
) {
    if view.0.is_none() {
        return;
    }
    let draws = assets.inputs();
    if !draws.iter().any(DrawInputs::textured_in_texturing) {
        return;
    }
    let width = vis.width as usize;
    let (vis, shaded) = (&*vis, &*shaded);
    let chunk = width * ROWS_PER_TASK;
    let samples: u64 = pool.install(|| {
        out.color
            .par_chunks_mut(chunk)
            .enumerate()
            .map(|(task, pixels)| {
                let _timing = profiler.task(Stage::Texturing);
                let mut samples = 0;
                for (row, pixels) in pixels.chunks_exact_mut(width).enumerate() {
                    let first = task * chunk + row * width;
                    for x in vis.spans[task * ROWS_PER_TASK + row].range() {
                        let i = first + x;
                        let id = vis.triangle[i];
                        if id == NO_TRIANGLE {
                            continue;
                        }
                        // Only textured draws need the surface rebuilt (for its uvs).
                        let inputs = &draws[geometry.sources[id as usize].draw as usize];
                        let Some((slot, mesh)) = inputs.texturing_slot() else {
                            continue;
                        };
                        if let Some(surface) = surface_at(vis, i, &geometry, &draws) {
                            let (texel, reads) = slot.sample(mesh, &surface);
                            samples += reads;
                            let color = shaded.diffuse[i] * texel + shaded.specular[i].extend(0.0);
                            // Opaque and alpha-tested surfaces cover the pixel fully; blended
                            // ones are composed over this by the blend pass.
                            pixels[x] = color.truncate().extend(1.0);
                        }
                    }
                }
                samples
            })
            .sum()
    });
    stats.texture_samples += samples;
}
