//! Shading's rows eight or sixteen pixels at a time, whichever Phong triangles they show:
//! each of the block's few triangles is interpolated on all lanes and masks keep each
//! lane's own, so a block needs no run of one triangle. Runs of small triangles are a few
//! pixels long; lighting them run by run cost a call, a broadcast of the triangle's
//! constants and a partly used block per run, and their last pixels went through the
//! [`super::PhongBatch`]'s gather. Each lane still performs [`super::light_point`]'s
//! operations in its order, so the colors are bit-identical to the run-by-run ones.

use super::{Octet, PhongParams, PhongScene, V3, interpolate, light_lanes, lit_lanes};
use crate::lane_masks::{BITS_SET, lane_mask as quad_mask};
use crate::lighting::{Interpolant, ShadedPixels};
use glam::Vec4;
use limner_engine::pipeline::NO_TRIANGLE;
use wide::{CmpEq, f32x8, i32x4};

/// Pixels lit together in a row block.
pub const ROW_BLOCK: usize = 8;

/// A plain Phong triangle's constants, where they are kept (its prepared slot).
#[derive(Debug, Clone, Copy)]
pub struct PhongView<'a> {
    /// World position over the triangle.
    pub p: &'a Interpolant,
    /// World normal (facing the viewer, not yet normalized) over the triangle.
    pub n: &'a Interpolant,
    /// The triangle's one base color (triangles with vertex colors are lit run by run).
    pub base: &'a Vec4,
    /// The draw it belongs to: triangles of one draw share their material constants.
    pub draw: u32,
    /// The material constants.
    pub params: &'a PhongParams,
}

/// Where a row's triangles come from (Shading's prepared slots).
pub trait RowTriangles {
    /// Triangle `id` as a plain Phong triangle (untextured, one base color), if it is one.
    fn phong(&mut self, id: u32) -> Option<PhongView<'_>>;
    /// Asks for what preparing triangle `id` reads first.
    fn prefetch(&self, id: u32);
}

/// What a row walk reads: the frame's lights and camera, the pixels' triangles and
/// barycentrics (indexed like the colors they are lit into), and the clear color for the
/// pixels that show nothing.
#[derive(Clone, Copy)]
pub struct RowPixels<'a> {
    /// The frame's lights and camera.
    pub scene: &'a PhongScene<'a>,
    /// Each pixel's triangle ([`NO_TRIANGLE`] where none).
    pub ids: &'a [u32],
    /// Each pixel's perspective-correct barycentrics.
    pub bary: &'a [[f32; 2]],
    /// The color of pixels that show nothing.
    pub clear: Vec4,
}

/// Lights pixels `from..` of a row (up to `end`), eight or sixteen at a time, while every
/// triangle of the next eight is a plain Phong triangle with the first one's material
/// constants; pixels showing no triangle get the clear color (gaps run by run). Returns
/// where it stopped (the caller lights the run there its own way: another kind of
/// triangle, fewer than eight pixels left) and how many pixels it lit.
pub fn shade_row(
    row: &RowPixels,
    (from, end): (usize, usize),
    triangles: &mut impl RowTriangles,
    out: &mut ShadedPixels,
) -> (usize, u64) {
    #[cfg(target_arch = "x86_64")]
    if let Some(token) = row.scene.avx {
        // SAFETY: the token exists only where the processor has AVX.
        return unsafe { shade_row_avx(token, row, (from, end), triangles, out) };
    }
    walk::<f32x8>(row, (from, end), triangles, out)
}

/// [`shade_row`] on AVX registers; `_avx` proves the processor has them.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx")]
fn shade_row_avx(
    _avx: super::avx::AvxToken,
    row: &RowPixels,
    range: (usize, usize),
    triangles: &mut impl RowTriangles,
    out: &mut ShadedPixels,
) -> (usize, u64) {
    walk::<super::avx::Avx8>(row, range, triangles, out)
}

