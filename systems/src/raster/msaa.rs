//! Rasterization under 4× multisampling. A band's four samples per pixel (Vulkan's
//! standard locations) are kept together, each pixel's four depths and triangle ids side
//! by side, and each triangle is walked once for all four: over the pixels where some
//! sample may be inside (its edge functions raised to their greatest value at a pixel's
//! samples), each pixel's four samples are tested as one vector, by the same exact
//! integer edge functions and top-left rule as pixel centers, and depth-tested against the
//! triangle's depth plane ([`DepthPlane`]). Triangle after triangle, in submission order.
//! Alpha-masked triangles are tested once per pixel at its center (like a GPU's fragment
//! shader without sample shading) and then depth-tested per sample.
//!
//! Each band then resolves its pixels: where the four samples show one triangle, the
//! visibility buffer gets it with the barycentrics of the pixel center (what one sample per
//! pixel would store), so Shading shades it once as usual; where they differ (or some are
//! empty) the pixel is listed as an edge pixel and left out of the per-pixel fields. The
//! frame's depth is the nearest sample's.

use super::quad::{self, Quad};
use super::triangle::DepthPlane;
use super::{AlphaContext, Bins, PixelRect, PixelRows, lanes};
use super::{Coverage, barycentrics_at_pixel, for_each_sampled_pixel};
use crate::lane_masks::BITS_SET;
use crate::surface::surface_of;
use limner_engine::pipeline::{
    EdgePixel, NO_TRIANGLE, RowSpan, ScreenTriangle, VisibilityBufferMut,
};
use limner_engine::{AlphaMode, Profiler, Stage};
use rayon::prelude::*;
use wide::{CmpEq, CmpLt, f32x4, f64x4, i32x4};

/// Rows per parallel band: a band's samples (`BAND_ROWS · width · 32` bytes) stay in a
/// core's caches while its triangles are drawn.
pub(super) const BAND_ROWS: u32 = super::BAND_ROWS;

/// One worker's samples of a band, kept between bands and frames: a band's samples are
/// needed only while it is rasterized and resolved, so they stay in the worker's caches
/// instead of passing through memory in frame-sized buffers.
#[derive(Default)]
struct SampleBand {
    /// Per pixel of the band (row-major), its four samples' depths.
    depth: Vec<[f32; 4]>,
    /// Per pixel, its four samples' triangles: meaningful only where the sample's depth is
    /// below 1.0 (a sample is written only when its depth passes "less" against the
    /// cleared 1.0), so they are never cleared; the resolve reads uncovered samples as
    /// [`NO_TRIANGLE`] ([`SampleBand::triangles_at`]).
    ids: Vec<[u32; 4]>,
    /// Per row, columns that hold every sample drawn (the last band's on entry): from pixel
    /// to pixel where drawn one at a time, whole rows of a triangle's walk in lanes.
    spans: Vec<RowSpan>,
    width: u32,
    /// The band's first row.
    y0: u32,
    /// Samples depth-tested and passed.
    tested: u64,
    passed: u64,
    /// Whether the processor has AVX.
    avx: Option<quad::AvxToken>,
}

impl SampleBand {
    /// Sized for bands of `band_len` pixels (cleared when the size changes).
    fn size(&mut self, band_len: usize) {
        if self.depth.len() != band_len || self.spans.len() != BAND_ROWS as usize {
            self.depth = vec![[1.0; 4]; band_len];
            self.ids = vec![[NO_TRIANGLE; 4]; band_len];
            self.spans = vec![RowSpan::EMPTY; BAND_ROWS as usize];
        }
    }

    /// Samples for the band of `band_len` pixels in rows of `width` from row `y0`, their
    /// depths cleared where the last band drew (the triangles need no clearing, see
    /// [`Self::ids`]).
    fn begin_band(&mut self, band_len: usize, width: u32, y0: u32) {
        self.size(band_len);
        for (row, span) in self.spans.iter().enumerate() {
            let at = row * width as usize;
            self.depth[at..][span.range()].fill([1.0; 4]);
        }
        // Widened by min/max from "nothing yet", made canonical after drawing.
        self.spans.fill(RowSpan {
            start: u32::MAX,
            end: 0,
        });
        (self.width, self.y0, self.tested, self.passed) = (width, y0, 0, 0);
        self.avx = quad::AvxToken::detect();
    }

