//! Shading's edge pixels under multisampling: pixels whose samples show more than one
//! triangle (or some nothing). Each distinct triangle is shaded once, at the pixel center
//! with barycentrics from its screen vertices (extrapolated where the center is outside it,
//! like a GPU's fragment shader without centroid interpolation), and weighted by the number
//! of samples it covers; uncovered samples count the clear color. The average of the four
//! samples' linear colors is the pixel's (the box resolve).

use super::FrameSlots;
use crate::lighting::{ShadeContext, ShadedPixels, lanes};
use crate::raster::barycentrics_at_pixels;
use glam::Vec4;
use limner_engine::pipeline::{EdgePixel, NO_TRIANGLE, SampleBuffer};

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

/// Per sample, whether it is the first of the pixel's samples to show its triangle (or
/// nothing).
#[inline(always)]
fn first_of_their_triangle(t: [u32; 4]) -> [bool; 4] {
    [
        true,
        t[1] != t[0],
        t[2] != t[0] && t[2] != t[1],
        t[3] != t[0] && t[3] != t[1] && t[3] != t[2],
    ]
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
    let mut lit = [Vec4::ZERO; 4 * EDGE_CHUNK];
    let mut pending = [(0u32, 0u32, 0u32); 4 * EDGE_CHUNK];
    let mut bary = [[0.0f32; 2]; 4 * EDGE_CHUNK];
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
        for edge in chunk {
            let t = edge.triangles;
            let firsts = first_of_their_triangle(t);
            for s in 0..4 {
                pending[next] = (t[s], edge.x, edge.y);
                next += usize::from(firsts[s] && t[s] != NO_TRIANGLE);
            }
            // What the barycentrics and the preparation below read first (a frame of a
            // million small triangles finds most of them in memory, not in the caches),
            // asked for while the rest of the chunk is listed.
            for &id in &t {
                if let Some(triangle) = ctx.geometry.triangles.get(id as usize) {
                    crate::streaming::prefetch(triangle);
                }
                ctx.prefetch_source(id);
            }
        }
        let (pending, bary) = (&pending[..next], &mut bary[..next]);
        barycentrics_at_pixels(&ctx.geometry.triangles, pending, bary);
        let mut gathered = ShadedPixels { color: &mut lit };
        for (k, (&(id, _, _), b)) in pending.iter().zip(&*bary).enumerate() {
            let slot = prepared.get(id, |slot| ctx.prepare(id, slot));
            // What a surface that cannot be shaded (no mesh) shows.
            gathered.color[k] = Vec4::W;
            reads += ctx.shade_run(scene, slot, &[*b], k, &mut batch, &mut gathered);
        }
        batch.flush(scene, &mut gathered);
        shaded += next as u64;
        // The box resolve: each distinct triangle's color (the clear color for uncovered
        // samples) weighted by its samples.
        let mut next = 0;
        for edge in chunk {
            let t = edge.triangles;
            let firsts = first_of_their_triangle(t);
            let mut sum = Vec4::ZERO;
            for s in 0..4 {
                let count = t.iter().map(|&other| u32::from(other == t[s])).sum::<u32>();
                let covered = t[s] != NO_TRIANGLE;
                // `next` stays below the colors lit (the last triangle's index at most).
                let c = if covered { lit[next] } else { clear };
                if firsts[s] {
                    sum += c * count as f32;
                }
                next += usize::from(firsts[s] && covered);
            }
            let i = edge.y as usize * width + edge.x as usize - first;
            color[i] = sum * 0.25;
        }
    }
    (shaded, reads)
}