/// How many ids from the first on equal `id`: compared sixteen at a time, four per
/// compare and mask (instead of a branch per pixel, mispredicted at every run's end; most
/// runs end within the first sixteen, found with one branch).
#[inline(always)]
pub fn run_length(ids: &[u32], id: u32) -> usize {
    let mut n = 0;
    while ids.len() - n >= 16 {
        let mask = lanes_holding(&ids[n..n + 16], id);
        if mask != 0xffff {
            return n + (!mask).trailing_zeros() as usize;
        }
        n += 16;
    }
    while ids.len() - n >= 4 {
        let mask = lanes_holding(&ids[n..n + 4], id);
        if mask != 0b1111 {
            return n + (!mask).trailing_zeros() as usize;
        }
        n += 4;
    }
    let rest = &ids[n..];
    n + rest.iter().position(|&i| i != id).unwrap_or(rest.len())
}

/// Bit `k` set where lane `k` of `block` (4, 8 or 16 ids) holds `id`.
#[inline(always)]
fn lanes_holding(block: &[u32], id: u32) -> u32 {
    let wanted = i32x4::splat(id as i32);
    let quad = |q: &[u32]| {
        let q: [u32; 4] = q[..4].try_into().expect("four ids");
        i32x4::from(q.map(|i| i as i32)).cmp_eq(wanted).move_mask() as u32
    };
    let mut bits = 0;
    for q in 0..block.len() / 4 {
        bits |= quad(&block[4 * q..]) << (4 * q);
    }
    bits
}

/// Bits set in `bits` (below bit 16; the baseline x86-64 target has no `popcnt`).
#[inline(always)]
fn bits_set(bits: u32) -> u32 {
    (0..4)
        .map(|q| u32::from(BITS_SET[((bits >> (4 * q)) & 15) as usize]))
        .sum()
}

/// All-ones lanes where bit `k` of the 8-bit `bits` is set.
#[inline(always)]
fn lane_mask<O: Octet>(bits: u32) -> O {
    O::join(quad_mask(bits & 15), quad_mask((bits >> 4) & 15))
}

/// Lanes that bit masks choose: a row block's.
trait BlockLanes: super::Lane {
    /// All-ones lanes where bit `k` of `bits` is set.
    fn lanes_where(bits: u32) -> Self;
}

impl<O: Octet> BlockLanes for O {
    #[inline(always)]
    fn lanes_where(bits: u32) -> Self {
        lane_mask::<O>(bits)
    }
}

impl<O: Octet> BlockLanes for super::Pair<O> {
    #[inline(always)]
    fn lanes_where(bits: u32) -> Self {
        super::Pair(lane_mask::<O>(bits), lane_mask::<O>(bits >> 8))
    }
}

/// A block of sixteen lanes (two independent halves: more work in flight, each triangle
/// found once) follows a block that showed at most this many triangles per eight pixels;
/// otherwise blocks of eight (fewer lanes for each triangle to fill). The last block
/// predicts the next one well: triangles of one size lie side by side.
const WIDE_AFTER_TRIANGLES: u32 = 2;

/// What a block of the row came to.
enum Block {
    /// Its pixels were lit: so many showed a triangle, and it showed so many triangles.
    Lit(u64, u32),
    /// It shows nothing: a gap of so many pixels, filled with the clear color.
    Gap(usize),
    /// Some triangle of it is not for the blocks.
    Stop,
}