    /// Depth-tests and writes sample `s` of pixel `(x, y)` at depth `z`.
    #[inline]
    fn sample(&mut self, index: u32, x: u32, y: u32, s: usize, z: f32) {
        self.tested += 1;
        let row = (y - self.y0) as usize;
        let i = row * self.width as usize + x as usize;
        if z < self.depth[i][s] {
            self.passed += 1;
            self.depth[i][s] = z;
            self.ids[i][s] = index;
            self.widen_span(row, x, x + 1);
        }
    }

    /// The triangle each sample of pixel `i` shows ([`NO_TRIANGLE`] where none is drawn).
    #[inline(always)]
    fn triangles_at(&self, i: usize) -> [u32; 4] {
        let drawn = f32x4::from(self.depth[i]).cmp_lt(f32x4::ONE);
        let none: f32x4 = bytemuck::cast([NO_TRIANGLE; 4]);
        bytemuck::cast(drawn.blend(bytemuck::cast(self.ids[i]), none))
    }

    /// Widens row `row`'s drawn columns to `lo..hi` (nothing when that is empty).
    #[inline]
    fn widen_span(&mut self, row: usize, lo: u32, hi: u32) {
        let span = &mut self.spans[row];
        (span.start, span.end) = (span.start.min(lo), span.end.max(hi));
    }

    /// Draws one triangle.
    fn draw(
        &mut self,
        index: u32,
        tri: &ScreenTriangle,
        rect: PixelRect,
        alpha: Option<AlphaContext<'_>>,
    ) {
        if let Some(ctx) = alpha {
            let draw = ctx.geometry.sources[index as usize].draw as usize;
            match ctx.draws[draw].material.alpha_mode {
                AlphaMode::Blend => return,
                AlphaMode::Mask { .. } => return self.draw_masked(index, tri, rect, ctx),
                AlphaMode::Opaque => {}
            }
        }
        if !lanes::fits_lanes(tri) {
            // Beyond the lanes' exact range (Projection's guard band keeps triangles inside).
            for_each_sampled_pixel(tri, rect, |x, y, mask, z| {
                for (s, &z) in z.iter().enumerate() {
                    if mask & (1 << s) != 0 {
                        self.sample(index, x, y, s, z);
                    }
                }
            });
            return;
        }
        if let Some((coverage, offsets)) = Coverage::of_samples(tri, rect) {
            self.draw_opaque_lanes(index, tri, &coverage, &offsets);
        }
    }

    /// An opaque triangle, each pixel's four samples as one vector: per edge the raised
    /// value at the pixel center plus each sample's offset is the sample's exact edge
    /// value (whole numbers below 2⁵³, exact in `f64`), so coverage and depth are bit for
    /// bit [`for_each_sampled_pixel`]'s. With AVX where the processor has it.
    fn draw_opaque_lanes(
        &mut self,
        index: u32,
        tri: &ScreenTriangle,
        cov: &Coverage,
        offsets: &[[f64; 4]; 3],
    ) {
        #[cfg(target_arch = "x86_64")]
        if let Some(token) = self.avx {
            // SAFETY: the token exists only where the processor has AVX.
            return unsafe { self.draw_opaque_avx(token, index, tri, cov, offsets) };
        }
        self.walk::<f64x4>(index, tri, cov, offsets);
    }

    /// [`Self::walk`] compiled for AVX, its lanes in 256-bit registers; `_avx` proves the
    /// processor has them.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx")]
    fn draw_opaque_avx(
        &mut self,
        _avx: quad::AvxToken,
        index: u32,
        tri: &ScreenTriangle,
        cov: &Coverage,
        offsets: &[[f64; 4]; 3],
    ) {
        self.walk::<quad::Avx4>(index, tri, cov, offsets);
    }

