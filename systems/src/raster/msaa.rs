//! Rasterization under 4× multisampling. Each of the four standard sample points is
//! rasterized into its own plane of depth and triangle ids with the one-sample code: sample
//! `s` of a pixel is the pixel center of the triangle moved by minus the sample's offset
//! (exact in 24.8 fixed point), so the same integer edge functions, top-left rule and SIMD
//! blocks decide it. Triangle after triangle, each in all four planes, in submission order.
//! Alpha-masked triangles are tested once per pixel at its center (like a GPU's fragment
//! shader without sample shading) and then depth-tested per sample.
//!
//! Each band then resolves its pixels: where the four samples show one triangle, the
//! visibility buffer gets it with the barycentrics of the pixel center (what one sample per
//! pixel would store), so Shading shades it once as usual; where they differ (or some are
//! empty) the pixel is listed as an edge pixel and left out of the per-pixel fields. The
//! frame's depth is the nearest sample's.

use super::Coverage;
use super::{AlphaContext, Band, Bins, PixelRect, PixelRows, lanes};
use super::{SAMPLE_OFFSETS_4, barycentrics_at_pixel, for_each_sampled_pixel, shifted};
use crate::surface::surface_of;
use limner_engine::pipeline::{
    EdgePixel, NO_TRIANGLE, RowSpan, ScreenTriangle, VisibilityBufferMut,
};
use limner_engine::{AlphaMode, Profiler, Stage};
use rayon::prelude::*;
use wide::{CmpEq, f32x4, i32x4};

/// Rows per parallel band: a band's four sample planes of depth and triangle ids
/// (`BAND_ROWS · width · 32` bytes) stay in a core's cache while its triangles are drawn.
pub(super) const BAND_ROWS: u32 = super::BAND_ROWS;

/// One worker's four sample planes of a band, kept between bands and frames: a band's
/// samples are needed only while it is rasterized and resolved, so they stay in the
/// worker's caches instead of passing through memory in frame-sized planes.
#[derive(Default)]
struct SamplePlanes {
    depth: Vec<f32>,
    ids: Vec<u32>,
    /// Per plane and row, the columns the last band drawn here drew (cleared before the
    /// next).
    spans: Vec<RowSpan>,
}

impl SamplePlanes {
    /// Sized for bands of `band_len` pixels (cleared when the size changes).
    fn size(&mut self, band_len: usize) {
        if self.depth.len() != 4 * band_len || self.spans.len() != 4 * BAND_ROWS as usize {
            self.depth = vec![1.0; 4 * band_len];
            self.ids = vec![NO_TRIANGLE; 4 * band_len];
            self.spans = vec![RowSpan::EMPTY; 4 * BAND_ROWS as usize];
        }
    }

    /// Four planes of `band_len` pixels, `BAND_ROWS` rows each, cleared where the last
    /// band drew.
    fn begin_band(&mut self, band_len: usize, width: usize) {
        self.size(band_len);
        for (k, span) in self.spans.iter().enumerate() {
            let (s, row) = (k / BAND_ROWS as usize, k % BAND_ROWS as usize);
            let at = s * band_len + row * width;
            self.ids[at..][span.range()].fill(NO_TRIANGLE);
            self.depth[at..][span.range()].fill(1.0);
        }
        // Widened per sample by min/max from "nothing yet", made canonical after drawing.
        self.spans.fill(RowSpan {
            start: u32::MAX,
            end: 0,
        });
    }
}

impl SamplePlanes {
    /// The four planes as one-sample bands of `width`-pixel rows from row `y0` (bands of
    /// `band_len` pixels, [`BAND_ROWS`] rows).
    fn bands(&mut self, width: u32, y0: u32, band_len: usize) -> [Band<'_>; 4] {
        let mut planes = self
            .depth
            .chunks_exact_mut(band_len)
            .zip(self.ids.chunks_exact_mut(band_len))
            .zip(self.spans.chunks_exact_mut(BAND_ROWS as usize))
            .map(|((depth, ids), spans)| Band {
                width,
                y0,
                depth,
                ids,
                bary: &mut [],
                spans,
                tested: 0,
                passed: 0,
                alpha: None,
            });
        std::array::from_fn(|_| planes.next().expect("four sample planes"))
    }
}

