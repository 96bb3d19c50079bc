//! Stage **Rasterization**: screen triangles to the visibility buffer. For every covered pixel
//! center: depth test ("less") and write, and the perspective-correct barycentrics stored for
//! Shading and Texturing. The target is cut into horizontal bands rasterized in parallel;
//! each band walks the triangles in submission order, so the result does not depend on the
//! thread count. Triangles of alpha-masked materials are alpha-tested per fragment (the
//! base color's alpha against the cutoff); blended materials are left to the blend pass.

/// Bresenham's algorithm for the pixels of one-pixel-wide lines (walked by Projection).
pub mod lines;

mod lanes;
mod msaa;
mod quad;
pub mod shadow_maps;
pub mod triangle;

use crate::surface::{DrawAssets, DrawInputs, surface_of};
use bevy_ecs::prelude::*;
pub(crate) use lanes::barycentrics_at_pixels;
use limner_engine::pipeline::{
    ActiveView, NO_TRIANGLE, ProjectedGeometry, RenderStats, RowSpan, ScreenTriangle,
    VisibilityBuffer, VisibilityBufferMut,
};
use limner_engine::{AlphaMode, Antialiasing, Profiler, RenderTarget, Stage, WorkerPool};
use rayon::prelude::*;
pub use triangle::{
    Coverage, PixelRect, barycentrics_at_pixel, bounding_rect, for_each_covered_pixel,
    for_each_sampled_pixel,
};

/// Rows per parallel band. Taller bands set up fewer triangles twice (once per band they
/// touch); 32 measured fastest at 1080p with two threads (16 and 64 rows: 2–5 % slower).
pub const BAND_ROWS: u32 = 32;
const _: () = assert!(
    BAND_ROWS.is_power_of_two(),
    "binning divides by it with a shift"
);

/// Perspective-correct barycentrics `(b1, b2)` of vertices 1 and 2 from screen-space ones:
/// `b_i ∝ λ_i / w_i` (`b0 = 1 − b1 − b2`).
#[inline]
pub fn perspective_correct(lambda: [f32; 3], inv_w: [f32; 3]) -> [f32; 2] {
    let q = [
        lambda[0] * inv_w[0],
        lambda[1] * inv_w[1],
        lambda[2] * inv_w[2],
    ];
    let sum = q[0] + q[1] + q[2];
    if sum > 0.0 {
        [q[1] / sum, q[2] / sum]
    } else {
        [lambda[1], lambda[2]]
    }
}

/// Rasterizes all triangles of [`ProjectedGeometry`] into the [`VisibilityBuffer`].
#[allow(clippy::too_many_arguments)]
pub fn rasterize(
    target: Res<RenderTarget>,
    pool: Res<WorkerPool>,
    profiler: Res<Profiler>,
    view: Res<ActiveView>,
    geometry: Res<ProjectedGeometry>,
    assets: DrawAssets,
    mut vis: ResMut<VisibilityBuffer>,
    aa: Res<Antialiasing>,
    mut stats: ResMut<RenderStats>,
    mut bins: Local<Bins>,
    mut sample_scratch: Local<msaa::SampleScratch>,
) {
    let n = aa.supersampling();
    let (width, height) = (target.width() * n, target.height() * n);
    let Some(view) = view.0 else {
        vis.begin_empty_frame(width, height);
        return;
    };
    let vp = view.viewport;
    let viewport = PixelRect {
        x0: vp.x,
        y0: vp.y,
        x1: vp.x + vp.width,
        y1: vp.y + vp.height,
    };
    if !aa.multisampled() && vis.samples.count != 0 {
        vis.samples.release();
    }
    let vis = vis.begin_frame(width, height);
    let triangles = &geometry.triangles;
    // Per-draw inputs are only needed when some draw is not opaque.
    let any_alpha = assets
        .table
        .draws
        .iter()
        .any(|d| d.material.alpha_mode != AlphaMode::Opaque);
    let draws = if any_alpha {
        assets.inputs()
    } else {
        Default::default()
    };
    let alpha = any_alpha.then_some(AlphaContext {
        geometry: &geometry,
        draws: &draws,
    });
    if aa.multisampled() {
        // The blend pass tests blended fragments against every sample's depth.
        let keep_depth = assets
            .table
            .draws
            .iter()
            .any(|d| d.material.alpha_mode == AlphaMode::Blend);
        let (tested, passed) = pool.install(|| {
            msaa::rasterize(
                vis,
                width,
                height,
                viewport,
                triangles,
                &mut bins,
                &mut sample_scratch,
                keep_depth,
                alpha,
                &profiler,
            )
        });
        stats.fragments_tested += tested;
        stats.fragments_passed += passed;
        return;
    }
    // One hand-over to the workers for both passes.
    let (tested, passed) = pool.install(|| {
        let bands = height.div_ceil(BAND_ROWS) as usize;
        bins.sort::<false>(triangles, viewport, bands);
        let bins = &*bins;
        PixelRows::of(vis, width, BAND_ROWS)
            .0
            .enumerate()
            .with_max_len(1)
            .map(|(band, mut rows_of_band)| {
                let _timing = profiler.task(Stage::Rasterization);
                rows_of_band.clear_drawn(width as usize);
                let (y0, rect) = rows_of_band.rect(band, width, viewport);
                if rect.y0 >= rect.y1 {
                    rows_of_band.mark_undrawn();
                    return (0, 0);
                }
                let PixelRows {
                    depth,
                    ids,
                    bary,
                    spans,
                    depth_spans,
                } = rows_of_band;
                // Widened per fragment by min/max from "nothing yet", made canonical below.
                spans.fill(RowSpan {
                    start: u32::MAX,
                    end: 0,
                });
                let mut rows_out = Band {
                    width,
                    y0,
                    depth,
                    ids,
                    bary,
                    spans,
                    tested: 0,
                    passed: 0,
                    alpha,
                };
                for index in bins.band(band) {
                    rows_out.draw(index, &triangles[index as usize], rect);
                }
                for (span, depth_span) in rows_out.spans.iter_mut().zip(depth_spans) {
                    *span = RowSpan::between(span.start, span.end);
                    *depth_span = *span;
                }
                (rows_out.tested, rows_out.passed)
            })
            .reduce(|| (0, 0), |a, b| (a.0 + b.0, a.1 + b.1))
    });
    stats.fragments_tested += tested;
    stats.fragments_passed += passed;
}