    /// The walk of [`Self::draw_opaque_lanes`] in lanes `Q`.
    #[inline(always)]
    fn walk<Q: Quad>(
        &mut self,
        index: u32,
        tri: &ScreenTriangle,
        cov: &Coverage,
        offsets: &[[f64; 4]; 3],
    ) {
        let offsets = offsets.map(Q::from_array);
        let steps = cov.steps().map(|s| Q::splat(s as f64));
        let biases = cov.biases().map(|b| Q::splat(b as f64));
        let plane = DepthPlane::new(tri, cov.inv_area);
        let [z0, a1, a2] = [plane.z0, plane.a1, plane.a2].map(Q::splat);
        let width = self.width as usize;
        let ids = [index; 4];
        cov.rows(|y, run, e| {
            let row = (y - self.y0) as usize;
            let at = row * width;
            let mut ev: [Q; 3] = std::array::from_fn(|i| Q::splat(e[i] as f64) + offsets[i]);
            // Per lane, minus the samples tested and passed (all-ones lanes are −1).
            let (mut tested, mut passed) = (i32x4::ZERO, i32x4::ZERO);
            let pixels = at + run.start as usize..at + run.end as usize;
            let samples = self.depth[pixels.clone()]
                .iter_mut()
                .zip(&mut self.ids[pixels]);
            for (depths, triangles) in samples {
                // No branches on which samples are covered or nearer: along a triangle's
                // edges they change from pixel to pixel, and mispredicted branches cost
                // more than writing a pixel's samples back unchanged.
                let covered = Q::inside(&ev, &biases);
                let depth = (z0 + ev[1] * a1 + ev[2] * a2).to_f32();
                let old = f32x4::from(*depths);
                let nearer = depth.cmp_lt(old) & covered;
                *depths = nearer.blend(depth, old).to_array();
                let old_ids: f32x4 = bytemuck::cast(*triangles);
                *triangles = bytemuck::cast(nearer.blend(bytemuck::cast(ids), old_ids));
                tested -= bytemuck::cast::<f32x4, i32x4>(covered);
                passed -= bytemuck::cast::<f32x4, i32x4>(nearer);
                ev = [ev[0] + steps[0], ev[1] + steps[1], ev[2] + steps[2]];
            }
            let passed = passed.reduce_add() as u64;
            self.tested += tested.reduce_add() as u64;
            self.passed += passed;
            // The whole run counts as drawn where any sample of it passed: a drawn span
            // may hold pixels left as they were (their samples read as before), and
            // finding the first and last drawn pixel cost more per pixel than it saved.
            if passed > 0 {
                self.widen_span(row, run.start, run.end);
            }
        });
    }

    /// An alpha-masked triangle: the alpha test once per pixel at its center (extrapolated
    /// where the center is outside), then the depth test per covered sample.
    fn draw_masked(
        &mut self,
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
                self.tested += u64::from(BITS_SET[mask as usize & 15]);
                return;
            }
            for (s, &z) in z.iter().enumerate() {
                if mask & (1 << s) != 0 {
                    self.sample(index, x, y, s, z);
                }
            }
        });
    }

    /// Makes the drawn spans canonical (empty rows as [`RowSpan::EMPTY`]).
    fn end_band(&mut self) {
        for span in &mut self.spans {
            *span = RowSpan::between(span.start, span.end);
        }
    }
}

