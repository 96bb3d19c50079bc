//! The blend pass, the last system of the Texturing stage: triangles of `AlphaMode::Blend`
//! materials, which Rasterization left out of the visibility buffer, are composed back to
//! front into the [`BlendLayer`], which Output lays over Shading's opaque image. Each
//! fragment in front of the opaque depth is shaded and textured like any other pixel and
//! composed with the "over" operator (`rgb = src·a + dst·(1 − a)`, transmittance
//! `t = t·(1 − a)`); depth is tested, not written. With a [`Fog`], each fragment is fogged
//! by its own distance before it is composed.
//!
//! Under 4× multisampling a blended triangle is depth-tested per sample against the opaque
//! samples, shaded once at the pixel center and composed with its alpha times the share of
//! the pixel's samples it covers in front (see ARCHITECTURE.md, Anti-aliasing).
//!
//! Order: [`crate::blend_order`] (shared with the GPU backend). Bands of rows are composed
//! in parallel; each walks the same order, so the result does not depend on the thread count.

use crate::blend_order;
use crate::lighting::fog::fog_fragment;
use crate::lighting::{LightingInputs, ShadeContext, ShadowInputs};
use crate::raster::{
    BAND_ROWS, PixelRect, barycentrics_at_pixel, for_each_covered_pixel, for_each_sampled_pixel,
    perspective_correct,
};
use crate::surface::{DrawAssets, surface_of};
use bevy_ecs::prelude::*;
use glam::Vec4;
use limner_engine::pipeline::{
    ActiveView, BlendLayer, ProjectedGeometry, RenderStats, RowSpan, VisibilityBuffer,
};
use limner_engine::{AlphaMode, Fog, Profiler, Stage, WorkerPool};
use rayon::prelude::*;