/// One band's rows of the visibility buffer's per-pixel fields, as a worker owns them.
struct PixelRows<'a> {
    depth: &'a mut [f32],
    ids: &'a mut [u32],
    bary: &'a mut [[f32; 2]],
    /// Per row, the columns drawn (an earlier frame's on entry).
    spans: &'a mut [RowSpan],
    /// Per row, where the depth may be below 1.0 (an earlier frame's on entry).
    depth_spans: &'a mut [RowSpan],
}

impl<'a> PixelRows<'a> {
    /// The visibility buffer's per-pixel fields cut into bands of `band_rows` rows of
    /// `width` pixels, for the workers, and its sample buffer.
    fn of(
        vis: VisibilityBufferMut<'a>,
        width: u32,
        band_rows: u32,
    ) -> (
        impl IndexedParallelIterator<Item = PixelRows<'a>>,
        &'a mut limner_engine::pipeline::SampleBuffer,
    ) {
        let band_len = (band_rows * width) as usize;
        let bands = vis
            .depth
            .par_chunks_mut(band_len)
            .zip(vis.triangle.par_chunks_mut(band_len))
            .zip(vis.barycentrics.par_chunks_mut(band_len))
            .zip(vis.spans.par_chunks_mut(band_rows as usize))
            .zip(vis.depth_dirty.par_chunks_mut(band_rows as usize))
            .map(|((((depth, ids), bary), spans), depth_spans)| PixelRows {
                depth,
                ids,
                bary,
                spans,
                depth_spans,
            });
        (bands, vis.samples)
    }

    /// Band `band`'s first row (bands of [`BAND_ROWS`] rows; the last may be shorter), and
    /// its rows (of `width` pixels) inside `viewport` as a rectangle (empty when the band
    /// lies outside it).
    fn rect(&self, band: usize, width: u32, viewport: PixelRect) -> (u32, PixelRect) {
        let y0 = band as u32 * BAND_ROWS;
        let rows = (self.depth.len() / width.max(1) as usize) as u32;
        let rect = PixelRect {
            x0: viewport.x0,
            x1: viewport.x1,
            y0: y0.max(viewport.y0),
            y1: (y0 + rows).min(viewport.y1),
        };
        (y0, rect)
    }

    /// Records that nothing was drawn in these rows (after [`Self::clear_drawn`]).
    fn mark_undrawn(&mut self) {
        self.spans.fill(RowSpan::EMPTY);
        self.depth_spans.fill(RowSpan::EMPTY);
    }