/// The row walk of [`shade_row`] with lanes `O` (and pairs of them).
#[inline(always)]
fn walk<O: Octet>(
    row: &RowPixels,
    (from, end): (usize, usize),
    triangles: &mut impl RowTriangles,
    out: &mut ShadedPixels,
) -> (usize, u64) {
    let mut lit_pixels = 0u64;
    let mut k = from;
    let mut wide = true;
    while end - k >= ROW_BLOCK {
        let (width, step) = match wide && end - k >= 2 * ROW_BLOCK {
            true => (
                2 * ROW_BLOCK,
                block::<super::Pair<O>>(row, (k, end), triangles, out),
            ),
            false => (ROW_BLOCK, block::<O>(row, (k, end), triangles, out)),
        };
        match step {
            Block::Lit(lit, shown) => {
                lit_pixels += lit;
                wide = shown * ROW_BLOCK as u32 <= WIDE_AFTER_TRIANGLES * width as u32;
                k += width;
            }
            Block::Gap(run) => k += run,
            // Sixteen lanes may hold what eight need not: those first.
            Block::Stop if width > ROW_BLOCK => wide = false,
            Block::Stop => break,
        }
    }
    (k, lit_pixels)
}

/// The triangle in the first of the lanes `left` of `block` (pixels `k..` of `ids`) and
/// its lanes, taken out of `left`.
#[inline(always)]
fn next_triangle(
    left: &mut u32,
    block: &[u32],
    ids: &[u32],
    k: usize,
    triangles: &impl RowTriangles,
) -> (u32, u32) {
    let lane = left.trailing_zeros() as usize;
    let id = block[lane];
    let holding = lanes_holding(block, id);
    *left &= !holding;
    // Preparing a triangle starts with its source record, which a frame of a million
    // small triangles finds in memory: asked for a block ahead.
    if let Some(&ahead) = ids.get(k + lane + block.len()) {
        triangles.prefetch(ahead);
    }
    (id, holding)
}

