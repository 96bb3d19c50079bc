//! Shading's edge pixels under multisampling: pixels whose samples show more than one
//! triangle (or some nothing). Each distinct triangle is shaded once, at the pixel center
//! with barycentrics from its screen vertices (extrapolated where the center is outside it,
//! like a GPU's fragment shader without centroid interpolation), and weighted by the number
//! of samples it covers; uncovered samples count the clear color. The average of the four
//! samples' linear colors is the pixel's (the box resolve).

use super::FrameSlots;
use crate::lane_masks;
use crate::lighting::{ShadeContext, ShadedPixels, lanes};
use crate::raster::barycentrics_at_pixels;
use glam::Vec4;
use limner_engine::pipeline::{EdgePixel, NO_TRIANGLE, SampleBuffer};
use wide::{CmpEq, i32x4};

/// Edge pixels lit together: their triangles' colors are gathered in a buffer of
/// `4 · EDGE_CHUNK` on the stack (the Phong lanes light them in batches), then resolved.
const EDGE_CHUNK: usize = 64;

/// Writes the resolved color of the edge pixels in rows `rows` into `color`, those rows'
/// pixels (from pixel `first` of the frame), right after the pixels
/// inside triangles there were shaded (their colors' cache lines and their triangles'
/// prepared slots are still at hand). Rasterization's spans already cover them: they hold
/// every pixel with a covered sample. Returns the triangles shaded and the texel reads.
#[allow(clippy::too_many_arguments)]
pub(super) fn shade_edges_in_rows(
    ctx: &ShadeContext,
    scene: &lanes::PhongScene,
    prepared: &mut FrameSlots,
    samples: &SampleBuffer,
    rows: std::ops::Range<u32>,
    color: &mut [Vec4],
    first: usize,
    clear: Vec4,
) -> (u64, u64) {
    let (mut shaded, mut reads) = (0, 0);
    if samples.count <= 1 || samples.band_rows == 0 || rows.is_empty() {
        return (0, 0);
    }
    let bands = rows.start / samples.band_rows..(rows.end - 1) / samples.band_rows + 1;
    for band in samples
        .edges
        .get(bands.start as usize..bands.end as usize)
        .unwrap_or(&[])
    {
        // Each band's edge pixels are listed row by row.
        let from = band.partition_point(|e| e.y < rows.start);
        let to = band.partition_point(|e| e.y < rows.end);
        let edges = &band[from..to];
        let width = samples.width as usize;
        let (s, r) = shade_edges(ctx, scene, prepared, edges, color, (first, width), clear);
        (shaded, reads) = (shaded + s, reads + r);
    }
    (shaded, reads)
}

/// An edge pixel's samples, sorted out once for the listing and the resolve: bit `s` of
/// `listed` (and lane `s` of `listed_lanes`) where sample `s` is the first to show its
/// triangle (not nothing), lane `s` of `first` where it is the first to show what it shows
/// (a triangle or nothing), and per sample the weight its color gets in the box resolve
/// (the count of samples showing what it shows, at the first of them; 0 at the others).
#[derive(Clone, Copy)]
struct SampleTerms {
    listed: u32,
    first: i32x4,
    listed_lanes: i32x4,
    weights: [f32; 4],
}

/// Sorts out the samples `t` of an edge pixel four lanes at a time: each lane compared
/// with the three others (the lanes rotated by one, two and three), those comparisons
/// counted for the weights and, for lanes after the one compared with, ruling out a first.
#[inline(always)]
fn sample_terms(t: [u32; 4]) -> SampleTerms {
    let v: i32x4 = bytemuck::cast(t);
    let a: [i32; 4] = bytemuck::cast(t);
    // Lane `s` of `back[r - 1]` holds sample `s − r` (mod 4).
    let back = [
        i32x4::from([a[3], a[0], a[1], a[2]]),
        i32x4::from([a[2], a[3], a[0], a[1]]),
        i32x4::from([a[1], a[2], a[3], a[0]]),
    ];
    // Only `s − r ≥ 0` is an earlier sample.
    const EARLIER: [[i32; 4]; 3] = [[0, -1, -1, -1], [0, 0, -1, -1], [0, 0, 0, -1]];
    let same = back.map(|b| v.cmp_eq(b));
    let repeated = (same[0] & i32x4::from(EARLIER[0]))
        | (same[1] & i32x4::from(EARLIER[1]))
        | (same[2] & i32x4::from(EARLIER[2]));
    let first = !repeated;
    // All-ones lanes are −1: one minus their sum is the count of equal samples.
    let count = i32x4::ONE - same[0] - same[1] - same[2];
    let covered = !v.cmp_eq(i32x4::splat(NO_TRIANGLE as i32));
    let listed = first & covered;
    SampleTerms {
        listed: listed.move_mask() as u32,
        first,
        listed_lanes: listed,
        weights: (first & count).round_float().to_array(),
    }
}