/// The workers' samples (see [`SampleBand`]), by rayon thread index, each locked only by
/// its own thread.
#[derive(Default)]
pub(crate) struct SampleScratch {
    workers: Vec<std::sync::Mutex<SampleBand>>,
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
    bins.sort::<true>(triangles, viewport, height.div_ceil(BAND_ROWS) as usize);
    let bins = &*bins;
    let w = width as usize;
    if scratch.workers.len() < rayon::current_num_threads() {
        scratch
            .workers
            .resize_with(rayon::current_num_threads(), Default::default);
    }
    // Every worker's samples sized here, not by the first band it happens to draw.
    for band in &mut scratch.workers {
        let band = band.get_mut().unwrap_or_else(|p| p.into_inner());
        band.size(band_len);
    }
    let scratch = &*scratch;
    bands
        .zip(samples.depth.par_iter_mut())
        .zip(samples.edges.par_iter_mut())
        .enumerate()
        .with_max_len(1)
        .map(|(band, ((mut rows_of_band, kept), edges))| {
            let _timing = profiler.task(Stage::Rasterization);
            edges.clear();
            kept.clear();
            let (y0, rect) = rows_of_band.rect(band, width, viewport);
            if rect.y0 >= rect.y1 {
                rows_of_band.clear_drawn(w);
                rows_of_band.mark_undrawn();
                if keep_depth {
                    kept.resize(4 * band_len, 1.0);
                }
                return (0, 0);
            }
            let rows = rows_of_band.depth.len() / w;
            let mut held = rayon::current_thread_index()
                .and_then(|i| scratch.workers.get(i))
                .map(|m| m.lock().unwrap_or_else(|poisoned| poisoned.into_inner()));
            let mut own = SampleBand::default();
            let sample = held.as_deref_mut().unwrap_or(&mut own);
            sample.begin_band(band_len, width, y0);
            for index in bins.band(band) {
                sample.draw(index, &triangles[index as usize], rect, alpha);
            }
            sample.end_band();
            resolve(sample, triangles, rows, rows_of_band, edges);
            if keep_depth {
                kept.extend(sample.depth.iter().flatten());
            }
            (sample.tested, sample.passed)
        })
        .reduce(|| (0, 0), |a, b| (a.0 + b.0, a.1 + b.1))
}

/// Resolves the band's samples into its per-pixel fields and edge list. Every pixel of a
/// row's drawn span is written; what an earlier frame drew outside it is cleared here, so
/// that no pixel is written twice.
fn resolve(
    band: &SampleBand,
    triangles: &[ScreenTriangle],
    rows: usize,
    out: PixelRows<'_>,
    edges: &mut Vec<EdgePixel>,
) {
    let w = band.width as usize;
    let PixelRows {
        ids,
        bary,
        depth,
        spans,
        depth_spans,
    } = out;
    for (row, (out_span, depth_span)) in spans.iter_mut().zip(depth_spans).enumerate().take(rows) {
        let span = band.spans[row];
        let at = row * w;
        for stale in out_span.outside(span) {
            ids[at..][stale].fill(NO_TRIANGLE);
        }
        for stale in depth_span.outside(span) {
            depth[at..][stale].fill(1.0);
        }
        (*out_span, *depth_span) = (span, span);
        let y = band.y0 + row as u32;
        let range = span.range();
        let mut x = range.start;
        // Four pixels at a time: their samples transposed into lanes, the nearest depth and
        // whether all four samples show one triangle found for all four at once; a branch
        // only where one of them is an edge pixel.
        while x + 4 <= range.end {
            let i = at + x;
            let group = resolve_four(band, i);
            depth[i..i + 4].copy_from_slice(&group.depth);
            ids[i..i + 4].copy_from_slice(&group.ids);
            if group.edges != 0 {
                let mut left = group.edges;
                while left != 0 {
                    let k = left.trailing_zeros() as usize;
                    left &= left - 1;
                    edges.push(EdgePixel {
                        x: (x + k) as u32,
                        y,
                        triangles: band.triangles_at(i + k),
                    });
                }
            }
            x += 4;
        }
        for x in x..range.end {
            let i = at + x;
            let [d0, d1, d2, d3] = band.depth[i];
            // Depths are never NaN: the plain comparison, SSE's `minss` (one instruction,
            // where `f32::min` also orders NaNs).
            let nearer = |a: f32, b: f32| if a < b { a } else { b };
            depth[i] = nearer(nearer(nearer(d0, d1), d2), d3);
            let samples = band.triangles_at(i);
            let single = samples == [samples[0]; 4];
            ids[i] = if single { samples[0] } else { NO_TRIANGLE };
            if !single {
                edges.push(EdgePixel {
                    x: x as u32,
                    y,
                    triangles: samples,
                });
            }
        }
        // The pixels whose samples all show one triangle, a run at a time: their centers'
        // barycentrics are found together, the triangle set up once.
        let row_ids = &ids[at + range.start..at + range.end];
        let row_bary = &mut bary[at + range.start..at + range.end];
        for_each_run(row_ids, |id, run| {
            let tri = &triangles[id as usize];
            let x0 = (range.start + run.start) as u32;
            lanes::center_barycentrics(tri, x0, y, &mut row_bary[run]);
        });
    }
}

