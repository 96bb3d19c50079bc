//! Stage **Texturing**: base-color textures applied to the lit color. Per pixel the texture
//! coordinates are interpolated (perspective-correct), wrapped (repeat, clamp, mirror) and
//! filtered (nearest, bilinear); `final = diffuse · texture + specular`. Pixels no triangle
//! covers get the camera's clear color.

use crate::ROWS_PER_TASK;
pub use crate::sampling::{SRGB_TO_LINEAR, sample, wrap};
use crate::surface::{resolve_draws, surface_at};
use bevy_ecs::prelude::*;
use glam::{BVec4A, Vec4};
use limner_engine::pipeline::{
    ActiveView, ColorBuffer, NO_TRIANGLE, ProjectedGeometry, RenderStats, RowSpan, ShadedBuffer,
    VisibilityBuffer,
};
use limner_engine::{Assets, Material, Mesh, ShadingModel, Texture, WorkerPool};
use limner_engine::{Profiler, Stage};
use rayon::prelude::*;

/// Combines shading and textures into the final linear [`ColorBuffer`].
#[allow(clippy::too_many_arguments)]
pub fn apply_textures(
    pool: Res<WorkerPool>,
    profiler: Res<Profiler>,
    view: Res<ActiveView>,
    vis: Res<VisibilityBuffer>,
    geometry: Res<ProjectedGeometry>,
    shaded: Res<ShadedBuffer>,
    meshes: Res<Assets<Mesh>>,
    materials: Res<Assets<Material>>,
    textures: Res<Assets<Texture>>,
    mut out: ResMut<ColorBuffer>,
    mut stats: ResMut<RenderStats>,
) {
    let clear = view
        .0
        .map_or(Vec4::new(0.0, 0.0, 0.0, 1.0), |v| v.clear_color);
    let out = &mut *out;
    out.prepare(vis.width, vis.height, clear);
    if view.0.is_none() {
        for (row, span) in out.spans.iter_mut().enumerate() {
            let at = row * vis.width as usize;
            out.color[at + span.range().start..at + span.range().end].fill(clear);
            *span = RowSpan::EMPTY;
        }
        return;
    }
    // Missing textures were reported by Shading.
    let (draws, _) = resolve_draws(&geometry, &meshes, &materials, &textures);
    let any_textured = draws.iter().any(|d| {
        d.base.is_some()
            && d.mesh.is_some()
            && d.material.shading != ShadingModel::MetallicRoughness
    });
    let width = vis.width as usize;
    let (vis, shaded) = (&*vis, &*shaded);
    let chunk = width * ROWS_PER_TASK;
    let samples: u64 = pool.install(|| {
        out.color
            .par_chunks_mut(chunk)
            .zip(out.spans.par_chunks_mut(ROWS_PER_TASK))
            .enumerate()
            .map(|(task, (pixels, spans))| {
                let _timing = profiler.task(Stage::Texturing);
                let mut samples = 0;
                for (row, span) in spans.iter_mut().enumerate() {
                    let first = task * chunk + row * width;
                    let pixels = &mut pixels[row * width..][..width];
                    // Only the columns drawn this frame are computed; of the columns the
                    // last frame drew, the rest goes back to the clear color.
                    let drawn = vis.spans[task * ROWS_PER_TASK + row];
                    for stale in span.outside(drawn) {
                        pixels[stale].fill(clear);
                    }
                    *span = drawn;
                    if !any_textured {
                        // No base-color texture this frame: light plus specular only,
                        // selected without a branch (covered and empty pixels alternate
                        // unpredictably along a row).
                        let range = first + drawn.range().start..first + drawn.range().end;
                        let lit = shaded.diffuse[range.clone()]
                            .iter()
                            .zip(&shaded.specular[range.clone()])
                            .zip(&vis.triangle[range]);
                        for (pixel, ((&d, &s), &id)) in pixels[drawn.range()].iter_mut().zip(lit) {
                            let color = (d + s.extend(0.0)).truncate().extend(1.0);
                            *pixel = Vec4::select(BVec4A::splat(id != NO_TRIANGLE), color, clear);
                        }
                        continue;
                    }
                    for x in drawn.range() {
                        let i = first + x;
                        let id = vis.triangle[i];
                        let pixel = &mut pixels[x];
                        if id == NO_TRIANGLE {
                            *pixel = clear;
                            continue;
                        }
                        let diffuse = shaded.diffuse[i];
                        let specular = shaded.specular[i].extend(0.0);
                        // Only textured draws need the surface rebuilt (for its uvs);
                        // metallic-roughness draws were textured in Shading.
                        let inputs = &draws[geometry.sources[id as usize].draw as usize];
                        *pixel = match (&inputs.base, inputs.mesh) {
                            (Some(slot), Some(mesh))
                                if inputs.material.shading != ShadingModel::MetallicRoughness =>
                            {
                                match surface_at(vis, i, &geometry, &draws) {
                                    Some(surface) => {
                                        let (texel, reads) = slot.sample(mesh, &surface);
                                        samples += reads;
                                        diffuse * texel + specular
                                    }
                                    None => diffuse + specular,
                                }
                            }
                            _ => diffuse + specular,
                        };
                        // Opaque and alpha-tested surfaces cover the pixel fully; blended
                        // ones are composed over this by the blend pass.
                        pixel.w = 1.0;
                    }
                }
                samples
            })
            .sum()
    });
    stats.texture_samples += samples;
}
