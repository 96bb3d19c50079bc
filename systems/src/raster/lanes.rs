//! Opaque triangles rasterized four pixels at a time: along each covered row the edge
//! functions, barycentrics, depth test and perspective correction run on SIMD vectors
//! (`wide`). The edge values are whole numbers below 2⁵³, so `f64` lanes hold them exactly;
//! every lane performs the scalar path's operations in the same order, so the visibility
//! buffer comes out bit-identical to [`super::for_each_covered_pixel`]'s.

use super::Band;
use super::triangle::{Coverage, edge_at};
use crate::lane_masks::{BITS_SET, lane_mask};
use limner_engine::pipeline::{SUBPIXEL_BITS, SUBPIXEL_ONE, ScreenTriangle};
use wide::{CmpGe, CmpGt, CmpLt, f32x4, f64x4};

/// Pixels tested together.
const LANES: u32 = 4;

/// How many rows ahead of the row being drawn its triangle's barycentrics are prefetched.
const PREFETCH_ROWS: usize = 2;

/// Narrower triangles are not prefetched for: their rows are a line or less, mostly
/// sharing lines with their neighbours.
const PREFETCH_WIDTH: u32 = 16;

/// Barycentric pairs in a 64-byte cache line.
const PAIRS_PER_LINE: usize = 64 / std::mem::size_of::<[f32; 2]>();

/// Asks for the cache line of `p`, to be written (a hint: it never faults). The baseline
/// x86-64 target has no `prefetchw`; its read prefetch brings an unshared line in a state
/// that a store needs no further request for.
#[inline(always)]
fn prefetch_for_write<T>(p: &T) {
    #[cfg(target_arch = "x86_64")]
    // SAFETY: SSE is part of the x86-64 baseline; a prefetch reads nothing.
    unsafe {
        use std::arch::x86_64::{_MM_HINT_ET0, _mm_prefetch};
        _mm_prefetch::<_MM_HINT_ET0>((p as *const T).cast::<i8>());
    }
    #[cfg(not(target_arch = "x86_64"))]
    let _ = p;
}

/// Fixed-point coordinates below this keep every edge value under 2⁵³ (exact in `f64`).
const EXACT_COORDINATE: u32 = 1 << 24;

/// Whether [`Band::draw_opaque_lanes`] can take the triangle (the guard band keeps every
/// triangle Projection emits well inside).
pub(super) fn fits_lanes(tri: &ScreenTriangle) -> bool {
    tri.x
        .iter()
        .chain(&tri.y)
        .all(|c| c.unsigned_abs() < EXACT_COORDINATE)
}

/// A triangle's per-lane constants, set up once for all its blocks.
struct Lanes {
    offsets: [f64x4; 3],
    /// Change of the edge values from one block to the next.
    block_steps: [f64x4; 3],
    biases: [f64x4; 3],
    inv_area: f64x4,
    z: [f32x4; 3],
    inv_w: [f32x4; 3],
}

impl Lanes {
    fn new(tri: &ScreenTriangle, cov: &Coverage) -> Self {
        let steps = cov.steps();
        let lane = f64x4::from([0.0, 1.0, 2.0, 3.0]);
        Self {
            offsets: steps.map(|s| f64x4::splat(s as f64) * lane),
            block_steps: steps.map(|s| f64x4::splat((s * i64::from(LANES)) as f64)),
            biases: cov.biases().map(|b| f64x4::splat(b as f64)),
            inv_area: f64x4::splat(cov.inv_area),
            z: tri.z.map(f32x4::splat),
            inv_w: tri.inv_w.map(f32x4::splat),
        }
    }

    /// Edge values of the four pixels from `e` (the first one's) on.
    #[inline]
    fn edges(&self, e: [i64; 3]) -> [f64x4; 3] {
        std::array::from_fn(|i| f64x4::splat(e[i] as f64) + self.offsets[i])
    }

