//! Shading's edge pixels under multisampling: pixels whose samples show more than one
//! triangle (or some nothing). Each distinct triangle is shaded once, at the pixel center
//! with barycentrics from its screen vertices (extrapolated where the center is outside it,
//! like a GPU's fragment shader without centroid interpolation), and weighted by the number
//! of samples it covers; uncovered samples count the clear color. The average of the four
//! samples' linear colors is the pixel's (the box resolve).

use crate::lighting::ShadeContext;
use crate::raster::barycentrics_at_pixel;
use crate::surface::surface_of;
use glam::Vec4;
use limner_engine::pipeline::{ColorBuffer, NO_TRIANGLE, VisibilityBuffer};
use limner_engine::{Profiler, Stage};
use rayon::prelude::*;

/// Writes the resolved color of every edge pixel into `out` (whose spans already cover
/// them: Rasterization's spans hold every pixel with a covered sample). Returns the
/// triangles shaded and the texel reads.
pub fn shade_edge_pixels(
    ctx: &ShadeContext,
    vis: &VisibilityBuffer,
    out: &mut ColorBuffer,
    clear: Vec4,
    profiler: &Profiler,
) -> (u64, u64) {
    let samples = &vis.samples;
    let width = vis.width as usize;
    let band_len = samples.band_rows as usize * width;
    out.color
        .par_chunks_mut(band_len)
        .zip(samples.edges.par_iter())
        .enumerate()
        .map(|(band, (color, edges))| {
            if edges.is_empty() {
                return (0, 0);
            }
            let _timing = profiler.task(Stage::Shading);
            let first = band * band_len;
            let (mut shaded, mut reads) = (0u64, 0u64);
            for edge in edges {
                let t = edge.triangles;
                let mut sum = Vec4::ZERO;
                for (s, &id) in t.iter().enumerate() {
                    // Each distinct triangle once, at its first sample.
                    if t[..s].contains(&id) {
                        continue;
                    }
                    let count = t.iter().filter(|&&other| other == id).count() as f32;
                    let c = if id == NO_TRIANGLE {
                        clear
                    } else {
                        shaded += 1;
                        let (c, r) = shade_at(ctx, id, edge.x, edge.y);
                        reads += r;
                        // Opaque and alpha-tested surfaces cover their samples fully.
                        c.truncate().extend(1.0)
                    };
                    sum += c * count;
                }
                let i = edge.y as usize * width + edge.x as usize - first;
                color[i] = sum * 0.25;
            }
            (shaded, reads)
        })
        .reduce(|| (0, 0), |a, b| (a.0 + b.0, a.1 + b.1))
}

/// The linear color (with the surface's alpha) of screen triangle `id` at the center of
/// pixel `(x, y)`, and the texel reads made: what Shading and the blend pass compute for a
/// pixel, at barycentrics found from the triangle alone.
#[inline]
pub fn shade_at(ctx: &ShadeContext, id: u32, x: u32, y: u32) -> (Vec4, u64) {
    let b = barycentrics_at_pixel(&ctx.geometry.triangles[id as usize], x, y);
    let shader = ctx.triangle(id);
    match surface_of(ctx.geometry, ctx.draws, id, b) {
        Some(surface) => ctx.surface_color(&shader, b, &surface),
        None => {
            let p = ctx.shade_triangle(&shader, b);
            (p.diffuse + p.specular.extend(0.0), p.texture_samples)
        }
    }
}