/// Writes the resolved color of `edges` into `color` (pixel `first` of the frame on, rows
/// of `width` pixels).
fn shade_edges(
    ctx: &ShadeContext,
    scene: &lanes::PhongScene,
    prepared: &mut FrameSlots,
    edges: &[EdgePixel],
    color: &mut [Vec4],
    (first, width): (usize, usize),
    clear: Vec4,
) -> (u64, u64) {
    let (mut shaded, mut reads) = (0u64, 0u64);
    let mut batch = lanes::PhongBatch::default();
    // The lit colors, then the clear color and zero (what uncovered samples and the
    // samples after a triangle's first add in the resolve).
    let mut lit = [Vec4::ZERO; 4 * EDGE_CHUNK + 2];
    let (clear_at, zero_at) = (4 * EDGE_CHUNK, 4 * EDGE_CHUNK + 1);
    lit[clear_at] = clear;
    // The triangles to shade and their pixels (each pixel writes four entries, of which
    // the next pixel's overwrite those past its listed triangles).
    let mut ids = [0u32; 4 * EDGE_CHUNK];
    let mut centers = [[0u32; 2]; 4 * EDGE_CHUNK];
    let mut bary = [[0.0f32; 2]; 4 * EDGE_CHUNK];
    // Per edge pixel of the chunk: per sample, the color it adds (an index into `lit`) and
    // its weight.
    let mut terms = [([0u32; 4], [0.0f32; 4]); EDGE_CHUNK];
    let last = ctx.geometry.triangles.len().min(ctx.geometry.sources.len());
    for chunk in edges.chunks(EDGE_CHUNK) {
        // Each distinct triangle of each pixel once, at the pixel center, in the order of
        // its first sample: listed, their barycentrics found four at a time, then lit into
        // `lit` (Phong pixels in lanes, as Shading lights runs: the same bits as one at a
        // time). Edge pixels along one triangle edge show the same triangles, mostly
        // prepared for the pixels inside them already (a triangle prepared per pixel cost
        // more than lighting it).
        // Without branches: which sample shows which triangle differs from pixel to pixel,
        // and branches on it were mispredicted every few pixels.
        let mut next = 0;
        for (edge, (which, weights)) in chunk.iter().zip(&mut terms) {
            let t = edge.triangles;
            let sorted = sample_terms(t);
            let before = lane_masks::BEFORE[sorted.listed as usize];
            let set = lane_masks::SET_LANES[sorted.listed as usize];
            ids[next..next + 4].copy_from_slice(&set.map(|s| t[usize::from(s)]));
            centers[next..next + 4].fill([edge.x, edge.y]);
            // Lanes listed take their entry's color, other first lanes the clear color, the
            // rest zero.
            let entry = i32x4::splat(next as i32) + i32x4::from(before);
            let unlisted = sorted
                .first
                .blend(i32x4::splat(clear_at as i32), i32x4::splat(zero_at as i32));
            *which = bytemuck::cast(sorted.listed_lanes.blend(entry, unlisted));
            *weights = sorted.weights;
            // What the barycentrics and the preparation below read first (a frame of a
            // million small triangles finds most of them in memory, not in the caches),
            // asked for while the rest of the chunk is listed: the pixel's first two
            // triangles (most edge pixels show two; a stale or absent entry asks for one
            // that is there).
            if last > 0 {
                for &id in &ids[next..next + 2] {
                    let id = (id as usize).min(last - 1);
                    crate::streaming::prefetch(&ctx.geometry.triangles[id]);
                    crate::streaming::prefetch(&ctx.geometry.sources[id]);
                }
            }
            next += usize::from(lane_masks::BITS_SET[sorted.listed as usize]);
        }
        let (ids, bary) = (&ids[..next], &mut bary[..next]);
        barycentrics_at_pixels(&ctx.geometry.triangles, ids, &centers[..next], bary);
        let mut gathered = ShadedPixels { color: &mut lit };
        for (k, (&id, b)) in ids.iter().zip(&*bary).enumerate() {
            let slot = prepared.get(id, |slot| ctx.prepare(id, slot));
            // What a surface that cannot be shaded (no mesh) shows.
            gathered.color[k] = Vec4::W;
            reads += ctx.shade_run(scene, slot, &[*b], k, &mut batch, &mut gathered);
        }
        batch.flush(scene, &mut gathered);
        shaded += next as u64;
        // The box resolve: each distinct triangle's color (the clear color for uncovered
        // samples) weighted by its samples, added in the order of their first samples;
        // the other samples add `0 · 0`, which leaves the sum's bits as they are (it
        // starts at +0 and so is never −0).
        for (edge, (which, weights)) in chunk.iter().zip(&terms) {
            let mut sum = Vec4::ZERO;
            for s in 0..4 {
                sum += lit[which[s] as usize] * weights[s];
            }
            let i = edge.y as usize * width + edge.x as usize - first;
            color[i] = sum * 0.25;
        }
    }
    (shaded, reads)
}