    /// Bit per lane whose pixel center is inside the triangle.
    #[inline]
    fn covered(&self, ev: &[f64x4; 3]) -> u32 {
        let b = &self.biases;
        (ev[0].cmp_ge(b[0]) & ev[1].cmp_ge(b[1]) & ev[2].cmp_ge(b[2])).move_mask() as u32
    }
}

/// `f64` lanes to `f32` ones, each rounded as `as f32` rounds it.
#[inline(always)]
pub(super) fn to_f32(v: f64x4) -> f32x4 {
    f32x4::from(v.to_array().map(|v| v as f32))
}

/// Perspective-correct barycentrics `(b1, b2)` from screen-space ones `l1, l2`, four lanes
/// at a time: [`super::perspective_correct`]'s operations, lane by lane.
#[inline(always)]
fn perspective_lanes(l1: f32x4, l2: f32x4, inv_w: &[f32x4; 3]) -> [f32x4; 2] {
    let l0 = f32x4::ONE - l1 - l2;
    let q = [l0 * inv_w[0], l1 * inv_w[1], l2 * inv_w[2]];
    let sum = q[0] + q[1] + q[2];
    let positive = sum.cmp_gt(f32x4::ZERO);
    [
        positive.blend(q[1] / sum, l1),
        positive.blend(q[2] / sum, l2),
    ]
}

/// The barycentrics [`super::barycentrics_at_pixel`] gives the centers of the pixels from
/// column `x0` on in row `y`, one per element of `out`, bit for bit: the triangle set up
/// once for the run and its pixels done four at a time (multisampling's resolve, which
/// gives each pixel whose samples all show one triangle the barycentrics of its center).
/// Not inlined: the resolve's per-pixel loop stays small around its calls.
#[inline(never)]
pub(super) fn center_barycentrics(tri: &ScreenTriangle, x0: u32, y: u32, out: &mut [[f32; 2]]) {
    if !fits_lanes(tri) {
        for (k, slot) in out.iter_mut().enumerate() {
            *slot = super::barycentrics_at_pixel(tri, x0 + k as u32, y);
        }
        return;
    }
    let [ax, bx, cx] = tri.x.map(i64::from);
    let [ay, by, cy] = tri.y.map(i64::from);
    let area = (bx - ax) * (cy - ay) - (cx - ax) * (by - ay);
    if area <= 0 {
        out.fill([0.0; 2]);
        return;
    }
    let half = i64::from(SUBPIXEL_ONE / 2);
    let (px, py) = (
        (i64::from(x0) << SUBPIXEL_BITS) + half,
        (i64::from(y) << SUBPIXEL_BITS) + half,
    );
    let inv_area = 1.0 / area as f64;
    // The edges opposite vertices 1 and 2, at the first center, and their steps per pixel.
    let (mut e1, mut e2) = (
        edge_at(cx, cy, ax, ay, px, py),
        edge_at(ax, ay, bx, by, px, py),
    );
    let one = i64::from(SUBPIXEL_ONE);
    let (s1, s2) = ((cy - ay) * one, (ay - by) * one);
    let lane = f64x4::from([0.0, 1.0, 2.0, 3.0]);
    let (o1, o2) = (
        f64x4::splat(s1 as f64) * lane,
        f64x4::splat(s2 as f64) * lane,
    );
    let inv = f64x4::splat(inv_area);
    let inv_w = tri.inv_w.map(f32x4::splat);
    let block = |e1: i64, e2: i64| {
        // Whole numbers below 2⁵³ (`fits_lanes`): exact in `f64`, as the scalar `i64`s.
        let l1 = to_f32((f64x4::splat(e1 as f64) + o1) * inv);
        let l2 = to_f32((f64x4::splat(e2 as f64) + o2) * inv);
        let [b1, b2] = perspective_lanes(l1, l2, &inv_w);
        let (b1, b2) = (b1.to_array(), b2.to_array());
        std::array::from_fn::<_, 4, _>(|k| [b1[k], b2[k]])
    };
    let mut blocks = out.chunks_exact_mut(LANES as usize);
    for slots in &mut blocks {
        slots.copy_from_slice(&block(e1, e2));
        e1 += s1 * i64::from(LANES);
        e2 += s2 * i64::from(LANES);
    }
    // The last one to three pixels from a whole block too: each lane is the scalar path's
    // operations, so its first lanes are those pixels' values.
    let rest = blocks.into_remainder();
    if !rest.is_empty() {
        let n = rest.len();
        rest.copy_from_slice(&block(e1, e2)[..n]);
    }
}

