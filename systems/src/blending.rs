//! The blend pass, the last system of the Texturing stage: triangles of `AlphaMode::Blend`
//! materials, which Rasterization left out of the visibility buffer, are drawn over the
//! opaque image back to front. Each fragment in front of the opaque depth is shaded and
//! textured like any other pixel and composed with the "over" operator
//! (`rgb = src·a + dst·(1 − a)`, `a = a + dst.a·(1 − a)`); depth is tested, not written.
//!
//! Under 4× multisampling a blended triangle is depth-tested per sample against the opaque
//! samples, shaded once at the pixel center and composed with its alpha times the share of
//! the pixel's samples it covers in front (see ARCHITECTURE.md, Anti-aliasing).
//!
//! Order: [`crate::blend_order`] (shared with the GPU backend). Bands of rows are composed
//! in parallel; each walks the same order, so the result does not depend on the thread count.

use crate::blend_order;
use crate::raster::{
    BAND_ROWS, PixelRect, barycentrics_at_pixel, for_each_covered_pixel, for_each_sampled_pixel,
    perspective_correct,
};
use crate::shading::{LightingInputs, ShadeContext, ShadowInputs};
use crate::surface::{DrawAssets, surface_of};
use bevy_ecs::prelude::*;
use limner_engine::pipeline::{
    ActiveView, ColorBuffer, ProjectedGeometry, RenderStats, RowSpan, VisibilityBuffer,
};
use limner_engine::{AlphaMode, Profiler, Stage, WorkerPool};
use rayon::prelude::*;

/// Draws the blended triangles over the [`ColorBuffer`].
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
    mut out: ResMut<ColorBuffer>,
    mut stats: ResMut<RenderStats>,
    mut order: Local<Vec<u32>>,
) {
    let Some(view) = view.0 else { return };
    let blends = |i: &usize| assets.table.draws[*i].material.alpha_mode == AlphaMode::Blend;
    if !(0..assets.table.draws.len()).any(|i| blends(&i)) {
        return;
    }
    let draws = assets.inputs();
    let mut blended: Vec<usize> = (0..draws.len()).filter(blends).collect();
    let center = |&i: &usize| match draws[i].mesh {
        Some(mesh) => blend_order::world_center(mesh, &geometry.draws[i].world),
        None => geometry.draws[i].world.translation.into(),
    };
    blend_order::sort_back_to_front(&view, &mut blended, center);
    let mut rank = vec![u32::MAX; geometry.draws.len()];
    for (r, &d) in blended.iter().enumerate() {
        rank[d] = r as u32;
    }
    order.clear();
    order.extend(
        (0..geometry.sources.len() as u32)
            .filter(|&t| rank[geometry.sources[t as usize].draw as usize] != u32::MAX),
    );
    order.sort_by_key(|&t| (rank[geometry.sources[t as usize].draw as usize], t));

    let ctx = ShadeContext {
        view: &view,
        geometry: &geometry,
        draws: &draws,
        lighting: &lighting,
        shadows: shadows.lookup(&view),
    };
    let vp = view.viewport;
    let width = vis.width as usize;
    let band_len = BAND_ROWS as usize * width;
    let (depth, order, geometry) = (vis.depth(), &*order, &*geometry);
    let sampled = &vis.samples;
    let out = &mut *out;
    let (fragments, samples) = pool.install(|| {
        out.color
            .par_chunks_mut(band_len)
            .zip(out.spans.par_chunks_mut(BAND_ROWS as usize))
            .enumerate()
            .map(|(band, (pixels, spans))| {
                let _timing = profiler.task(Stage::Texturing);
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
                        let (src, reads) = ctx.surface_color(&shader, b, &surface);
                        let a = src.w.clamp(0.0, 1.0) * weight;
                        let i = y as usize * width + x as usize;
                        let dst = &mut pixels[i - y0 as usize * width];
                        let rgb = src.truncate() * a + dst.truncate() * (1.0 - a);
                        *dst = rgb.extend(a + dst.w * (1.0 - a));
                        // The pixel may lie outside what Shading drew in this row.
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
                                        && z[s as usize] < sampled.depth[sampled.index(x, y, s)]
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