/// The workers' sample planes (see [`SamplePlanes`]), by rayon thread index, each locked
/// only by its own thread.
#[derive(Default)]
pub(crate) struct SampleScratch {
    workers: Vec<std::sync::Mutex<SamplePlanes>>,
}

/// Rasterizes `triangles` with four samples per pixel into `vis` (see the module docs);
/// with `keep_depth` (a frame with blended draws) every sample's depth is kept for the
/// blend pass. Returns the fragments tested and passed (per sample).
#[allow(clippy::too_many_arguments)]
pub(super) fn rasterize(
    vis: VisibilityBufferMut<'_>,
    width: u32,
    height: u32,
    viewport: PixelRect,
    triangles: &[ScreenTriangle],
    bins: &mut Bins,
    scratch: &mut SampleScratch,
    keep_depth: bool,
    alpha: Option<AlphaContext<'_>>,
    profiler: &Profiler,
) -> (u64, u64) {
    let (bands, samples) = PixelRows::of(vis, width, BAND_ROWS);
    samples.prepare(4, width, height, BAND_ROWS);
    let band_len = (BAND_ROWS * width) as usize;
    bins.sort::<true>(
        triangles,
        viewport,
        BAND_ROWS,
        height.div_ceil(BAND_ROWS) as usize,
    );
    let bins = &*bins;
    let w = width as usize;
    if scratch.workers.len() < rayon::current_num_threads() {
        scratch
            .workers
            .resize_with(rayon::current_num_threads(), Default::default);
    }
    // Every worker's planes sized here, not by the first band it happens to draw.
    for planes in &mut scratch.workers {
        let planes = planes.get_mut().unwrap_or_else(|p| p.into_inner());
        planes.size(band_len);
    }
    let scratch = &*scratch;
    bands
        .zip(samples.depth.par_iter_mut())
        .zip(samples.edges.par_iter_mut())
        .enumerate()
        .map(|(band, ((mut rows_of_band, kept), edges))| {
            let _timing = profiler.task(Stage::Rasterization);
            rows_of_band.clear_drawn(w);
            edges.clear();
            kept.clear();
            let (y0, rect) = rows_of_band.rect(band, width, viewport);
            if rect.y0 >= rect.y1 {
                rows_of_band.mark_undrawn();
                if keep_depth {
                    kept.resize(4 * band_len, 1.0);
                }
                return (0, 0);
            }
            let PixelRows {
                depth,
                ids,
                bary,
                spans,
                depth_spans,
            } = rows_of_band;
            let rows = depth.len() / w;
            let mut held = rayon::current_thread_index()
                .and_then(|i| scratch.workers.get(i))
                .map(|m| m.lock().unwrap_or_else(|poisoned| poisoned.into_inner()));
            let mut own = SamplePlanes::default();
            let sample = held.as_deref_mut().unwrap_or(&mut own);
            sample.begin_band(band_len, w);
            // The four sample planes of the band, each drawn like a one-sample band.
            let mut planes = sample.bands(width, y0, band_len);
            for index in bins.band(band) {
                draw(&mut planes, index, &triangles[index as usize], rect, alpha);
            }
            let (mut tested, mut passed) = (0, 0);
            for plane in &mut planes {
                (tested, passed) = (tested + plane.tested, passed + plane.passed);
                for span in plane.spans.iter_mut() {
                    *span = RowSpan::between(span.start, span.end);
                }
            }
            resolve(&planes, triangles, y0, rows, ids, bary, depth, spans, edges);
            depth_spans[..rows].copy_from_slice(&spans[..rows]);
            if keep_depth {
                kept.extend_from_slice(&sample.depth);
            }
            (tested, passed)
        })
        .reduce(|| (0, 0), |a, b| (a.0 + b.0, a.1 + b.1))
}