/// Composes the blended triangles into the [`BlendLayer`] (cleared where the last frame
/// blended).
#[allow(clippy::too_many_arguments)]
pub fn blend_transparent(
    pool: Res<WorkerPool>,
    profiler: Res<Profiler>,
    view: Res<ActiveView>,
    vis: Res<VisibilityBuffer>,
    geometry: Res<ProjectedGeometry>,
    lighting: Res<LightingInputs>,
    shadows: ShadowInputs,
    assets: DrawAssets,
    mut out: ResMut<BlendLayer>,
    mut stats: ResMut<RenderStats>,
    fog: Option<Res<Fog>>,
    mut order: Local<Vec<u32>>,
    mut ranked: Local<(Vec<usize>, Vec<u32>)>,
) {
    let blends = |i: &usize| assets.table.draws[*i].material.alpha_mode == AlphaMode::Blend;
    let any = (0..assets.table.draws.len()).any(|i| blends(&i));
    let (width, height) = (vis.width as usize, vis.height as usize);
    let out = &mut *out;
    let (Some(view), true) = (view.0, any) else {
        clear_layer(out);
        return;
    };
    if out.layer.len() != width * height || out.spans.len() != height {
        out.layer.clear();
        out.layer.resize(width * height, BlendLayer::CLEAR);
        out.spans.clear();
        out.spans.resize(height, RowSpan::EMPTY);
    }
    let draws = assets.inputs();
    let (blended, rank) = &mut *ranked;
    blended.clear();
    blended.extend((0..draws.len()).filter(blends));
    let center = |&i: &usize| match draws[i].mesh {
        Some(mesh) => blend_order::world_center(mesh, &geometry.draws[i].world),
        None => geometry.draws[i].world.translation.into(),
    };
    blend_order::sort_back_to_front(&view, blended, center);
    rank.clear();
    rank.resize(geometry.draws.len(), u32::MAX);
    for (r, &d) in blended.iter().enumerate() {
        rank[d] = r as u32;
    }
    order.clear();
    order.extend(
        (0..geometry.sources.len() as u32)
            .filter(|&t| rank[geometry.sources[t as usize].draw as usize] != u32::MAX),
    );
    // The keys are unique (t is): an unstable sort gives the same order, in place.
    order.sort_unstable_by_key(|&t| (rank[geometry.sources[t as usize].draw as usize], t));

    let ctx = ShadeContext {
        view: &view,
        geometry: &geometry,
        draws: &draws,
        lighting: &lighting,
        shadows: shadows.lookup(&view),
    };
    let vp = view.viewport;
    let band_len = BAND_ROWS as usize * width;
    let (depth, order, geometry) = (vis.depth(), &*order, &*geometry);
    let fog = fog.map(|f| *f);
    let sampled = &vis.samples;
    let (fragments, samples) = pool.install(|| {
        out.layer
            .par_chunks_mut(band_len)
            .zip(out.spans.par_chunks_mut(BAND_ROWS as usize))
            .enumerate()
            .map(|(band, (pixels, spans))| {
                let _timing = profiler.task(Stage::Texturing);
                clear_rows(pixels, spans, width);
                let y0 = band as u32 * BAND_ROWS;
                let rows = (pixels.len() / width) as u32;
                let rect = PixelRect {
                    x0: vp.x,
                    x1: vp.x + vp.width,
                    y0: y0.max(vp.y),
                    y1: (y0 + rows).min(vp.y + vp.height),
                };
                let (mut fragments, mut samples) = (0u64, 0u64);
                if rect.y0 >= rect.y1 {
                    return (0, 0);
                }
                for &t in order {
                    let tri = &geometry.triangles[t as usize];
                    let shader = ctx.triangle(t);
                    let mut compose = |x: u32, y: u32, b: [f32; 2], weight: f32| {
                        let Some(surface) = surface_of(geometry, &draws, t, b) else {
                            return;
                        };
                        let (mut src, reads) = ctx.surface_color(&shader, b, &surface);
                        if let Some(fog) = &fog {
                            src = fog_fragment(fog, geometry, &surface, view.eye, src);
                        }
                        let a = src.w.clamp(0.0, 1.0) * weight;
                        let i = y as usize * width + x as usize;
                        let dst = &mut pixels[i - y0 as usize * width];
                        *dst = BlendLayer::in_front(*dst, src.truncate(), a);
                        let span = &mut spans[(y - y0) as usize];
                        *span = span.union(RowSpan {
                            start: x,
                            end: x + 1,
                        });
                        fragments += 1;
                        samples += reads;
                    };
                    if sampled.count > 1 {
                        // Multisampling: depth per sample, shaded once at the pixel center
                        // and composed with the share of samples it covers in front.
                        for_each_sampled_pixel(tri, rect, |x, y, mask, z| {
                            let front = (0..4)
                                .filter(|&s| {
                                    mask & (1 << s) != 0
                                        && z[s as usize] < sampled.depth_at(x, y, s)
                                })
                                .count();
                            if front > 0 {
                                let b = barycentrics_at_pixel(tri, x, y);
                                compose(x, y, b, front as f32 * 0.25);
                            }
                        });
                        continue;
                    }
                    for_each_covered_pixel(tri, rect, |x, y, l| {
                        let i = y as usize * width + x as usize;
                        let z = l[0] * tri.z[0] + l[1] * tri.z[1] + l[2] * tri.z[2];
                        if z >= depth[i] {
                            return;
                        }
                        compose(x, y, perspective_correct(l, tri.inv_w), 1.0);
                    });
                }
                (fragments, samples)
            })
            .reduce(|| (0, 0), |a, b| (a.0 + b.0, a.1 + b.1))
    });
    stats.fragments_tested += fragments;
    stats.pixels_shaded += fragments;
    stats.texture_samples += samples;
}

/// Resets the pixels inside `spans` (rows of `width` pixels) to [`BlendLayer::CLEAR`] and
/// empties the spans.
fn clear_rows(pixels: &mut [Vec4], spans: &mut [RowSpan], width: usize) {
    for (row, span) in pixels.chunks_exact_mut(width).zip(spans) {
        row[span.range()].fill(BlendLayer::CLEAR);
        *span = RowSpan::EMPTY;
    }
}

/// Clears what the last frame blended (nothing to do in a scene that never blends).
fn clear_layer(out: &mut BlendLayer) {
    if out.spans.iter().all(|s| s.is_empty()) {
        return;
    }
    let width = out.layer.len() / out.spans.len().max(1);
    clear_rows(&mut out.layer, &mut out.spans, width);
}