    /// Clears what an earlier frame drew in these rows (the rest of each row is clear
    /// already): each worker its own rows, no serial pass over the buffer. The depth buffer
    /// is the one drawn two frames ago (the frame shows the other). Barycentrics are left
    /// as they are: they mean nothing without a triangle.
    fn clear_drawn(&mut self, width: usize) {
        for (row, (span, depth_span)) in self.spans.iter().zip(self.depth_spans.iter()).enumerate()
        {
            let at = row * width;
            self.ids[at..][span.range()].fill(NO_TRIANGLE);
            self.depth[at..][depth_span.range()].fill(1.0);
        }
    }
}

/// Most triangles binned together by one worker.
const BIN_CHUNK: usize = 4 * 1024;

/// Fewest triangles binned together by one worker (below that the chunks' own cost
/// dominates).
const MIN_BIN_CHUNK: usize = 1024;

/// Sort-middle binning: the triangles that touch each band, in submission order, kept
/// between frames. The triangle stream is cut into chunks binned in parallel (a counting
/// sort each); a band's triangles are its part of every chunk, chunk after chunk.
#[derive(Default)]
pub struct Bins {
    chunks: Vec<ChunkBins>,
    /// Chunks in use this frame.
    used: usize,
}

/// The bins of one chunk of the triangle stream, as one flat array.
#[derive(Default)]
struct ChunkBins {
    /// `start[b]..start[b + 1]` indexes band `b`'s triangles in `triangles`.
    start: Vec<u32>,
    triangles: Vec<u32>,
    /// First and last band of each triangle (`u32::MAX` first: outside the viewport).
    spans: Vec<(u32, u32)>,
    /// Fill cursor per band while sorting.
    next: Vec<u32>,
}

impl Bins {
    /// Bins `triangles` into bands of [`BAND_ROWS`] rows by the rows their pixel centers (or,
    /// with `SAMPLED`, their 4× sample points) may fall in.
    fn sort<const SAMPLED: bool>(
        &mut self,
        triangles: &[ScreenTriangle],
        viewport: PixelRect,
        bands: usize,
    ) {
        // At least two chunks per worker while they are not too small, so that a small
        // frame's binning is shared too.
        let per_chunk = triangles
            .len()
            .div_ceil(2 * rayon::current_num_threads())
            .clamp(MIN_BIN_CHUNK, BIN_CHUNK);
        self.used = triangles.len().div_ceil(per_chunk);
        if self.chunks.len() < self.used {
            self.chunks.resize_with(self.used, ChunkBins::default);
        }
        self.chunks[..self.used]
            .par_iter_mut()
            .zip(triangles.par_chunks(per_chunk))
            .enumerate()
            .for_each(|(c, (bins, chunk))| {
                bins.sort::<SAMPLED>(chunk, c * per_chunk, viewport, bands)
            });
    }

    /// Band `band`'s triangles in submission order.
    fn band(&self, band: usize) -> impl Iterator<Item = u32> + '_ {
        self.chunks[..self.used]
            .iter()
            .flat_map(move |c| c.band(band).iter().copied())
    }
}

impl ChunkBins {
    /// Bins `triangles`, the stream's triangles from index `first` on.
    fn sort<const SAMPLED: bool>(
        &mut self,
        triangles: &[ScreenTriangle],
        first: usize,
        viewport: PixelRect,
        bands: usize,
    ) {
        self.spans.clear();
        self.spans.extend(triangles.iter().map(|t| {
            let rect = if SAMPLED {
                triangle::sample_bounding_rect(t, viewport)
            } else {
                bounding_rect(t, viewport)
            };
            match rect {
                // A constant power of two: shifts, not the divisions a run-time band
                // height cost (two per triangle: Rasterization 2–4 % with one thread).
                Some(r) => (r.y0 / BAND_ROWS, (r.y1 - 1) / BAND_ROWS),
                None => (u32::MAX, 0),
            }
        }));
        self.start.clear();
        self.start.resize(bands + 1, 0);
        for &(first_band, last) in &self.spans {
            if first_band != u32::MAX {
                for b in first_band..=last {
                    self.start[b as usize + 1] += 1;
                }
            }
        }
        for b in 0..bands {
            self.start[b + 1] += self.start[b];
        }
        self.triangles.clear();
        self.triangles.resize(self.start[bands] as usize, 0);
        self.next.clear();
        self.next.extend_from_slice(&self.start[..bands]);
        for (index, &(first_band, last)) in self.spans.iter().enumerate() {
            if first_band != u32::MAX {
                for b in first_band..=last {
                    self.triangles[self.next[b as usize] as usize] = (first + index) as u32;
                    self.next[b as usize] += 1;
                }
            }
        }
    }