/// Draws one triangle into the four sample planes.
fn draw(
    planes: &mut [Band; 4],
    index: u32,
    tri: &ScreenTriangle,
    rect: PixelRect,
    alpha: Option<AlphaContext<'_>>,
) {
    if let Some(ctx) = alpha {
        let draw = ctx.geometry.sources[index as usize].draw as usize;
        match ctx.draws[draw].material.alpha_mode {
            AlphaMode::Blend => return,
            AlphaMode::Mask { .. } => return draw_masked(planes, index, tri, rect, ctx),
            AlphaMode::Opaque => {}
        }
    }
    if !lanes::fits_lanes(tri) {
        // Beyond the lanes' exact range (Projection's guard band keeps triangles inside).
        for_each_sampled_pixel(tri, rect, |x, y, mask, z| {
            for (s, plane) in planes.iter_mut().enumerate() {
                if mask & (1 << s) != 0 {
                    plane.sample_fragment(index, x, y, z[s]);
                }
            }
        });
        return;
    }
    for (plane, &offset) in planes.iter_mut().zip(&SAMPLE_OFFSETS_4) {
        let moved = shifted(tri, offset);
        if let Some(coverage) = Coverage::new(&moved, rect) {
            plane.draw_opaque_lanes(index, &moved, &coverage, rect.x1);
        }
    }
}

/// An alpha-masked triangle: the alpha test once per pixel at its center (extrapolated
/// where the center is outside), then the depth test per covered sample.
fn draw_masked(
    planes: &mut [Band; 4],
    index: u32,
    tri: &ScreenTriangle,
    rect: PixelRect,
    ctx: AlphaContext<'_>,
) {
    let draw = &ctx.draws[ctx.geometry.sources[index as usize].draw as usize];
    for_each_sampled_pixel(tri, rect, |x, y, mask, z| {
        let b = barycentrics_at_pixel(tri, x, y);
        let surface = surface_of(ctx.geometry, ctx.draws, index, b);
        if surface.is_some_and(|s| !draw.passes_alpha_test(&s)) {
            for (s, plane) in planes.iter_mut().enumerate() {
                plane.tested += u64::from(mask >> s & 1);
            }
            return;
        }
        for (s, plane) in planes.iter_mut().enumerate() {
            if mask & (1 << s) == 0 {
                continue;
            }
            plane.sample_fragment(index, x, y, z[s]);
        }
    });
}