/// The barycentrics [`super::barycentrics_at_pixel`] gives each triangle `ids[k]` of
/// `triangles` at the center of pixel `centers[k]` (`[x, y]`), bit for bit, into `out[k]`:
/// four pixels of any triangles at a time, so that their divisions share vectors
/// (multisampling's edge pixels, each with its own few triangles).
pub(crate) fn barycentrics_at_pixels(
    triangles: &[ScreenTriangle],
    ids: &[u32],
    centers: &[[u32; 2]],
    out: &mut [[f32; 2]],
) {
    let mut groups = ids.chunks_exact(LANES as usize);
    let mut at = centers.chunks_exact(LANES as usize);
    let mut slots = out.chunks_exact_mut(LANES as usize);
    for ((group, at), slots) in (&mut groups).zip(&mut at).zip(&mut slots) {
        // Per lane: the exact area and edge values (`i64`), then the scalar path's
        // floating-point operations on all four at once.
        let (mut area, mut e1, mut e2) = ([1.0f64; 4], [0.0f64; 4], [0.0f64; 4]);
        let mut inv_w = [[0.0f32; 4]; 3];
        let mut flat = [false; 4];
        for (k, (&id, &[x, y])) in group.iter().zip(at).enumerate() {
            let tri = &triangles[id as usize];
            let [ax, bx, cx] = tri.x.map(i64::from);
            let [ay, by, cy] = tri.y.map(i64::from);
            let a = (bx - ax) * (cy - ay) - (cx - ax) * (by - ay);
            flat[k] = a <= 0;
            let half = i64::from(SUBPIXEL_ONE / 2);
            let (px, py) = (
                (i64::from(x) << SUBPIXEL_BITS) + half,
                (i64::from(y) << SUBPIXEL_BITS) + half,
            );
            area[k] = a as f64;
            e1[k] = edge_at(cx, cy, ax, ay, px, py) as f64;
            e2[k] = edge_at(ax, ay, bx, by, px, py) as f64;
            for (v, w) in inv_w.iter_mut().zip(tri.inv_w) {
                v[k] = w;
            }
        }
        let inv_area = f64x4::ONE / f64x4::from(area);
        let l1 = to_f32(f64x4::from(e1) * inv_area);
        let l2 = to_f32(f64x4::from(e2) * inv_area);
        let [b1, b2] = perspective_lanes(l1, l2, &inv_w.map(f32x4::from));
        let (b1, b2) = (b1.to_array(), b2.to_array());
        for (k, slot) in slots.iter_mut().enumerate() {
            *slot = if flat[k] { [0.0; 2] } else { [b1[k], b2[k]] };
        }
    }
    let rest = groups.remainder().iter().zip(at.remainder());
    for ((&id, &[x, y]), slot) in rest.zip(slots.into_remainder()) {
        *slot = super::barycentrics_at_pixel(&triangles[id as usize], x, y);
    }
}