    fn band(&self, band: usize) -> &[u32] {
        &self.triangles[self.start[band] as usize..self.start[band + 1] as usize]
    }
}

/// What the alpha test reads: which draw a triangle belongs to and its material inputs.
#[derive(Clone, Copy)]
struct AlphaContext<'a> {
    geometry: &'a ProjectedGeometry,
    draws: &'a [DrawInputs<'a>],
}

/// The rows of the visibility buffer one worker owns.
struct Band<'a> {
    width: u32,
    y0: u32,
    depth: &'a mut [f32],
    ids: &'a mut [u32],
    bary: &'a mut [[f32; 2]],
    /// The columns drawn in each row so far.
    spans: &'a mut [RowSpan],
    tested: u64,
    passed: u64,
    /// `Some` when some draw is alpha-masked or blended.
    alpha: Option<AlphaContext<'a>>,
}

impl Band<'_> {
    fn draw(&mut self, index: u32, tri: &ScreenTriangle, rect: PixelRect) {
        let masked = match self.alpha {
            None => None,
            Some(ctx) => {
                let draw = ctx.geometry.sources[index as usize].draw as usize;
                match ctx.draws[draw].material.alpha_mode {
                    AlphaMode::Blend => return,
                    AlphaMode::Mask { .. } => Some(ctx),
                    AlphaMode::Opaque => None,
                }
            }
        };
        if masked.is_none() && lanes::fits_lanes(tri) {
            if let Some(coverage) = Coverage::new(tri, rect) {
                self.draw_opaque_lanes(index, tri, &coverage, rect.x1);
            }
            return;
        }
        for_each_covered_pixel(tri, rect, |x, y, l| {
            self.fragment(index, tri, x, y, l, masked)
        });
    }

    /// Depth-tests and writes one fragment at screen-space barycentrics `l` (after the
    /// alpha test, for masked draws).
    #[inline]
    fn fragment(
        &mut self,
        index: u32,
        tri: &ScreenTriangle,
        x: u32,
        y: u32,
        l: [f32; 3],
        masked: Option<AlphaContext>,
    ) {
        self.tested += 1;
        let i = (y - self.y0) as usize * self.width as usize + x as usize;
        let z = l[0] * tri.z[0] + l[1] * tri.z[1] + l[2] * tri.z[2];
        if z < self.depth[i] {
            let b = perspective_correct(l, tri.inv_w);
            if let Some(ctx) = masked {
                let surface = surface_of(ctx.geometry, ctx.draws, index, b);
                let draw = &ctx.draws[ctx.geometry.sources[index as usize].draw as usize];
                if surface.is_some_and(|s| !draw.passes_alpha_test(&s)) {
                    return;
                }
            }
            self.passed += 1;
            let span = &mut self.spans[(y - self.y0) as usize];
            (span.start, span.end) = (span.start.min(x), span.end.max(x + 1));
            self.depth[i] = z;
            self.ids[i] = index;
            self.bary[i] = b;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bins_list_each_bands_triangles_in_submission_order() {
        // More triangles than one chunk holds, some outside the viewport, some tall.
        let viewport = PixelRect {
            x0: 0,
            y0: 0,
            x1: 64,
            y1: 200,
        };
        let bands = 200usize.div_ceil(BAND_ROWS as usize);
        let mut rng = crate::test_support::Rng(0x9e37_79b9u64);
        let mut next = |m: u64| rng.below(m);
        let triangles: Vec<ScreenTriangle> = (0..2 * BIN_CHUNK + 123)
            .map(|_| {
                let (x, y) = (next(80 * 256) as i32, next(240 * 256) as i32 - 20 * 256);
                let h = [2, 30, 120][next(3) as usize] * 256;
                ScreenTriangle {
                    x: [x, x + 512, x],
                    y: [y, y, y + h],
                    z: [0.5; 3],
                    inv_w: [1.0; 3],
                }
            })
            .collect();
        let mut bins = Bins::default();
        bins.sort::<false>(&triangles, viewport, bands);
        for band in 0..bands {
            let expected: Vec<u32> = (0..triangles.len() as u32)
                .filter(|&i| {
                    bounding_rect(&triangles[i as usize], viewport).is_some_and(|r| {
                        r.y0 / BAND_ROWS <= band as u32 && band as u32 <= (r.y1 - 1) / BAND_ROWS
                    })
                })
                .collect();
            assert!(!expected.is_empty(), "band {band}");
            assert_eq!(bins.band(band).collect::<Vec<_>>(), expected, "band {band}");
        }
    }
}