/// Resolves the band's samples into its per-pixel fields and edge list.
#[allow(clippy::too_many_arguments)]
fn resolve(
    planes: &[Band; 4],
    triangles: &[ScreenTriangle],
    y0: u32,
    rows: usize,
    ids: &mut [u32],
    bary: &mut [[f32; 2]],
    depth: &mut [f32],
    spans: &mut [RowSpan],
    edges: &mut Vec<EdgePixel>,
) {
    let w = planes[0].width as usize;
    for (row, out_span) in spans.iter_mut().enumerate().take(rows) {
        let span = planes
            .iter()
            .fold(RowSpan::EMPTY, |s, p| s.union(p.spans[row]));
        *out_span = span;
        let at = row * w;
        let y = y0 + row as u32;
        // The pixels whose samples all show triangle `run.0`, from column `run.1` on: their
        // centers' barycentrics are found together, the triangle set up once.
        let mut run = (NO_TRIANGLE, 0);
        let end_run = |run: (u32, usize), x: usize, bary: &mut [[f32; 2]]| {
            if run.0 != NO_TRIANGLE && run.1 < x {
                let tri = &triangles[run.0 as usize];
                lanes::center_barycentrics(tri, run.1 as u32, y, &mut bary[at + run.1..at + x]);
            }
        };
        // Pixel `x`'s triangle (or none, for an edge pixel), ending the run before it.
        let pixel = |run: &mut (u32, usize),
                     x: usize,
                     samples: [u32; 4],
                     single: bool,
                     ids: &mut [u32],
                     bary: &mut [[f32; 2]],
                     edges: &mut Vec<EdgePixel>| {
            let id = if single { samples[0] } else { NO_TRIANGLE };
            if id != run.0 {
                end_run(*run, x, bary);
                *run = (id, x);
            }
            ids[at + x] = id;
            if !single {
                edges.push(EdgePixel {
                    x: x as u32,
                    y,
                    triangles: samples,
                });
            }
        };
        let range = span.range();
        let mut x = range.start;
        while x < range.end {
            let i = at + x;
            if x + 4 <= range.end {
                // Four pixels at once: the nearest sample's depth, and which pixels' samples
                // all show one triangle.
                let depths = planes
                    .each_ref()
                    .map(|p| f32x4::from(<[f32; 4]>::try_from(&p.depth[i..i + 4]).expect("four")));
                let nearest = depths[0].min(depths[1]).min(depths[2]).min(depths[3]);
                depth[i..i + 4].copy_from_slice(&nearest.to_array());
                let t = planes.each_ref().map(|p| {
                    let quad: [u32; 4] = p.ids[i..i + 4].try_into().expect("four");
                    i32x4::from(bytemuck::cast::<_, [i32; 4]>(quad))
                });
                let single =
                    (t[0].cmp_eq(t[1]) & t[0].cmp_eq(t[2]) & t[0].cmp_eq(t[3])).move_mask() as u32;
                let first: [u32; 4] = bytemuck::cast(t[0].to_array());
                // Inside a triangle: all four single and of the run going on.
                if single == 0b1111 && first == [run.0; 4] {
                    ids[i..i + 4].copy_from_slice(&first);
                    x += 4;
                    continue;
                }
                let t: [[u32; 4]; 4] = t.map(|v| bytemuck::cast(v.to_array()));
                for (k, first) in first.into_iter().enumerate() {
                    let samples = [first, t[1][k], t[2][k], t[3][k]];
                    pixel(
                        &mut run,
                        x + k,
                        samples,
                        single >> k & 1 != 0,
                        ids,
                        bary,
                        edges,
                    );
                }
                x += 4;
                continue;
            }
            let samples = planes.each_ref().map(|p| p.ids[i]);
            depth[i] = planes.iter().fold(f32::INFINITY, |d, p| d.min(p.depth[i]));
            let single = samples.iter().all(|&t| t == samples[0]);
            pixel(&mut run, x, samples, single, ids, bary, edges);
            x += 1;
        }
        end_run(run, span.range().end, bary);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sample_planes_in_lanes_are_the_scalar_samples() {
        let (width, rows, y0) = (53u32, BAND_ROWS, 12u32);
        let rect = PixelRect {
            x0: 0,
            y0,
            x1: width,
            y1: y0 + rows,
        };
        let len = (width * rows) as usize;
        let mut rng = crate::test_support::Rng(0x0bad_5eed_1234_5678);
        let mut next = |m: u64| rng.below(m);
        for case in 0..200 {
            let (mut a, mut b) = (SamplePlanes::default(), SamplePlanes::default());
            a.begin_band(len, width as usize);
            b.begin_band(len, width as usize);
            let mut lanes = a.bands(width, y0, len);
            let mut scalar = b.bands(width, y0, len);
            let reach = [1, 4, 20, 70][case % 4] * 256;
            for index in 0..10 {
                let (cx, cy) = (
                    next(u64::from(width) * 256) as i32,
                    (y0 * 256) as i32 + next(u64::from(rows) * 256) as i32,
                );
                let mut tri = ScreenTriangle {
                    x: [0; 3],
                    y: [0; 3],
                    z: [0.0; 3],
                    inv_w: [1.0; 3],
                };
                for k in 0..3 {
                    tri.x[k] = cx + next(2 * reach) as i32 - reach as i32;
                    tri.y[k] = cy + next(2 * reach) as i32 - reach as i32;
                    tri.z[k] = next(1000) as f32 / 1000.0;
                }
                let area = (i64::from(tri.x[1]) - i64::from(tri.x[0]))
                    * (i64::from(tri.y[2]) - i64::from(tri.y[0]))
                    - (i64::from(tri.x[2]) - i64::from(tri.x[0]))
                        * (i64::from(tri.y[1]) - i64::from(tri.y[0]));
                if area < 0 {
                    tri.x.swap(1, 2);
                    tri.y.swap(1, 2);
                }
                draw(&mut lanes, index, &tri, rect, None);
                for_each_sampled_pixel(&tri, rect, |x, y, mask, z| {
                    for (s, plane) in scalar.iter_mut().enumerate() {
                        if mask & (1 << s) != 0 {
                            plane.sample_fragment(index, x, y, z[s]);
                        }
                    }
                });
            }
            for s in 0..4 {
                let (l, r) = (&lanes[s], &scalar[s]);
                assert_eq!(
                    (l.tested, l.passed),
                    (r.tested, r.passed),
                    "case {case} sample {s}"
                );
                let bits = |v: &[f32]| v.iter().map(|f| f.to_bits()).collect::<Vec<_>>();
                assert_eq!(bits(l.depth), bits(r.depth), "case {case} sample {s}");
                assert_eq!(l.ids, r.ids, "case {case} sample {s}");
                assert_eq!(l.spans, r.spans, "case {case} sample {s}");
            }
        }
    }
}