/// Calls `f(id, run)` for each run of equal ids in `ids` that is not [`NO_TRIANGLE`], left
/// to right. Where the runs start is found 64 pixels at a time, four per vector compare,
/// and the starts are then taken from the bit mask one by one, with no branch per pixel
/// on whether it continues a run (callgrind's branch model: the resolve's mispredictions
/// −55 % at 10 000 triangles).
#[inline(always)]
fn for_each_run(ids: &[u32], mut f: impl FnMut(u32, std::ops::Range<usize>)) {
    let n = ids.len();
    if n == 0 {
        return;
    }
    let mut start = 0;
    // Pixels `base..base + 64` (from 1 on: pixel 0 always starts a run) per word.
    let mut base = 1;
    while base < n {
        let len = (n - base).min(64);
        let mut starts = 0u64;
        let mut k = 0;
        while k + 4 <= len {
            let p = base + k;
            let now = i32x4::from(load4(&ids[p..]));
            let before = i32x4::from(load4(&ids[p - 1..]));
            starts |= u64::from(!(now.cmp_eq(before).move_mask() as u32) & 0b1111) << k;
            k += 4;
        }
        for k in k..len {
            starts |= u64::from(ids[base + k] != ids[base + k - 1]) << k;
        }
        while starts != 0 {
            let at = base + starts.trailing_zeros() as usize;
            starts &= starts - 1;
            if ids[start] != NO_TRIANGLE {
                f(ids[start], start..at);
            }
            start = at;
        }
        base += 64;
    }
    if ids[start] != NO_TRIANGLE {
        f(ids[start], start..n);
    }
}

/// The first four ids of `ids` as lanes.
#[inline(always)]
fn load4(ids: &[u32]) -> [i32; 4] {
    let four: [u32; 4] = ids[..4].try_into().expect("four ids");
    four.map(|id| id as i32)
}

/// Four neighbouring pixels resolved together (see [`resolve_four`]).
struct FourPixels {
    /// Each pixel's nearest sample depth.
    depth: [f32; 4],
    /// The triangle all four samples of a pixel show, else [`NO_TRIANGLE`].
    ids: [u32; 4],
    /// Bit per pixel whose samples show more than one triangle (or some nothing).
    edges: u32,
}