impl Band<'_> {
    /// Rasterizes an opaque triangle into the band's rows. Blocks of pixels may reach past
    /// the triangle's bounding box (its edge functions mask them) up to column `limit`.
    pub(super) fn draw_opaque_lanes(
        &mut self,
        index: u32,
        tri: &ScreenTriangle,
        cov: &Coverage,
        limit: u32,
    ) {
        let lanes = Lanes::new(tri, cov);
        let width = cov.rect.x1 - cov.rect.x0;
        if width <= LANES && cov.rect.x0 + LANES <= limit {
            self.draw_narrow(index, &lanes, cov);
        } else if width >= PREFETCH_WIDTH {
            self.draw_rows::<true>(index, tri, &lanes, cov, limit);
        } else {
            self.draw_rows::<false>(index, tri, &lanes, cov, limit);
        }
    }

    /// Walks the triangle's rows in blocks of four pixels; with `PREFETCH`, asks for the
    /// barycentrics' cache lines of the rows ahead.
    #[inline(always)]
    fn draw_rows<const PREFETCH: bool>(
        &mut self,
        index: u32,
        tri: &ScreenTriangle,
        lanes: &Lanes,
        cov: &Coverage,
        limit: u32,
    ) {
        let steps = cov.steps();
        cov.rows(|y, run, e| {
            let (mut lo, mut hi) = (u32::MAX, 0);
            // Blocks from the run's start while they stay left of `limit`; all but the last
            // are inside (the run's ends are exact) and need no edge test.
            let fit = (limit.saturating_sub(run.start) / LANES)
                .min(run.len().div_ceil(LANES as usize) as u32);
            let whole = fit.min(run.len() as u32 / LANES);
            let mut ev = lanes.edges(e);
            let row = (y - self.y0) as usize * self.width as usize;
            // The barycentrics two rows down, where this triangle goes next: no clear brought
            // their cache lines in, and a store that must first read its line waits on
            // memory (Rasterization −4 % at 10 000 triangles).
            let ahead = row + PREFETCH_ROWS * self.width as usize;
            if PREFETCH && ahead + run.end as usize <= self.bary.len() {
                // A plain loop: `step_by`'s iterator cost a dozen instructions per line.
                let mut at = ahead + run.start as usize;
                while at < ahead + run.end as usize {
                    prefetch_for_write(&self.bary[at]);
                    at += PAIRS_PER_LINE;
                }
            }
            for k in 0..whole {
                let x = run.start + k * LANES;
                self.block(index, lanes, row, x, &ev, 0b1111, (&mut lo, &mut hi));
                for (e, step) in ev.iter_mut().zip(&lanes.block_steps) {
                    *e += *step;
                }
            }
            let mut x = run.start + whole * LANES;
            if whole < fit {
                let covered = (1 << (run.end - x)) - 1;
                self.block(index, lanes, row, x, &ev, covered, (&mut lo, &mut hi));
                x = run.end;
            }
            // Every pixel of the run up to here was inside: counted once per row.
            self.tested += u64::from(x - run.start);
            // The last pixels before the rectangle's edge, one at a time.
            let mut e = std::array::from_fn(|i| e[i] + steps[i] * i64::from(x - run.start));
            while x < run.end {
                self.fragment(index, tri, x, y, cov.lambda(&e), None);
                for i in 0..3 {
                    e[i] += steps[i];
                }
                x += 1;
            }
            self.widen_span(y, lo, hi);
        });
    }

    /// The small-triangle path: a bounding box at most one block wide is tested a whole
    /// row at a time from its first column, with no search for where each row enters.
    fn draw_narrow(&mut self, index: u32, lanes: &Lanes, cov: &Coverage) {
        let r = cov.rect;
        let in_box = (1u32 << (r.x1 - r.x0)) - 1;
        let (mut e, step_y) = (cov.origin(), cov.steps_y());
        for y in r.y0..r.y1 {
            let ev = lanes.edges(e);
            let covered = lanes.covered(&ev) & in_box;
            self.tested += u64::from(BITS_SET[covered as usize]);
            if covered != 0 {
                let (mut lo, mut hi) = (u32::MAX, 0);
                let row = (y - self.y0) as usize * self.width as usize;
                self.block(index, lanes, row, r.x0, &ev, covered, (&mut lo, &mut hi));
                self.widen_span(y, lo, hi);
            }
            for i in 0..3 {
                e[i] += step_y[i];
            }
        }
    }

    /// Depth-tests and writes the `covered` lanes of the four pixels from column `x` of the
    /// row that starts at pixel `row` of the band (edge values `ev`), widening `lo..hi` to
    /// the columns written. The caller counts the `covered` pixels as tested.
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    fn block(
        &mut self,
        index: u32,
        lanes: &Lanes,
        row: usize,
        x: u32,
        ev: &[f64x4; 3],
        covered: u32,
        (lo, hi): (&mut u32, &mut u32),
    ) {
        let l1 = to_f32(ev[1] * lanes.inv_area);
        let l2 = to_f32(ev[2] * lanes.inv_area);
        let l0 = f32x4::ONE - l1 - l2;
        let z = &lanes.z;
        let depth = l0 * z[0] + l1 * z[1] + l2 * z[2];
        let at = row + x as usize;
        let old = f32x4::from(<[f32; 4]>::try_from(&self.depth[at..at + 4]).expect("four pixels"));
        let nearer_lanes = depth.cmp_lt(old) & lane_mask(covered);
        let nearer = nearer_lanes.move_mask() as u32;
        if nearer == 0 {
            return;
        }
        let ids: &mut [u32; 4] = (&mut self.ids[at..at + 4]).try_into().expect("four pixels");
        let pairs: &mut [[f32; 2]; 4] = (&mut self.bary[at..at + 4])
            .try_into()
            .expect("four pixels");
        let bary = {
            let [b1, b2] = perspective_lanes(l1, l2, &lanes.inv_w);
            let (b1, b2) = (b1.to_array(), b2.to_array());
            let bary = std::array::from_fn::<_, 4, _>(|k| [b1[k], b2[k]]);
            bytemuck::cast::<_, [f32x4; 2]>(bary)
        };
        if nearer == 0b1111 {
            // The usual case inside a triangle: whole vectors, no select.
            self.depth[at..at + 4].copy_from_slice(&depth.to_array());
            *ids = [index; 4];
            *pairs = bytemuck::cast(bary);
            self.passed += u64::from(LANES);
            (*lo, *hi) = ((*lo).min(x), (*hi).max(x + LANES));
            return;
        }
        // Some lanes only: every lane is written, the others with what they held (the
        // four pixels lie in the band's row, inside `limit`), so no branch per lane.
        let select = |old: f32x4, new: f32x4, mask: f32x4| mask.blend(new, old);
        self.depth[at..at + 4].copy_from_slice(&select(old, depth, nearer_lanes).to_array());
        let old_ids: f32x4 = bytemuck::cast(*ids);
        *ids = bytemuck::cast(select(old_ids, bytemuck::cast([index; 4]), nearer_lanes));
        let old_pairs: [f32x4; 2] = bytemuck::cast(*pairs);
        // Each pixel's mask twice, for its pair.
        let m = nearer_lanes.to_array();
        let pair_masks = [
            f32x4::from([m[0], m[0], m[1], m[1]]),
            f32x4::from([m[2], m[2], m[3], m[3]]),
        ];
        *pairs = bytemuck::cast([
            select(old_pairs[0], bary[0], pair_masks[0]),
            select(old_pairs[1], bary[1], pair_masks[1]),
        ]);
        self.passed += u64::from(BITS_SET[nearer as usize]);
        *lo = (*lo).min(x + nearer.trailing_zeros());
        *hi = (*hi).max(x + 32 - nearer.leading_zeros());
    }

    /// Widens row `y`'s drawn columns to `lo..hi` (nothing when `lo..hi` is empty).
    #[inline]
    fn widen_span(&mut self, y: u32, lo: u32, hi: u32) {
        let span = &mut self.spans[(y - self.y0) as usize];
        (span.start, span.end) = (span.start.min(lo), span.end.max(hi));
    }
}