/// Lights the `B::WIDTH` pixels from pixel `k` of the row (see [`shade_row`]).
#[inline(always)]
fn block<B: BlockLanes>(
    row: &RowPixels,
    (k, end): (usize, usize),
    triangles: &mut impl RowTriangles,
    out: &mut ShadedPixels,
) -> Block {
    let RowPixels {
        scene,
        ids,
        bary,
        clear,
    } = *row;
    let width = B::WIDTH;
    let block = &ids[k..k + width];
    let gaps = lanes_holding(block, NO_TRIANGLE);
    let all = (1u32 << width) - 1;
    let mut left = !gaps & all;
    if left == 0 {
        // A gap between surfaces: the clear color up to the next surface.
        let run = run_length(&ids[k..end], NO_TRIANGLE);
        out.color[k..k + run].fill(clear);
        return Block::Gap(run);
    }
    let (b1, b2) = B::from_pairs(&bary[k..k + width]);
    // The block's triangles in the order of their first lane, each interpolated on all
    // lanes and kept in its own (fewer values live at once than choosing their constants
    // per lane first).
    let (id, _) = next_triangle(&mut left, block, ids, k, triangles);
    let Some(t) = triangles.phong(id) else {
        return Block::Stop;
    };
    let (params, draw) = (*t.params, t.draw);
    let (mut p, mut n) = (interpolate(t.p, b1, b2), interpolate(t.n, b1, b2));
    let mut base = V3::<B>::splat(t.base.truncate());
    let mut shown = 1;
    while left != 0 {
        shown += 1;
        let (id, holding) = next_triangle(&mut left, block, ids, k, triangles);
        let Some(t) = triangles.phong(id) else {
            return Block::Stop;
        };
        // Not short-circuited: neighbours of other draws are common, and a branch on the
        // draw alone was mispredicted.
        if (t.draw != draw) & (*t.params != params) {
            return Block::Stop;
        }
        let mask = B::lanes_where(holding);
        p = V3::select(mask, interpolate(t.p, b1, b2), p);
        n = V3::select(mask, interpolate(t.n, b1, b2), n);
        base = V3::select(mask, V3::splat(t.base.truncate()), base);
    }
    let (diffuse, specular) = light_lanes(scene, &params, p, n);
    B::to_rows(
        lit_lanes(base, diffuse, specular),
        1.0,
        &mut out.color[k..k + width],
    );
    let mut g = gaps;
    while g != 0 {
        out.color[k + g.trailing_zeros() as usize] = clear;
        g &= g - 1;
    }
    Block::Lit(u64::from(bits_set(!gaps & all)), shown)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lighting::lanes::{PhongBatch, PhongCorners, shade_blocks};
    use crate::lighting::{BaseColor, LightSample, PreparedKind};
    use crate::test_support::Rng;
    use glam::Vec3;
    use limner_engine::{Material, SpecularModel};

    /// Triangles by id, with a kind per id: plain Phong, or not (`None`).
    struct Table {
        tris: Vec<Option<PhongTriangle>>,
    }

    /// A plain Phong triangle's constants.
    #[derive(Clone, Copy)]
    struct PhongTriangle {
        p: Interpolant,
        n: Interpolant,
        base: Vec4,
        draw: u32,
        params: PhongParams,
    }

    impl RowTriangles for Table {
        fn phong(&mut self, id: u32) -> Option<PhongView<'_>> {
            self.tris[id as usize].as_ref().map(|t| PhongView {
                p: &t.p,
                n: &t.n,
                base: &t.base,
                draw: t.draw,
                params: &t.params,
            })
        }
        fn prefetch(&self, _id: u32) {}
    }

    /// What the run-by-run path writes for the pixels of one triangle.
    fn run_colors(scene: &PhongScene, t: &PhongTriangle, bary: &[[f32; 2]]) -> Vec<Vec4> {
        let mut color = vec![Vec4::NAN; bary.len()];
        let mut out = ShadedPixels { color: &mut color };
        let base = BaseColor::Uniform(t.base);
        let corners = PhongCorners {
            p: &t.p,
            n: &t.n,
            base: &base,
        };
        let done = shade_blocks(scene, &t.params, &corners, bary, 0, &mut out);
        let mut batch = PhongBatch::default();
        batch.use_params(scene, t.params, &mut out);
        for (k, &b) in bary.iter().enumerate().skip(done) {
            batch.push(scene, (t.p.at(b), t.n.at(b), t.base), k, &mut out);
        }
        batch.flush(scene, &mut out);
        color
    }

    #[test]
    fn run_length_counts_the_leading_equal_ids() {
        let mut rng = crate::test_support::Rng(0x2545_f491_4f6c_dd1d);
        for case in 0..2000 {
            // Runs of every length, ids that differ in one bit or all, NO_TRIANGLE among them.
            // Up to two whole probes of sixteen, then quads, then single ids.
            let len = rng.below(40) as usize;
            let id = [7, NO_TRIANGLE, 0x8000_0007][case % 3];
            let other = [id ^ 1, id ^ 0x8000_0000, 0][rng.below(3) as usize];
            let ids: Vec<u32> = (0..len)
                .map(|_| if rng.below(9) == 0 { other } else { id })
                .collect();
            let expected = ids.iter().position(|&i| i != id).unwrap_or(len);
            assert_eq!(run_length(&ids, id), expected, "{ids:?}");
        }
        assert_eq!(run_length(&[], 3), 0);
        assert_eq!(run_length(&[3; 9], 3), 9);
        assert_eq!(run_length(&[3; 35], 3), 35);
    }

    #[test]
    fn row_blocks_are_bit_identical_to_runs_and_stop_where_they_must() {
        let mut rng = Rng(0x5851_f42d_4c95_7f2d);
        let eye = Vec3::new(0.5, 3.0, 4.0);
        let view = crate::test_support::view(eye, (-eye).normalize(), false);
        let lights = vec![LightSample {
            kind: PreparedKind::Directional {
                to_light: Vec3::new(0.4, 1.0, 0.3).normalize(),
            },
            radiance: Vec3::new(1.0, 0.9, 0.8),
            shadow: None,
        }];
        let material = Material {
            specular_model: SpecularModel::BlinnPhong,
            shininess: 32.0,
            ..Material::default()
        };
        let other = Material {
            shininess: 5.0,
            ..material.clone()
        };
        let clear = Vec4::new(0.05, 0.05, 0.08, 1.0);
        for case in 0..300 {
            let scene = PhongScene::new(&view, Vec3::splat(0.08), &lights).with_avx(case % 2 == 0);
            // Ten triangles: most plain Phong of draw 0 or 1 (same constants), one of a
            // draw with other constants, one not plain Phong.
            let tris: Vec<Option<PhongTriangle>> = (0..10)
                .map(|i| {
                    let interpolant = |rng: &mut Rng, r| {
                        Interpolant::of([0, 1, 2].map(|_| rng.vec3(r).extend(0.0)))
                    };
                    let (p, n) = (interpolant(&mut rng, 2.0), interpolant(&mut rng, 1.0));
                    let base = Vec4::new(rng.unit(), rng.unit(), rng.unit(), 1.0);
                    let (draw, params) = match i {
                        8 => (2, PhongParams::of(&other)),
                        _ => (i % 2, PhongParams::of(&material)),
                    };
                    (i != 9).then_some(PhongTriangle {
                        p,
                        n,
                        base,
                        draw,
                        params,
                    })
                })
                .collect();
            // A row of runs of 1 to 12 pixels, gaps among them; triangles 8 and 9 rarely.
            let mut ids = Vec::new();
            while ids.len() < 40 {
                let id = match rng.below(40) {
                    0 => 8,
                    1 => 9,
                    2..=6 => NO_TRIANGLE,
                    r => (r % 8) as u32,
                };
                let len = 1 + rng.below(12) as usize;
                ids.extend(std::iter::repeat_n(id, len));
            }
            let bary: Vec<[f32; 2]> = ids
                .iter()
                .map(|_| {
                    let b1 = rng.unit();
                    [b1, (1.0 - b1) * rng.unit()]
                })
                .collect();
            let from = rng.below(4) as usize;
            let end = ids.len() - rng.below(4) as usize;
            let mut color = vec![Vec4::NAN; ids.len()];
            let mut out = ShadedPixels { color: &mut color };
            let mut table = Table { tris: tris.clone() };
            let row = RowPixels {
                scene: &scene,
                ids: &ids,
                bary: &bary,
                clear,
            };
            let (stop, lit) = shade_row(&row, (from, end), &mut table, &mut out);
            // Whether a block of eight from `at` can be lit: a gap, or plain Phong triangles
            // with the first one's constants.
            let litable = |at: usize| {
                let shown: Vec<u32> = ids[at..at + ROW_BLOCK]
                    .iter()
                    .copied()
                    .filter(|&i| i != NO_TRIANGLE)
                    .collect();
                match shown.first().map(|&i| tris[i as usize]) {
                    None => true,
                    Some(Some(f)) => shown.iter().all(|&i| {
                        tris[i as usize].is_some_and(|t| t.draw == f.draw || t.params == f.params)
                    }),
                    Some(None) => false,
                }
            };
            // It stops only where no block can go on.
            assert!(
                end - stop < ROW_BLOCK || !litable(stop),
                "case {case}: {ids:?} from {from} to {end}, stop {stop}"
            );
            let shown = ids[from..stop]
                .iter()
                .filter(|&&i| i != NO_TRIANGLE)
                .count();
            assert_eq!(lit, shown as u64, "case {case}");
            let bits = |v: Vec4| v.to_array().map(f32::to_bits);
            for k in 0..ids.len() {
                if !(from..stop).contains(&k) {
                    assert!(
                        color[k].is_nan(),
                        "case {case}: pixel {k} outside the blocks written"
                    );
                    continue;
                }
                let want = match ids[k] {
                    NO_TRIANGLE => clear,
                    id => run_colors(&scene, &tris[id as usize].unwrap(), &bary[k..k + 1])[0],
                };
                assert_eq!(bits(color[k]), bits(want), "case {case} pixel {k}");
            }
        }
    }
}