/// Pixels `i..i + 4` of the band: the scalar resolve's results (the same `minss` order
/// for the depth), their samples transposed so that each lane is one pixel.
#[inline(always)]
fn resolve_four(band: &SampleBand, i: usize) -> FourPixels {
    let d: [f32x4; 4] = std::array::from_fn(|k| f32x4::from(band.depth[i + k]));
    let t: [i32x4; 4] = std::array::from_fn(|k| bytemuck::cast(band.ids[i + k]));
    let [d0, d1, d2, d3] = f32x4::transpose(d);
    let none = i32x4::splat(NO_TRIANGLE as i32);
    // A sample's triangle counts only where its depth is below the cleared 1.0.
    let shown =
        |d: f32x4, t: i32x4| bytemuck::cast::<f32x4, i32x4>(d.cmp_lt(f32x4::ONE)).blend(t, none);
    let [t0, t1, t2, t3] = i32x4::transpose(t);
    let (s0, s1, s2, s3) = (shown(d0, t0), shown(d1, t1), shown(d2, t2), shown(d3, t3));
    let single = s0.cmp_eq(s1) & s0.cmp_eq(s2) & s0.cmp_eq(s3);
    FourPixels {
        depth: d0.fast_min(d1).fast_min(d2).fast_min(d3).to_array(),
        ids: bytemuck::cast(single.blend(s0, none)),
        edges: !(single.move_mask() as u32) & 0b1111,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The band the tests draw into: `(width, rows, y0)`, a width that is no multiple of
    /// four.
    const TEST_BAND: (u32, u32, u32) = (53, BAND_ROWS, 12);

    /// [`TEST_BAND`]'s pixels.
    fn test_band_rect() -> PixelRect {
        let (width, rows, y0) = TEST_BAND;
        PixelRect {
            x0: 0,
            y0,
            x1: width,
            y1: y0 + rows,
        }
    }

    /// A random triangle with positive area around a random point of a band (`width`
    /// columns, `rows` rows from row `y0`): vertices within `reach` (1/256 pixel) of it,
    /// on the grid of 1/8 pixel where `on_grid`, depths in `[0, 1)`, `1/w` of 1.
    fn band_triangle(
        next: &mut impl FnMut(u64) -> u64,
        (width, rows, y0): (u32, u32, u32),
        reach: u64,
        on_grid: bool,
    ) -> ScreenTriangle {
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
            if on_grid {
                (tri.x[k], tri.y[k]) = (tri.x[k] & !31, tri.y[k] & !31);
            }
        }
        crate::test_support::orient_positive(&mut tri);
        tri
    }

    /// Random triangles of every size (from under a pixel to past the band) drawn by the
    /// four-sample walk (in AVX lanes where the processor has them, and in `wide`'s) and,
    /// sample by sample, through [`for_each_sampled_pixel`]: the same depth bits,
    /// triangles and counts, and drawn spans that hold the scalar path's.
    #[test]
    fn four_samples_in_lanes_are_the_scalar_samples() {
        let (width, rows, y0) = TEST_BAND;
        let rect = test_band_rect();
        let len = (width * rows) as usize;
        let mut rng = crate::test_support::Rng(0x0bad_5eed_1234_5678);
        let mut next = |m: u64| rng.below(m);
        let mut walks = [SampleBand::default(), SampleBand::default()];
        let mut scalar = SampleBand::default();
        for case in 0..200 {
            for walk in &mut walks {
                walk.begin_band(len, width, y0);
            }
            walks[1].avx = None;
            scalar.begin_band(len, width, y0);
            let reach = [1, 4, 20, 70][case % 4] * 256;
            for index in 0..10 {
                // Odd cases on a grid of 1/8 pixel: edges through sample points, where the
                // top-left rule decides.
                let tri = band_triangle(&mut next, (width, rows, y0), reach, case % 2 == 1);
                for walk in &mut walks {
                    walk.draw(index, &tri, rect, None);
                }
                for_each_sampled_pixel(&tri, rect, |x, y, mask, z| {
                    for (s, &z) in z.iter().enumerate() {
                        if mask & (1 << s) != 0 {
                            scalar.sample(index, x, y, s, z);
                        }
                    }
                });
            }
            scalar.end_band();
            assert!(scalar.passed > 0, "case {case} drew nothing");
            let bits = |v: &[[f32; 4]]| v.iter().flatten().map(|f| f.to_bits()).collect::<Vec<_>>();
            for (k, walk) in walks.iter_mut().enumerate() {
                walk.end_band();
                let counts = (walk.tested, walk.passed);
                assert_eq!(
                    counts,
                    (scalar.tested, scalar.passed),
                    "case {case} walk {k}"
                );
                assert_eq!(
                    bits(&walk.depth),
                    bits(&scalar.depth),
                    "case {case} walk {k}"
                );
                let shown =
                    |band: &SampleBand| (0..len).map(|i| band.triangles_at(i)).collect::<Vec<_>>();
                assert_eq!(shown(walk), shown(&scalar), "case {case} walk {k}");
                // The walk's spans hold the scalar ones (its rows' whole runs).
                for (row, (w, s)) in walk.spans.iter().zip(&scalar.spans).enumerate() {
                    let (w, s) = (w.range(), s.range());
                    assert!(
                        s.is_empty() || (w.start <= s.start && s.end <= w.end),
                        "case {case} walk {k} row {row}: {w:?} {s:?}"
                    );
                }
            }
        }
    }

    /// The resolve (four pixels at a time, runs' barycentrics together) against its
    /// definition pixel by pixel: nearest sample depth, the triangle of pixels whose four
    /// samples show one, that triangle's center barycentrics ([`barycentrics_at_pixel`]),
    /// and every other drawn pixel listed as an edge pixel in row order. Random overlapping
    /// triangles in a band whose width is no multiple of four.
    #[test]
    fn resolve_is_the_pixel_by_pixel_definition() {
        let (width, rows, y0) = TEST_BAND;
        let rect = test_band_rect();
        let len = (width * rows) as usize;
        let w = width as usize;
        let mut rng = crate::test_support::Rng(0x5eed_0f4e_501e);
        let mut next = |m: u64| rng.below(m);
        let mut band = SampleBand::default();
        let (mut edge_pixels, mut single_pixels) = (0, 0);
        for case in 0..60 {
            band.begin_band(len, width, y0);
            let reach = [2, 6, 30][case % 3] * 256;
            let mut triangles = Vec::new();
            for index in 0..12 {
                let mut tri = band_triangle(&mut next, (width, rows, y0), reach, false);
                tri.inv_w = [(); 3].map(|_| 0.25 + next(1000) as f32 / 500.0);
                band.draw(index, &tri, rect, None);
                triangles.push(tri);
            }
            band.end_band();
            let (mut depth, mut ids) = (vec![1.0f32; len], vec![NO_TRIANGLE; len]);
            let mut bary = vec![[f32::NAN; 2]; len];
            let (mut spans, mut depth_spans) = (
                vec![RowSpan::EMPTY; BAND_ROWS as usize],
                vec![RowSpan::EMPTY; BAND_ROWS as usize],
            );
            let mut edges = Vec::new();
            let out = PixelRows {
                depth: &mut depth,
                ids: &mut ids,
                bary: &mut bary,
                spans: &mut spans,
                depth_spans: &mut depth_spans,
            };
            resolve(&band, &triangles, rows as usize, out, &mut edges);
            let mut expected_edges = Vec::new();
            assert_eq!(spans, band.spans, "case {case}");
            for (row, span) in band.spans.iter().enumerate() {
                let y = y0 + row as u32;
                for x in span.range() {
                    let i = row * w + x;
                    let d = band.depth[i];
                    let nearest = d.into_iter().reduce(|a, b| if a < b { a } else { b });
                    assert_eq!(
                        depth[i].to_bits(),
                        nearest.unwrap().to_bits(),
                        "case {case} ({x}, {y})"
                    );
                    let samples = band.triangles_at(i);
                    if samples == [samples[0]; 4] {
                        assert_eq!(ids[i], samples[0], "case {case} ({x}, {y})");
                        if samples[0] != NO_TRIANGLE {
                            single_pixels += 1;
                            let b =
                                barycentrics_at_pixel(&triangles[samples[0] as usize], x as u32, y);
                            assert_eq!(
                                bary[i].map(f32::to_bits),
                                b.map(f32::to_bits),
                                "case {case} ({x}, {y})"
                            );
                        }
                    } else {
                        assert_eq!(ids[i], NO_TRIANGLE, "case {case} ({x}, {y})");
                        expected_edges.push(EdgePixel {
                            x: x as u32,
                            y,
                            triangles: samples,
                        });
                    }
                }
            }
            edge_pixels += expected_edges.len();
            assert_eq!(edges, expected_edges, "case {case}");
        }
        assert!(
            edge_pixels > 1000 && single_pixels > 1000,
            "{edge_pixels} {single_pixels}"
        );
    }

    /// [`for_each_run`] against a plain scan: rows of every length from 0 to 200 (across
    /// the 64-pixel words and the four-lane steps), runs of 1 to 9 ids drawn from a few
    /// (so that neighbouring runs often repeat an id two apart), gaps of [`NO_TRIANGLE`].
    #[test]
    fn runs_are_found_as_a_plain_scan_finds_them() {
        let mut rng = crate::test_support::Rng(0x5eed_0f20_0077);
        for len in 0..200usize {
            for _ in 0..8 {
                let mut ids = Vec::with_capacity(len);
                while ids.len() < len {
                    let id = match rng.below(5) {
                        0 => NO_TRIANGLE,
                        k => k as u32 + 10 * rng.below(3) as u32,
                    };
                    let run = 1 + rng.below(9) as usize;
                    ids.extend(std::iter::repeat_n(id, run.min(len - ids.len())));
                }
                let mut expected = Vec::new();
                let mut start = 0;
                for x in 1..=len {
                    if x == len || ids[x] != ids[start] {
                        if ids[start] != NO_TRIANGLE {
                            expected.push((ids[start], start..x));
                        }
                        start = x;
                    }
                }
                let mut found = Vec::new();
                for_each_run(&ids, |id, run| found.push((id, run)));
                assert_eq!(found, expected, "{ids:?}");
            }
        }
    }
}