#[cfg(test)]
mod tests {
    use super::super::{PixelRect, for_each_covered_pixel};
    use super::*;
    use limner_engine::pipeline::{NO_TRIANGLE, RowSpan};

    /// Buffers of one band.
    struct Buffers {
        depth: Vec<f32>,
        ids: Vec<u32>,
        bary: Vec<[f32; 2]>,
        spans: Vec<RowSpan>,
    }

    fn buffers(width: u32, rows: u32) -> Buffers {
        let n = (width * rows) as usize;
        Buffers {
            depth: vec![1.0; n],
            ids: vec![NO_TRIANGLE; n],
            bary: vec![[0.0; 2]; n],
            // What Rasterization starts each band with.
            spans: vec![
                RowSpan {
                    start: u32::MAX,
                    end: 0
                };
                rows as usize
            ],
        }
    }

    fn band(b: &mut Buffers, width: u32, y0: u32) -> Band<'_> {
        Band {
            width,
            y0,
            depth: &mut b.depth,
            ids: &mut b.ids,
            bary: &mut b.bary,
            spans: &mut b.spans,
            tested: 0,
            passed: 0,
            alpha: None,
        }
    }

    /// A triangle whose corners lie within `reach` subpixels of (5000, 5000), with `1/w`
    /// from 0.01 to 10 (all zero in every seventh `case`: the fallback to screen-space
    /// weights).
    fn random_triangle(
        next: &mut impl FnMut(u64) -> u64,
        reach: u64,
        case: usize,
    ) -> ScreenTriangle {
        let mut tri = ScreenTriangle {
            x: [0; 3],
            y: [0; 3],
            z: [0.5; 3],
            inv_w: [0.0; 3],
        };
        for k in 0..3 {
            tri.x[k] = 5000 + next(2 * reach) as i32 - reach as i32;
            tri.y[k] = 5000 + next(2 * reach) as i32 - reach as i32;
            tri.inv_w[k] = (1 + next(1000)) as f32 / 100.0;
        }
        if case.is_multiple_of(7) {
            tri.inv_w = [0.0; 3];
        }
        tri
    }

    #[test]
    fn center_barycentrics_are_the_ones_of_each_pixel() {
        let mut rng = crate::test_support::Rng(0x51ed_270b_2718_2818);
        let mut next = |m: u64| rng.below(m);
        for case in 0..500 {
            let tri = random_triangle(&mut next, [2, 9, 60, 400][case % 4] * 256, case);
            let (x0, y, len) = (next(40) as u32, next(40) as u32, next(23) as usize);
            let mut got = vec![[f32::NAN; 2]; len];
            center_barycentrics(&tri, x0, y, &mut got);
            for (k, b) in got.iter().enumerate() {
                let expected = super::super::barycentrics_at_pixel(&tri, x0 + k as u32, y);
                assert_eq!(
                    b.map(f32::to_bits),
                    expected.map(f32::to_bits),
                    "case {case}, pixel {k}"
                );
            }
        }
    }

    #[test]
    fn barycentrics_of_mixed_pixels_are_the_ones_of_each_pixel() {
        let mut rng = crate::test_support::Rng(0x7f4a_7c15_9e37_79b9);
        let mut next = |m: u64| rng.below(m);
        // Large, small and flat triangles, some far outside the lanes' exact range (up to
        // 2³⁰ in fixed point, where products of `f64`s would round).
        let triangles: Vec<ScreenTriangle> = (0..40)
            .map(|case| {
                let reach = [2, 9, 60, 400, 30_000, 2_000_000][case % 6] * 256;
                let mut tri = random_triangle(&mut next, reach, case);
                if case % 11 == 0 {
                    tri.x = [tri.x[0]; 3]; // no area
                }
                tri
            })
            .chain([ScreenTriangle {
                // Area 1 in whole numbers, as the difference of two products of about 2⁶⁰,
                // which in `f64` round to one another.
                x: [0, 1 << 30, (1 << 30) + 1],
                y: [0, (1 << 30) - 1, 1 << 30],
                z: [0.5; 3],
                inv_w: [1.0; 3],
            }])
            .collect();
        for len in 0..30 {
            let pixels: Vec<(u32, u32, u32)> = (0..len)
                .map(|_| (next(41) as u32, next(60) as u32, next(60) as u32))
                .collect();
            let ids: Vec<u32> = pixels.iter().map(|p| p.0).collect();
            let centers: Vec<[u32; 2]> = pixels.iter().map(|p| [p.1, p.2]).collect();
            let mut got = vec![[f32::NAN; 2]; len];
            barycentrics_at_pixels(&triangles, &ids, &centers, &mut got);
            for (b, &(id, x, y)) in got.iter().zip(&pixels) {
                let expected = super::super::barycentrics_at_pixel(&triangles[id as usize], x, y);
                assert_eq!(
                    b.map(f32::to_bits),
                    expected.map(f32::to_bits),
                    "{id} {x} {y}"
                );
            }
        }
    }

    #[test]
    fn lanes_write_what_the_scalar_path_writes() {
        let (width, rows, y0) = (61, 24, 8);
        let rect = PixelRect {
            x0: 0,
            y0,
            x1: width,
            y1: y0 + rows,
        };
        let mut rng = crate::test_support::Rng(0x1234_5678_9abc_def0u64);
        let mut next = |m: u64| rng.below(m);
        for case in 0..300 {
            let (mut a, mut b) = (buffers(width, rows), buffers(width, rows));
            let mut lanes = band(&mut a, width, y0);
            let mut scalar = band(&mut b, width, y0);
            // Tiny (one block wide), small, large and sliver triangles, partly outside the band, overlapping.
            let reach = [2, 8, 40, 90][case % 4] * 256;
            for index in 0..12 {
                let mut tri = ScreenTriangle {
                    x: [0; 3],
                    y: [0; 3],
                    z: [0.0; 3],
                    inv_w: [0.0; 3],
                };
                let (cx, cy) = (
                    next(width as u64 * 256) as i32,
                    (y0 * 256) as i32 + next(rows as u64 * 256) as i32,
                );
                for k in 0..3 {
                    tri.x[k] = cx + next(2 * reach) as i32 - reach as i32;
                    tri.y[k] = cy + next(2 * reach) as i32 - reach as i32;
                    tri.z[k] = next(1000) as f32 / 1000.0;
                    tri.inv_w[k] = (1 + next(1000)) as f32 / 100.0;
                }
                // Projection emits positive areas only.
                crate::test_support::orient_positive(&mut tri);
                if let Some(coverage) = Coverage::new(&tri, rect) {
                    lanes.draw_opaque_lanes(index, &tri, &coverage, rect.x1);
                }
                for_each_covered_pixel(&tri, rect, |x, y, l| {
                    scalar.fragment(index, &tri, x, y, l, None)
                });
            }
            assert_eq!(
                (lanes.tested, lanes.passed),
                (scalar.tested, scalar.passed),
                "case {case}"
            );
            assert!(lanes.passed > 0 || case % 4 < 2, "case {case} drew nothing");
            let bits = |v: &[f32]| v.iter().map(|f| f.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(lanes.depth), bits(scalar.depth), "case {case}");
            assert_eq!(lanes.ids, scalar.ids, "case {case}");
            let flat = |v: &[[f32; 2]]| v.iter().flatten().map(|f| f.to_bits()).collect::<Vec<_>>();
            assert_eq!(flat(lanes.bary), flat(scalar.bary), "case {case}");
            assert_eq!(lanes.spans, scalar.spans, "case {case}");
        }
    }
}
