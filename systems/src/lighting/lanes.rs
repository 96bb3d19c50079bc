//! Per-pixel Phong shading of pixels of one triangle or several, many pixels at a time in
//! structure-of-arrays form on SIMD vectors, one kernel for every width: a run's whole
//! blocks of [`DOUBLE_BLOCK_LANES`] pixels on two `wide::f32x8` side by side, then of
//! [`WIDE_BLOCK_LANES`] on one `f32x8` (two SSE registers per value on the baseline x86-64
//! target: more work per instruction), then one of [`BLOCK_LANES`] on
//! `f32x4` (so that runs of 4 to 7 pixels have a block too), and the mixed [`PhongBatch`]
//! of [`BATCH_LANES`] pixels across triangles for the rest, on `f32x8`. Each lane
//! performs exactly the floating-point operations of the scalar [`light_point`] (same
//! order, no fused multiply-add), so the result is bit-identical to it; branches on a
//! lane's values (a light below the surface, a degenerate half vector) become selects.
//! When every light is white (or gray), light is summed in one channel instead of three.
//! Where the processor has AVX (checked at run time), the blocks and the batch use its
//! 256-bit registers for the eight-lane vectors instead: the same operations, bit for bit.
//!
//! [`light_point`]: super::light_point

use super::{BaseColor, Interpolant, LightSample, PreparedKind, ShadedPixels};
use glam::{Vec3, Vec4};
use limner_engine::pipeline::View;
use limner_engine::{Material, SpecularModel};
use std::ops::{Add, BitAnd, Div, Mul, MulAssign, Neg, Sub};
use wide::{CmpGt, CmpLt, f32x4, f32x8};

mod rows;
pub use rows::{PhongView, ROW_BLOCK, RowPixels, RowTriangles, run_length, shade_row};

/// Pixels of one run lit together while as many are left.
pub const DOUBLE_BLOCK_LANES: usize = 16;

/// Pixels of one run lit together after the double blocks, if as many are left.
pub const WIDE_BLOCK_LANES: usize = 8;

/// Pixels of one run lit together after the wide blocks, if as many are left.
pub const BLOCK_LANES: usize = 4;

/// Pixels the [`PhongBatch`] gathers before lighting them together.
pub const BATCH_LANES: usize = 8;

/// A SIMD vector of `f32` lanes, with what the kernel does to them (`wide`'s operations).
trait Lane:
    Copy
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + BitAnd<Output = Self>
    + MulAssign
    + Neg<Output = Self>
{
    const ZERO: Self;
    const ONE: Self;
    /// Lanes in the vector.
    const WIDTH: usize;
    fn splat(v: f32) -> Self;
    fn sqrt(self) -> Self;
    fn max(self, o: Self) -> Self;
    /// All-ones lanes where `self > o`.
    fn cmp_gt(self, o: Self) -> Self;
    /// All-ones lanes where `self < o`.
    fn cmp_lt(self, o: Self) -> Self;
    /// `t` where the mask `self` is set, `f` elsewhere.
    fn blend(self, t: Self, f: Self) -> Self;
    /// Whether every lane of the mask is set.
    fn all(self) -> bool;
    /// `f` on every lane.
    fn map(self, f: impl Fn(f32) -> f32) -> Self;
    /// Lanes as rows `(x, y, z, w)`, one per pixel, into `rows` (one per lane).
    fn to_rows(v: V3<Self>, w: f32, rows: &mut [Vec4]);
    /// The first [`Self::WIDTH`] pairs as two vectors, of their first and second values.
    fn from_pairs(pairs: &[[f32; 2]]) -> (Self, Self);
}

macro_rules! lane_ops {
    ($t:ty, $width:expr) => {
        const ZERO: Self = <$t>::ZERO;
        const ONE: Self = <$t>::ONE;
        const WIDTH: usize = $width;
        #[inline(always)]
        fn splat(v: f32) -> Self {
            <$t>::splat(v)
        }
        #[inline(always)]
        fn sqrt(self) -> Self {
            <$t>::sqrt(self)
        }
        #[inline(always)]
        fn max(self, o: Self) -> Self {
            <$t>::max(self, o)
        }
        #[inline(always)]
        fn cmp_gt(self, o: Self) -> Self {
            CmpGt::cmp_gt(self, o)
        }
        #[inline(always)]
        fn cmp_lt(self, o: Self) -> Self {
            CmpLt::cmp_lt(self, o)
        }
        #[inline(always)]
        fn blend(self, t: Self, f: Self) -> Self {
            <$t>::blend(self, t, f)
        }
        #[inline(always)]
        fn all(self) -> bool {
            <$t>::all(self)
        }
        #[inline(always)]
        fn map(self, f: impl Fn(f32) -> f32) -> Self {
            <$t>::from(self.to_array().map(f))
        }
    };
}

impl Lane for f32x4 {
    lane_ops!(f32x4, 4);

    /// Two loads and two shuffles (values stored one by one and loaded as a vector would
    /// wait for store forwarding).
    #[inline(always)]
    fn from_pairs(pairs: &[[f32; 2]]) -> (Self, Self) {
        let quad: [[f32; 2]; 4] = pairs[..4].try_into().expect("four pairs");
        (quad.map(|p| p[0]).into(), quad.map(|p| p[1]).into())
    }

    #[inline(always)]
    fn to_rows(v: V3<Self>, w: f32, rows: &mut [Vec4]) {
        lanes_to_quad(v.x, v.y, v.z, w, &mut rows[..4]);
    }
}

impl Lane for f32x8 {
    lane_ops!(f32x8, 8);

    #[inline(always)]
    fn from_pairs(pairs: &[[f32; 2]]) -> (Self, Self) {
        octet_from_pairs(pairs)
    }

    #[inline(always)]
    fn to_rows(v: V3<Self>, w: f32, rows: &mut [Vec4]) {
        octet_to_rows(v, w, rows);
    }
}

/// Twice the lanes of `L` as two computations side by side: twice the independent work
/// in flight, and the triangle's constants broadcast once for all of them.
#[derive(Clone, Copy)]
struct Pair<L>(L, L);

/// An arithmetic operator on both halves.
macro_rules! pair_op {
    ($tr:ident, $f:ident) => {
        impl<L: Lane> $tr for Pair<L> {
            type Output = Pair<L>;
            #[inline(always)]
            fn $f(self, o: Pair<L>) -> Pair<L> {
                Pair(self.0.$f(o.0), self.1.$f(o.1))
            }
        }
    };
}
pair_op!(Add, add);
pair_op!(Sub, sub);
pair_op!(Mul, mul);
pair_op!(Div, div);
pair_op!(BitAnd, bitand);

impl<L: Lane> MulAssign for Pair<L> {
    #[inline(always)]
    fn mul_assign(&mut self, o: Pair<L>) {
        *self = *self * o;
    }
}

impl<L: Lane> Neg for Pair<L> {
    type Output = Pair<L>;
    #[inline(always)]
    fn neg(self) -> Pair<L> {
        Pair(-self.0, -self.1)
    }
}

impl<L: Lane> Lane for Pair<L> {
    const ZERO: Self = Pair(L::ZERO, L::ZERO);
    const ONE: Self = Pair(L::ONE, L::ONE);
    const WIDTH: usize = 2 * L::WIDTH;
    #[inline(always)]
    fn splat(v: f32) -> Self {
        Pair(L::splat(v), L::splat(v))
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        Pair(self.0.sqrt(), self.1.sqrt())
    }
    #[inline(always)]
    fn max(self, o: Self) -> Self {
        Pair(self.0.max(o.0), self.1.max(o.1))
    }
    #[inline(always)]
    fn cmp_gt(self, o: Self) -> Self {
        Pair(self.0.cmp_gt(o.0), self.1.cmp_gt(o.1))
    }
    #[inline(always)]
    fn cmp_lt(self, o: Self) -> Self {
        Pair(self.0.cmp_lt(o.0), self.1.cmp_lt(o.1))
    }
    #[inline(always)]
    fn blend(self, t: Self, f: Self) -> Self {
        Pair(self.0.blend(t.0, f.0), self.1.blend(t.1, f.1))
    }
    #[inline(always)]
    fn all(self) -> bool {
        self.0.all() && self.1.all()
    }
    #[inline(always)]
    fn map(self, f: impl Fn(f32) -> f32) -> Self {
        Pair(self.0.map(&f), self.1.map(&f))
    }
    #[inline(always)]
    fn to_rows(v: V3<Self>, w: f32, rows: &mut [Vec4]) {
        let (a, b) = (
            V3 {
                x: v.x.0,
                y: v.y.0,
                z: v.z.0,
            },
            V3 {
                x: v.x.1,
                y: v.y.1,
                z: v.z.1,
            },
        );
        L::to_rows(a, w, &mut rows[..L::WIDTH]);
        L::to_rows(b, w, &mut rows[L::WIDTH..2 * L::WIDTH]);
    }
    #[inline(always)]
    fn from_pairs(pairs: &[[f32; 2]]) -> (Self, Self) {
        let (a1, a2) = L::from_pairs(pairs);
        let (b1, b2) = L::from_pairs(&pairs[L::WIDTH..]);
        (Pair(a1, b1), Pair(a2, b2))
    }
}

/// Eight lanes in one 256-bit AVX register, for the blocks on processors that have AVX
/// (detected at run time; the build targets baseline x86-64, where `f32x8` is two SSE
/// registers). Each operation is the AVX form of the SSE one `wide` uses, so results are
/// bit-identical; the blocks take about half the instructions and spill fewer registers.
#[cfg(target_arch = "x86_64")]
mod avx {
    use super::{Lane, V3};
    use glam::Vec4;
    use std::arch::x86_64::*;
    use std::ops::{Add, BitAnd, Div, Mul, MulAssign, Neg, Sub};
    use wide::f32x4;

    /// Proof that the processor has AVX: its field is private to this module, so the only
    /// way to get one is [`AvxToken::detect`], which asks `is_x86_feature_detected!`. The
    /// functions compiled for AVX ([`super::shade_blocks_avx`], `PhongBatch::flush_avx`)
    /// take one as an argument, so they cannot be called where AVX was not found.
    #[derive(Clone, Copy, Debug, PartialEq, Eq)]
    pub(super) struct AvxToken(());

    impl AvxToken {
        /// A token where the processor has AVX (`std` caches the answer).
        pub(super) fn detect() -> Option<Self> {
            std::arch::is_x86_feature_detected!("avx").then_some(AvxToken(()))
        }
    }

    /// Eight `f32` lanes. They are operated on only inside the functions compiled for AVX
    /// ([`super::shade_blocks_avx`] and `PhongBatch::flush_avx`), which take an
    /// [`AvxToken`]: that is what makes every `unsafe` block below sound.
    #[derive(Clone, Copy)]
    pub(super) struct Avx8(__m256);

    /// A binary AVX operation.
    macro_rules! avx_op {
        ($tr:ident, $f:ident, $intrinsic:ident) => {
            impl $tr for Avx8 {
                type Output = Avx8;
                #[inline(always)]
                fn $f(self, o: Avx8) -> Avx8 {
                    // SAFETY: AVX is present (see `Avx8`).
                    Avx8(unsafe { $intrinsic(self.0, o.0) })
                }
            }
        };
    }
    avx_op!(Add, add, _mm256_add_ps);
    avx_op!(Sub, sub, _mm256_sub_ps);
    avx_op!(Mul, mul, _mm256_mul_ps);
    avx_op!(Div, div, _mm256_div_ps);
    avx_op!(BitAnd, bitand, _mm256_and_ps);

    impl MulAssign for Avx8 {
        #[inline(always)]
        fn mul_assign(&mut self, o: Avx8) {
            *self = *self * o;
        }
    }

    impl Neg for Avx8 {
        type Output = Avx8;
        /// `0 − x`, as `wide` negates.
        #[inline(always)]
        fn neg(self) -> Avx8 {
            Avx8::ZERO - self
        }
    }

    impl Avx8 {
        #[inline(always)]
        pub(super) fn halves(self) -> [f32x4; 2] {
            // SAFETY: AVX is present (see `Avx8`); `f32x4` is four `f32` like `__m128`.
            unsafe {
                std::mem::transmute::<[__m128; 2], [f32x4; 2]>([
                    _mm256_castps256_ps128(self.0),
                    _mm256_extractf128_ps::<1>(self.0),
                ])
            }
        }

        #[inline(always)]
        pub(super) fn join(lo: f32x4, hi: f32x4) -> Avx8 {
            // SAFETY: AVX is present (see `Avx8`); `f32x4` is four `f32` like `__m128`.
            Avx8(unsafe {
                let [lo, hi] = std::mem::transmute::<[f32x4; 2], [__m128; 2]>([lo, hi]);
                _mm256_set_m128(hi, lo)
            })
        }
    }

    impl Lane for Avx8 {
        // SAFETY: `__m256` is eight `f32`; a transmute needs no AVX.
        const ZERO: Self = Avx8(unsafe { std::mem::transmute::<[f32; 8], __m256>([0.0; 8]) });
        // SAFETY: as above.
        const ONE: Self = Avx8(unsafe { std::mem::transmute::<[f32; 8], __m256>([1.0; 8]) });
        const WIDTH: usize = 8;
        #[inline(always)]
        fn splat(v: f32) -> Self {
            // SAFETY: AVX is present (see `Avx8`).
            Avx8(unsafe { _mm256_set1_ps(v) })
        }
        #[inline(always)]
        fn sqrt(self) -> Self {
            // SAFETY: AVX is present (see `Avx8`).
            Avx8(unsafe { _mm256_sqrt_ps(self.0) })
        }
        /// `wide`'s `max`: `self` where `o` is NaN, else the SSE `max` (which gives `o` where
        /// `self` is NaN).
        #[inline(always)]
        fn max(self, o: Self) -> Self {
            // SAFETY: AVX is present (see `Avx8`).
            unsafe {
                let m = _mm256_max_ps(self.0, o.0);
                Avx8(_mm256_blendv_ps(
                    m,
                    self.0,
                    _mm256_cmp_ps::<_CMP_UNORD_Q>(o.0, o.0),
                ))
            }
        }
        #[inline(always)]
        fn cmp_gt(self, o: Self) -> Self {
            // SAFETY: AVX is present (see `Avx8`).
            Avx8(unsafe { _mm256_cmp_ps::<_CMP_GT_OS>(self.0, o.0) })
        }
        #[inline(always)]
        fn cmp_lt(self, o: Self) -> Self {
            // SAFETY: AVX is present (see `Avx8`).
            Avx8(unsafe { _mm256_cmp_ps::<_CMP_LT_OS>(self.0, o.0) })
        }
        /// Masks are whole lanes (all ones or zeros): choosing by the sign bit is choosing by
        /// every bit.
        #[inline(always)]
        fn blend(self, t: Self, f: Self) -> Self {
            // SAFETY: AVX is present (see `Avx8`).
            Avx8(unsafe { _mm256_blendv_ps(f.0, t.0, self.0) })
        }
        #[inline(always)]
        fn all(self) -> bool {
            // SAFETY: AVX is present (see `Avx8`).
            unsafe { _mm256_movemask_ps(self.0) == 0xff }
        }
        #[inline(always)]
        fn map(self, f: impl Fn(f32) -> f32) -> Self {
            let [lo, hi] = self.halves();
            Avx8::join(lo.map(&f), hi.map(&f))
        }
        #[inline(always)]
        fn to_rows(v: V3<Self>, w: f32, rows: &mut [Vec4]) {
            super::octet_to_rows(v, w, rows);
        }
        #[inline(always)]
        fn from_pairs(pairs: &[[f32; 2]]) -> (Self, Self) {
            super::octet_from_pairs(pairs)
        }
    }
}

/// Off x86-64 there is no AVX: no token can exist.
#[cfg(not(target_arch = "x86_64"))]
mod avx {
    /// Uninhabited: [`AvxToken::detect`] always answers `None`.
    #[derive(Clone, Copy, Debug, PartialEq, Eq)]
    pub(super) enum AvxToken {}

    impl AvxToken {
        /// `None`: no AVX on this target.
        pub(super) fn detect() -> Option<Self> {
            None
        }
    }
}

/// The `x, y, z` of the batch's rows as lanes (their `w` is ignored): two halves of four
/// rows; joining them moves nothing (on SSE an `f32x8` is two `f32x4` registers).
#[inline(always)]
fn batch_rows_to_lanes<O: Octet>(rows: &[Vec4; BATCH_LANES]) -> V3<O> {
    let [ax, ay, az, _] = quad_to_lanes(&rows[..4]);
    let [bx, by, bz, _] = quad_to_lanes(&rows[4..8]);
    V3 {
        x: O::join(ax, bx),
        y: O::join(ay, by),
        z: O::join(az, bz),
    }
}

/// Eight lanes, made of two `f32x4` halves.
trait Octet: Lane {
    /// Lanes `lo` then `hi`.
    fn join(lo: f32x4, hi: f32x4) -> Self;
    /// The first four lanes, then the last four.
    fn halves(self) -> [f32x4; 2];
}

impl Octet for f32x8 {
    #[inline(always)]
    fn join(lo: f32x4, hi: f32x4) -> Self {
        bytemuck::cast([lo, hi])
    }
    #[inline(always)]
    fn halves(self) -> [f32x4; 2] {
        bytemuck::cast(self)
    }
}

#[cfg(target_arch = "x86_64")]
impl Octet for avx::Avx8 {
    #[inline(always)]
    fn join(lo: f32x4, hi: f32x4) -> Self {
        avx::Avx8::join(lo, hi)
    }
    #[inline(always)]
    fn halves(self) -> [f32x4; 2] {
        avx::Avx8::halves(self)
    }
}

/// [`Lane::from_pairs`] of eight lanes, four pairs at a time.
#[inline(always)]
fn octet_from_pairs<O: Octet>(pairs: &[[f32; 2]]) -> (O, O) {
    let ((a1, a2), (b1, b2)) = (f32x4::from_pairs(pairs), f32x4::from_pairs(&pairs[4..]));
    (O::join(a1, b1), O::join(a2, b2))
}

/// [`Lane::to_rows`] of eight lanes, four rows at a time.
#[inline(always)]
fn octet_to_rows<O: Octet>(v: V3<O>, w: f32, rows: &mut [Vec4]) {
    let ([x0, x1], [y0, y1], [z0, z1]) = (v.x.halves(), v.y.halves(), v.z.halves());
    lanes_to_quad(x0, y0, z0, w, &mut rows[..4]);
    lanes_to_quad(x1, y1, z1, w, &mut rows[4..8]);
}

/// Four rows as four lanes per component.
#[inline(always)]
fn quad_to_lanes(rows: &[Vec4]) -> [f32x4; 4] {
    f32x4::transpose([0, 1, 2, 3].map(|k| f32x4::from(rows[k].to_array())))
}

/// Four lanes per component as four rows `(x, y, z, w)`.
#[inline(always)]
fn lanes_to_quad(x: f32x4, y: f32x4, z: f32x4, w: f32, rows: &mut [Vec4]) {
    let quad = f32x4::transpose([x, y, z, f32x4::splat(w)]);
    for (row, lanes) in rows.iter_mut().zip(quad) {
        *row = Vec4::from_array(lanes.to_array());
    }
}

/// A 3-vector per lane.
#[derive(Clone, Copy)]
struct V3<L> {
    x: L,
    y: L,
    z: L,
}

impl<L: Lane> V3<L> {
    #[inline(always)]
    fn splat(v: Vec3) -> Self {
        Self {
            x: L::splat(v.x),
            y: L::splat(v.y),
            z: L::splat(v.z),
        }
    }

    #[inline(always)]
    fn add(self, o: Self) -> Self {
        Self {
            x: self.x + o.x,
            y: self.y + o.y,
            z: self.z + o.z,
        }
    }

    #[inline(always)]
    fn sub(self, o: Self) -> Self {
        Self {
            x: self.x - o.x,
            y: self.y - o.y,
            z: self.z - o.z,
        }
    }

    #[inline(always)]
    fn scale(self, s: L) -> Self {
        Self {
            x: self.x * s,
            y: self.y * s,
            z: self.z * s,
        }
    }

    /// `(x·x + y·y) + z·z`, glam's order.
    #[inline(always)]
    fn dot(self, o: Self) -> L {
        self.x * o.x + self.y * o.y + self.z * o.z
    }

    #[inline(always)]
    fn length(self) -> L {
        self.dot(self).sqrt()
    }

    /// glam's `try_normalize`: the unit vector and where it exists (an all-ones mask:
    /// `1 / length` finite and positive).
    #[inline(always)]
    fn try_normalize(self) -> (Self, L) {
        let rcp = L::ONE / self.length();
        let ok = rcp.cmp_gt(L::ZERO) & rcp.cmp_lt(L::splat(f32::INFINITY));
        (self.scale(rcp), ok)
    }

    /// glam's `normalize_or`. Every lane normalizes in practice: then no select is needed.
    #[inline(always)]
    fn normalize_or(self, fallback: Self) -> Self {
        let (unit, ok) = self.try_normalize();
        if ok.all() {
            unit
        } else {
            Self::select(ok, unit, fallback)
        }
    }

    #[inline(always)]
    fn select(mask: L, a: Self, b: Self) -> Self {
        Self {
            x: mask.blend(a.x, b.x),
            y: mask.blend(a.y, b.y),
            z: mask.blend(a.z, b.z),
        }
    }
}

/// Light summed per lane: in three channels ([`V3`]), or in one ([`Gray`]).
trait Channels<L: Lane>: Copy {
    /// Radiance `v` in every lane.
    fn splat(v: Vec3) -> Self;
    /// Every channel times `s`.
    fn scale(self, s: L) -> Self;
    /// `self + radiance · factor` where `mask` holds, `self` elsewhere: elsewhere the factor
    /// is masked to +0, and `radiance · 0 = 0` for the finite, non-negative radiance of a
    /// valid light. (One mask per lane instead of a select per component; the only
    /// difference, a −0 sum turned +0, vanishes once a color is added to it.)
    fn add_light_where(&mut self, mask: L, radiance: Self, factor: L);
    /// As three channels.
    fn rgb(self) -> V3<L>;
}

impl<L: Lane> Channels<L> for V3<L> {
    #[inline(always)]
    fn splat(v: Vec3) -> Self {
        V3::splat(v)
    }
    #[inline(always)]
    fn scale(self, s: L) -> Self {
        V3::scale(self, s)
    }
    #[inline(always)]
    fn add_light_where(&mut self, mask: L, radiance: Self, factor: L) {
        *self = self.add(radiance.scale(factor & mask));
    }
    #[inline(always)]
    fn rgb(self) -> V3<L> {
        self
    }
}

/// One channel standing for three equal ones (the red channel's value).
#[derive(Clone, Copy)]
struct Gray<L>(L);

impl<L: Lane> Channels<L> for Gray<L> {
    #[inline(always)]
    fn splat(v: Vec3) -> Self {
        Gray(L::splat(v.x))
    }
    #[inline(always)]
    fn scale(self, s: L) -> Self {
        Gray(self.0 * s)
    }
    #[inline(always)]
    fn add_light_where(&mut self, mask: L, radiance: Self, factor: L) {
        self.0 = self.0 + radiance.0 * (factor & mask);
    }
    #[inline(always)]
    fn rgb(self) -> V3<L> {
        V3 {
            x: self.0,
            y: self.0,
            z: self.0,
        }
    }
}

/// What every pixel of the frame shares.
pub struct PhongScene<'a> {
    view: &'a View,
    ambient: Vec3,
    lights: &'a [LightSample],
    /// The shadow maps the lights' shadows are looked up in (per lane, by the scalar
    /// lookup: it has no lanes of its own).
    shadows: super::ShadowLookup<'a>,
    /// The ambient light and every light's radiance have one value in all three channels
    /// (the same bits): then the light is summed in one channel, whose bits every channel's
    /// sum would have.
    gray: bool,
    /// Some light casts a shadow: only then does the kernel look shadows up (a kernel
    /// without the lookup for scenes without shadows, whose code is as it was before).
    shadowed: bool,
    /// The blocks run on AVX registers (the processor has AVX: the token proves it).
    #[cfg_attr(not(target_arch = "x86_64"), allow(dead_code))]
    avx: Option<avx::AvxToken>,
}

impl<'a> PhongScene<'a> {
    /// The camera, the ambient radiance and the lights.
    pub fn new(view: &'a View, ambient: Vec3, lights: &'a [LightSample]) -> Self {
        let gray = |v: Vec3| v.x.to_bits() == v.y.to_bits() && v.y.to_bits() == v.z.to_bits();
        Self {
            view,
            ambient,
            lights,
            shadows: super::ShadowLookup::NONE,
            gray: gray(ambient) && lights.iter().all(|l| gray(l.radiance)),
            shadowed: lights.iter().any(|l| l.shadow.is_some()),
            avx: avx::AvxToken::detect(),
        }
    }

    /// The same scene with its lights' shadows looked up in `shadows`.
    pub fn with_shadows(self, shadows: super::ShadowLookup<'a>) -> Self {
        Self { shadows, ..self }
    }

    /// The same scene with the blocks on AVX registers where the processor has AVX (the
    /// default), or on SSE registers only (`false`); the results are identical.
    #[cfg(test)]
    pub fn with_avx(self, avx: bool) -> Self {
        Self {
            avx: avx::AvxToken::detect().filter(|_| avx),
            ..self
        }
    }

    /// Whether the light is summed in one channel (see [`PhongScene::new`]).
    #[cfg(test)]
    pub fn is_gray(&self) -> bool {
        self.gray
    }
}

/// The material constants of the lighting equation (pixels of one batch share them).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PhongParams {
    ambient: f32,
    diffuse: f32,
    specular: f32,
    shininess: f32,
    /// `shininess` as a whole exponent, if it is one.
    exponent: Option<u32>,
    model: SpecularModel,
}

impl PhongParams {
    /// The constants of `material`.
    pub fn of(material: &Material) -> Self {
        Self {
            ambient: material.ambient,
            diffuse: material.diffuse,
            specular: material.specular,
            shininess: material.shininess,
            exponent: super::whole_exponent(material.shininess),
            model: material.specular_model,
        }
    }
}

/// Phong pixels gathered across triangles until [`BATCH_LANES`] of them can be lit together.
/// Each holds its interpolated world position, normal (not yet normalized) and base color,
/// and where its result goes. Pixels are kept as rows (one `Vec4` each, as interpolated)
/// and turned into lanes by transposes: writing lanes one float at a time and reading
/// them back as vectors would stall on store forwarding.
pub struct PhongBatch {
    params: Option<PhongParams>,
    /// The draw whose constants `params` are, if known: its pixels need no comparison.
    draw: Option<u32>,
    len: usize,
    p: [Vec4; BATCH_LANES],
    n: [Vec4; BATCH_LANES],
    base: [Vec4; BATCH_LANES],
    index: [usize; BATCH_LANES],
}

impl Default for PhongBatch {
    fn default() -> Self {
        Self {
            params: None,
            draw: None,
            len: 0,
            p: [Vec4::ZERO; BATCH_LANES],
            n: [Vec4::ZERO; BATCH_LANES],
            base: [Vec4::ZERO; BATCH_LANES],
            index: [0; BATCH_LANES],
        }
    }
}

/// Most lanes of any width.
const MAX_LANES: usize = 16;
const _: () = assert!(
    <Pair<f32x8> as Lane>::WIDTH == DOUBLE_BLOCK_LANES
        && <f32x8 as Lane>::WIDTH == WIDE_BLOCK_LANES
        && <f32x4 as Lane>::WIDTH == BLOCK_LANES
        && <f32x8 as Lane>::WIDTH == BATCH_LANES
        && DOUBLE_BLOCK_LANES <= MAX_LANES
);

/// Writes the first `base.len()` pixels' results through `put(k, diffuse, specular)`:
/// `diffuse` is the base color times the diffuse light (alpha the base color's, times 1),
/// as [`super::context::ShadeContext::shade_triangle`] computes it.
#[inline(always)]
fn put_results<L: Lane>(
    base: &[Vec4],
    (diffuse, specular): (V3<L>, V3<L>),
    mut put: impl FnMut(usize, Vec4, Vec3),
) {
    let mut rows = [[Vec4::ZERO; MAX_LANES]; 2];
    L::to_rows(diffuse, 1.0, &mut rows[0][..L::WIDTH]);
    L::to_rows(specular, 0.0, &mut rows[1][..L::WIDTH]);
    for (k, base) in base.iter().enumerate() {
        put(k, *base * rows[0][k], rows[1][k].truncate());
    }
}

impl PhongBatch {
    /// Makes `params` the material constants of the pixels pushed next, lighting what was
    /// gathered under other constants first.
    #[inline]
    pub fn use_params(&mut self, scene: &PhongScene, params: PhongParams, out: &mut ShadedPixels) {
        if self.params != Some(params) {
            self.flush(scene, out);
            self.params = Some(params);
        }
        self.draw = None;
    }

    /// [`Self::use_params`] for the constants of draw `draw`: only compared when the draw
    /// changes.
    #[inline]
    pub fn use_draw_params(
        &mut self,
        scene: &PhongScene,
        draw: u32,
        params: &PhongParams,
        out: &mut ShadedPixels,
    ) {
        if self.draw != Some(draw) {
            self.use_params(scene, *params, out);
            self.draw = Some(draw);
        }
    }

    /// Adds pixel `index` of `out` (world position, unnormalized normal, base color); lights
    /// the batch when it is full.
    #[inline]
    pub fn push(
        &mut self,
        scene: &PhongScene,
        (p, n, base): (Vec4, Vec4, Vec4),
        index: usize,
        out: &mut ShadedPixels,
    ) {
        let k = self.len;
        (self.p[k], self.n[k], self.base[k]) = (p, n, base);
        self.index[k] = index;
        self.len += 1;
        if self.len == BATCH_LANES {
            self.flush(scene, out);
        }
    }

    /// Lights the pixels gathered so far and writes them to `out` as
    /// [`super::context::ShadeContext::shade_triangle`] would (unused lanes compute on zeros).
    pub fn flush(&mut self, scene: &PhongScene, out: &mut ShadedPixels) {
        #[cfg(target_arch = "x86_64")]
        if let Some(token) = scene.avx {
            // SAFETY: the token exists only where the processor has AVX.
            return unsafe { self.flush_avx(token, scene, out) };
        }
        self.light_gathered::<f32x8>(scene, out);
    }

    /// [`Self::flush`] on AVX registers; `_avx` proves the processor has them (calling
    /// it still takes an `unsafe` block: a function compiled for AVX is called from code
    /// that is not).
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx")]
    fn flush_avx(&mut self, _avx: avx::AvxToken, scene: &PhongScene, out: &mut ShadedPixels) {
        self.light_gathered::<avx::Avx8>(scene, out);
    }

    /// Lights the gathered pixels in lanes `O`.
    #[inline(always)]
    fn light_gathered<O: Octet>(&mut self, scene: &PhongScene, out: &mut ShadedPixels) {
        let Some(params) = self.params else { return };
        if self.len == 0 {
            return;
        }
        let light = light_lanes(
            scene,
            &params,
            batch_rows_to_lanes::<O>(&self.p),
            batch_rows_to_lanes::<O>(&self.n),
        );
        let index = &self.index;
        put_results(&self.base[..self.len], light, |k, d, s| {
            out.put(index[k], d, s);
        });
        self.len = 0;
        // Stale lanes keep finite values: no NaN work on the next partial batch.
    }
}

/// A Phong triangle's attributes at its three screen corners.
#[derive(Debug, Clone, Copy)]
pub struct PhongCorners<'a> {
    /// World positions (`w` = 0).
    pub p: &'a Interpolant,
    /// World normals (facing the viewer, not yet normalized; `w` = 0).
    pub n: &'a Interpolant,
    /// Base color.
    pub base: &'a BaseColor,
}

/// Lights the whole blocks at the start of a run of one Phong triangle's pixels (at
/// barycentrics `bary`, pixels `first..` of `out`) straight into `out`: interpolated in
/// lanes, with no gather through a [`PhongBatch`]. Blocks of [`DOUBLE_BLOCK_LANES`] first,
/// then of [`WIDE_BLOCK_LANES`], then one of [`BLOCK_LANES`] if as many pixels are left;
/// returns how many pixels were lit. Not inlined: in the row loop its kernels would crowd
/// the short runs' code.
#[inline(never)]
pub fn shade_blocks(
    scene: &PhongScene,
    params: &PhongParams,
    corners: &PhongCorners,
    bary: &[[f32; 2]],
    at: usize,
    out: &mut ShadedPixels,
) -> usize {
    #[cfg(target_arch = "x86_64")]
    if let Some(token) = scene.avx {
        // SAFETY: the token exists only where the processor has AVX.
        return unsafe { shade_blocks_avx(token, scene, params, corners, bary, at, out) };
    }
    blocks::<Pair<f32x8>, f32x8>(scene, params, corners, bary, at, out)
}

/// [`shade_blocks`] with AVX's eight-lane registers; `_avx` proves the processor has them.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx")]
fn shade_blocks_avx(
    _avx: avx::AvxToken,
    scene: &PhongScene,
    params: &PhongParams,
    corners: &PhongCorners,
    bary: &[[f32; 2]],
    at: usize,
    out: &mut ShadedPixels,
) -> usize {
    blocks::<Pair<avx::Avx8>, avx::Avx8>(scene, params, corners, bary, at, out)
}

/// The blocks of [`shade_blocks`]: of `D::WIDTH` pixels ([`DOUBLE_BLOCK_LANES`]), then of
/// `W::WIDTH` ([`WIDE_BLOCK_LANES`]), then one of [`BLOCK_LANES`].
#[inline(always)]
fn blocks<D: Lane, W: Lane>(
    scene: &PhongScene,
    params: &PhongParams,
    corners: &PhongCorners,
    bary: &[[f32; 2]],
    first: usize,
    out: &mut ShadedPixels,
) -> usize {
    let mut done = 0;
    while bary.len() - done >= D::WIDTH {
        let at = first + done;
        shade_block::<D>(scene, params, corners, &bary[done..], at, out);
        done += D::WIDTH;
    }
    while bary.len() - done >= W::WIDTH {
        let at = first + done;
        shade_block::<W>(scene, params, corners, &bary[done..], at, out);
        done += W::WIDTH;
    }
    if bary.len() - done >= BLOCK_LANES {
        let at = first + done;
        shade_block::<f32x4>(scene, params, corners, &bary[done..], at, out);
        done += BLOCK_LANES;
    }
    done
}

/// Lights the first `L::WIDTH` pixels of `bary` into pixels `at..` of `out`. Each lane
/// computes what the batch (and the scalar [`super::light_point`]) would: [`Interpolant::at`]'s
/// operations in its order.
#[inline(always)]
fn shade_block<L: Lane>(
    scene: &PhongScene,
    params: &PhongParams,
    corners: &PhongCorners,
    bary: &[[f32; 2]],
    at: usize,
    out: &mut ShadedPixels,
) {
    let (bary, width) = (&bary[..L::WIDTH], L::WIDTH);
    let (b1, b2) = L::from_pairs(bary);
    let (p, n) = (
        interpolate(corners.p, b1, b2),
        interpolate(corners.n, b1, b2),
    );
    let light = light_lanes(scene, params, p, n);
    if let BaseColor::Uniform(c) = corners.base {
        // Only the lit color is written: combined in lanes, one transpose.
        let (diffuse, specular) = light;
        let lit = lit_lanes(V3::splat(c.truncate()), diffuse, specular);
        L::to_rows(lit, 1.0, &mut out.color[at..at + width]);
        return;
    }
    let mut base = [Vec4::ZERO; MAX_LANES];
    for (base, b) in base.iter_mut().zip(bary) {
        *base = corners.base.at(*b);
    }
    put_results(&base[..width], light, |k, d, s| {
        out.put(at + k, d, s);
    });
}

/// The lit color `base · diffuse + specular` per lane and channel (what
/// [`super::lit_color`] computes for one pixel).
#[inline(always)]
fn lit_lanes<L: Lane>(base: V3<L>, diffuse: V3<L>, specular: V3<L>) -> V3<L> {
    V3 {
        x: base.x * diffuse.x + specular.x,
        y: base.y * diffuse.y + specular.y,
        z: base.z * diffuse.z + specular.z,
    }
}

/// [`Interpolant::at`] per lane, in its order (no closure: a closure's body is compiled
/// without the AVX of [`shade_blocks_avx`], and its operations would become calls).
#[inline(always)]
fn interpolate<L: Lane>(v: &Interpolant, b1: L, b2: L) -> V3<L> {
    V3 {
        x: L::splat(v.origin.x) + L::splat(v.d1.x) * b1 + L::splat(v.d2.x) * b2,
        y: L::splat(v.origin.y) + L::splat(v.d1.y) * b1 + L::splat(v.d2.y) * b2,
        z: L::splat(v.origin.z) + L::splat(v.d1.z) * b1 + L::splat(v.d2.z) * b2,
    }
}

/// `b · b`.
#[inline(always)]
fn square<L: Lane>(b: L) -> L {
    b * b
}

/// [`super::light_point`] per lane, at world positions `p` with interpolated
/// normals `n`: diffuse and specular light.
#[inline(always)]
fn light_lanes<L: Lane>(
    scene: &PhongScene,
    material: &PhongParams,
    p: V3<L>,
    n: V3<L>,
) -> (V3<L>, V3<L>) {
    if scene.gray {
        let (diffuse, specular) = if scene.shadowed {
            light_channels::<L, Gray<L>, true>(scene, material, p, n)
        } else {
            light_channels::<L, Gray<L>, false>(scene, material, p, n)
        };
        (diffuse.rgb(), specular.rgb())
    } else {
        if scene.shadowed {
            light_channels::<L, V3<L>, true>(scene, material, p, n)
        } else {
            light_channels::<L, V3<L>, false>(scene, material, p, n)
        }
    }
}

/// [`light_lanes`] summing the light in channels `C`.
#[inline(always)]
fn light_channels<L: Lane, C: Channels<L>, const SHADOWED: bool>(
    scene: &PhongScene,
    material: &PhongParams,
    p: V3<L>,
    n: V3<L>,
) -> (C, C) {
    let n = n.normalize_or(V3::splat(Vec3::ZERO));
    let back = V3::splat(-scene.view.forward);
    let v = if scene.view.orthographic {
        back
    } else {
        V3::splat(scene.view.eye).sub(p).normalize_or(back)
    };
    let mut diffuse = C::splat(scene.ambient * material.ambient);
    let mut specular = C::splat(Vec3::ZERO);
    for light in scene.lights {
        let (l, mut radiance, reaches) = incidence_lanes::<L, C>(light, p);
        if SHADOWED && let Some(shadow) = light.shadow {
            radiance = radiance.scale(shadow_lanes(&scene.shadows, shadow, p, n, l));
        }
        let n_dot_l = n.dot(l);
        let above = reaches & n_dot_l.cmp_gt(L::ZERO);
        diffuse.add_light_where(above, radiance, L::splat(material.diffuse) * n_dot_l);
        if material.specular > 0.0 {
            let term = match material.model {
                SpecularModel::Phong => {
                    let r = n.scale(L::splat(2.0) * n_dot_l).sub(l);
                    r.dot(v).max(L::ZERO)
                }
                SpecularModel::BlinnPhong => {
                    let half = l.add(v);
                    let rcp = L::ONE / half.length();
                    let ok = rcp.cmp_gt(L::ZERO) & rcp.cmp_lt(L::splat(f32::INFINITY));
                    (n.dot(half) * rcp).max(L::ZERO) & ok
                }
            };
            let power = power_lanes(term, material);
            specular.add_light_where(above, radiance, L::splat(material.specular) * power);
        }
    }
    (diffuse, specular)
}

/// The fraction of a shadowed light reaching each lane's point: the scalar lookup
/// ([`super::ShadowLookup::visibility`]) lane by lane, on the lanes' own position, unit
/// normal and light direction, so each lane gets the bits the scalar path computes (where
/// the light is below the surface the lanes mask its light out, as the scalar path skips it).
#[inline(always)]
fn shadow_lanes<L: Lane>(
    shadows: &super::ShadowLookup,
    shadow: u32,
    p: V3<L>,
    n: V3<L>,
    l: V3<L>,
) -> L {
    let mut rows = [[Vec4::ZERO; MAX_LANES]; 3];
    for (rows, v) in rows.iter_mut().zip([p, n, l]) {
        L::to_rows(v, 0.0, &mut rows[..L::WIDTH]);
    }
    let mut visible = [[0.0f32; 2]; MAX_LANES];
    for (k, v) in visible.iter_mut().enumerate().take(L::WIDTH) {
        let [p, n, l] = [rows[0][k], rows[1][k], rows[2][k]].map(Vec4::truncate);
        v[0] = shadows.visibility(shadow, p, n, l);
    }
    L::from_pairs(&visible[..L::WIDTH]).0
}

/// [`LightSample::incidence`] per lane: direction to the light, radiance arriving, and
/// where the direction exists (an all-ones mask).
#[inline(always)]
fn incidence_lanes<L: Lane, C: Channels<L>>(light: &LightSample, p: V3<L>) -> (V3<L>, C, L) {
    let radiance = C::splat(light.radiance);
    let all = L::ZERO.cmp_lt(L::ONE);
    match light.kind {
        PreparedKind::Directional { to_light } => (V3::splat(to_light), radiance, all),
        PreparedKind::Point { position, range } => {
            let d = V3::splat(position).sub(p);
            let dist = d.length();
            let (l, ok) = d.try_normalize();
            (l, radiance.scale(distance_attenuation(dist, range)), ok)
        }
        PreparedKind::Spot {
            position,
            direction,
            range,
            cos_inner,
            cos_outer,
        } => {
            let d = V3::splat(position).sub(p);
            let dist = d.length();
            let (l, ok) = d.try_normalize();
            let cos_angle = V3 {
                x: -l.x,
                y: -l.y,
                z: -l.z,
            }
            .dot(V3::splat(direction));
            // `(radiance · distance term) · cone`, the scalar order.
            let cone = spot_attenuation(cos_angle, cos_inner, cos_outer);
            let arriving = radiance
                .scale(distance_attenuation(dist, range))
                .scale(cone);
            (l, arriving, ok)
        }
    }
}

/// [`super::distance_attenuation`] per lane.
#[inline(always)]
fn distance_attenuation<L: Lane>(distance: L, range: f32) -> L {
    let ratio = distance / L::splat(range);
    let window = clamp01(L::ONE - ratio * ratio * ratio * ratio);
    window * window / (distance * distance).max(L::splat(1e-8))
}

/// [`super::spot_attenuation`] per lane.
#[inline(always)]
fn spot_attenuation<L: Lane>(cos_angle: L, cos_inner: f32, cos_outer: f32) -> L {
    let width = (cos_inner - cos_outer).max(1e-6);
    let t = clamp01((cos_angle - L::splat(cos_outer)) / L::splat(width));
    t * t
}

/// `f32::clamp(x, 0, 1)` per lane (NaN stays NaN).
#[inline(always)]
fn clamp01<L: Lane>(x: L) -> L {
    let below = x.cmp_lt(L::ZERO);
    let above = x.cmp_gt(L::ONE);
    below.blend(L::ZERO, above.blend(L::ONE, x))
}

/// [`super::specular_power`] per lane: the exponent is the same for every lane, so whole
/// exponents square all lanes together.
#[inline(always)]
fn power_lanes<L: Lane>(term: L, material: &PhongParams) -> L {
    match material.exponent {
        // Powers of two (the usual shininess: 8, 16, 32, ...) are that many squarings, which
        // is what `whole_power` computes for them (its last step multiplies 1 by the square),
        // without its loop.
        Some(n) if n.is_power_of_two() => match n.trailing_zeros() {
            0 => term,
            1 => square(term),
            2 => square(square(term)),
            3 => square(square(square(term))),
            4 => square(square(square(square(term)))),
            5 => square(square(square(square(square(term))))),
            _ => super::whole_power(term, n, L::ONE),
        },
        Some(n) => super::whole_power(term, n, L::ONE),
        None => term.map(|t| t.powf(material.shininess)),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lighting::{light_point, lit_color, view_vector};
    use crate::test_support::Rng;

    fn view(eye: Vec3, orthographic: bool) -> View {
        crate::test_support::view(eye, (-eye).normalize_or(Vec3::NEG_Z), orthographic)
    }

    fn lights(rng: &mut Rng) -> Vec<LightSample> {
        let mut radiance = || Vec3::new(rng.unit(), rng.unit(), rng.unit()) * 3.0;
        let (r1, r2, r3) = (radiance(), radiance(), radiance());
        vec![
            LightSample {
                kind: PreparedKind::Directional {
                    to_light: rng.vec3(1.0).normalize(),
                },
                radiance: r1,
                shadow: None,
            },
            LightSample {
                kind: PreparedKind::Point {
                    position: rng.vec3(2.0),
                    range: rng.range(0.5, 4.0),
                },
                radiance: r2,
                shadow: None,
            },
            LightSample {
                kind: PreparedKind::Spot {
                    position: rng.vec3(2.0),
                    direction: rng.vec3(1.0).normalize(),
                    range: rng.range(1.0, 6.0),
                    cos_inner: 0.9,
                    cos_outer: 0.6,
                },
                radiance: r3,
                shadow: None,
            },
        ]
    }

    /// One shadow view looking down −Z over the test scenes' points (±3 units, depth ±5), its
    /// 32² map of random depths, and the light casting through it (a 3 × 3 PCF kernel).
    fn shadow_maps(
        rng: &mut Rng,
    ) -> (
        limner_engine::pipeline::ShadowViews,
        limner_engine::pipeline::ShadowMaps,
    ) {
        use limner_engine::pipeline::{
            LightShadow, LightShadowKind, ShadowMap, ShadowMaps, ShadowView, ShadowViews,
        };
        let size = 32;
        let settings = limner_engine::ShadowSettings {
            pcf_radius: 1,
            ..limner_engine::ShadowSettings::with_map_size(size)
        };
        let views = ShadowViews {
            lights: vec![LightShadow {
                light: bevy_ecs::entity::Entity::PLACEHOLDER,
                settings,
                kind: LightShadowKind::Spot,
                first_view: 0,
                view_count: 1,
            }],
            views: vec![ShadowView {
                view_projection: glam::camera::rh::proj::directx::orthographic(
                    -3.0, 3.0, -3.0, 3.0, -5.0, 5.0,
                ),
                size,
                texel: 6.0 / size as f32,
                orthographic: true,
                forward: Vec3::NEG_Z,
                origin: Vec3::ZERO,
                casters: Vec::new(),
            }],
        };
        let maps = ShadowMaps {
            maps: vec![ShadowMap {
                size,
                depth: (0..size * size).map(|_| rng.unit()).collect(),
                triangles: 0,
                fragments: 0,
                fragments_passed: 0,
            }],
        };
        (views, maps)
    }

    /// What `ShadeContext::shade_triangle` computes for a Phong pixel, one pixel at a time.
    fn scalar(
        scene: &PhongScene,
        material: &Material,
        c: &PhongCorners,
        b: [f32; 2],
    ) -> (Vec4, Vec3) {
        let p = c.p.at(b).truncate();
        let n = c.n.at(b).truncate().normalize_or_zero();
        let v = view_vector(scene.view, p);
        let lit = light_point(
            material,
            scene.ambient,
            scene.lights,
            &scene.shadows,
            p,
            n,
            v,
        );
        let base = c.base.at(b);
        ((base.truncate() * lit.diffuse).extend(base.w), lit.specular)
    }

    /// Whole exponents (powers of two and others, 0 and 256 at the ends), fractional ones and
    /// one past the whole range.
    const SHININESS: [f32; 11] = [32.0, 1.0, 0.0, 7.5, 256.0, 300.0, 2.0, 4.0, 8.0, 16.0, 64.0];

    #[test]
    fn lanes_are_bit_identical_to_the_scalar_lighting() {
        let mut rng = Rng(0x9e37_79b9_7f4a_7c15);
        let (shadow_views, shadow_maps) = shadow_maps(&mut rng);
        for case in 0..400 {
            let corner_p = [0, 1, 2].map(|_| rng.vec3(2.0).extend(0.0));
            let p = Interpolant::of(corner_p);
            let mut scene_lights = lights(&mut rng);
            let mut eye = rng.vec3(5.0);
            if case % 13 == 0 {
                // A pixel exactly at vertex 0 below: put a light, and sometimes the eye, there.
                scene_lights[1].kind = PreparedKind::Point {
                    position: corner_p[0].truncate(),
                    range: 2.0,
                };
                if case % 26 == 0 {
                    eye = corner_p[0].truncate();
                }
            }
            let view = view(eye, case % 5 == 0);
            if case % 10 == 5 {
                // Orthographic, lit from straight behind: `L + V` is exactly zero, so the
                // half vector does not exist (Blinn-Phong's specular term is 0 there).
                scene_lights[0].kind = PreparedKind::Directional {
                    to_light: view.forward,
                };
            }
            // Every fourth scene has white lights of any intensity: with a white ambient light
            // (all but every eighth scene) it is lit in one channel.
            let gray_lights = case % 4 == 3;
            if gray_lights {
                for light in &mut scene_lights {
                    light.radiance = Vec3::splat(light.radiance.x);
                }
            }
            let a = rng.unit() * 0.3;
            let ambient = match case % 8 {
                7 => Vec3::new(a, a * 0.5, a),
                _ => Vec3::splat(a),
            };
            // Half the scenes on SSE registers only, the others on AVX where it exists.
            let avx = (case / 5) % 2 == 0;
            // Every third scene's first light casts a shadow (a random depth map over the
            // scene): its visibility is looked up per lane, between 0 and 1.
            if case % 3 == 1 {
                scene_lights[0].shadow = Some(0);
            }
            let shadows = crate::lighting::ShadowLookup::new(&shadow_views, &shadow_maps, &view);
            let scene = PhongScene::new(&view, ambient, &scene_lights)
                .with_avx(avx)
                .with_shadows(shadows);
            assert_eq!(
                scene.avx.is_some(),
                avx && avx::AvxToken::detect().is_some(),
                "case {case}"
            );
            let gray = gray_lights && case % 8 != 7;
            assert_eq!(scene.is_gray(), gray, "case {case}");
            let material = Material {
                specular_model: if case % 2 == 0 {
                    SpecularModel::BlinnPhong
                } else {
                    SpecularModel::Phong
                },
                shininess: SHININESS[case % SHININESS.len()],
                specular: if case % 7 == 0 { 0.0 } else { rng.unit() },
                ..Material::default()
            };
            // Some triangles have a zero normal, or the eye or a light on the surface.
            let mut n = Interpolant::of([0, 1, 2].map(|_| rng.vec3(1.0).extend(0.0)));
            if case % 11 == 0 {
                n = Interpolant::of([Vec4::ZERO; 3]);
            }
            // Every third triangle has one base color (no vertex colors).
            let base = match case % 3 {
                0 => BaseColor::Uniform(Vec4::new(rng.unit(), rng.unit(), rng.unit(), 0.5)),
                _ => BaseColor::Corners(
                    [0, 1, 2].map(|_| Vec4::new(rng.unit(), rng.unit(), rng.unit(), 1.0)),
                ),
            };
            let corners = PhongCorners {
                p: &p,
                n: &n,
                base: &base,
            };
            // Up to two double blocks, a wide one, a narrow one and three left.
            let count = 1 + case % 47;
            let bary: Vec<[f32; 2]> = (0..count)
                .map(|k| match (case % 13, k) {
                    (0, 0) => [0.0, 0.0], // exactly at vertex 0
                    _ => {
                        let b1 = rng.unit();
                        [b1, (1.0 - b1) * rng.unit()]
                    }
                })
                .collect();
            // Every third pixel has other material constants: the batch is lit early.
            let other = Material {
                shininess: 5.0,
                ..material.clone()
            };
            let material_of = |k: usize| if k % 3 == 2 { &other } else { &material };
            let mut color = vec![Vec4::NAN; count];
            let mut out = ShadedPixels { color: &mut color };
            let mut batch = PhongBatch::default();
            for (k, &b) in bary.iter().enumerate() {
                let point = (p.at(b), n.at(b), base.at(b));
                let params = PhongParams::of(material_of(k));
                batch.use_params(&scene, params, &mut out);
                batch.push(&scene, point, k, &mut out);
            }
            batch.flush(&scene, &mut out);
            let bits = |v: Vec4| v.to_array().map(f32::to_bits);
            // Whole blocks of one triangle's pixels (of 16, 8, then 4), lit without the batch.
            let mut c = vec![Vec4::NAN; count];
            let mut block = ShadedPixels { color: &mut c };
            let params = PhongParams::of(&material);
            let done = shade_blocks(&scene, &params, &corners, &bary, 0, &mut block);
            // Blocks of 16, 8 and 4 leave what no block of 4 takes.
            let expected = count / DOUBLE_BLOCK_LANES * DOUBLE_BLOCK_LANES;
            let expected = expected + (count - expected) / WIDE_BLOCK_LANES * WIDE_BLOCK_LANES;
            let expected = expected + (count - expected) / BLOCK_LANES * BLOCK_LANES;
            assert_eq!(done, expected, "case {case}");
            for k in 0..count {
                if k >= done {
                    assert!(c[k].is_nan(), "case {case} pixel {k}");
                    continue;
                }
                let (want_d, want_s) = scalar(&scene, &material, &corners, bary[k]);
                let color = lit_color(want_d, want_s);
                assert_eq!(bits(c[k]), bits(color), "case {case} block pixel {k}");
            }
            for k in 0..count {
                let (d, s) = scalar(&scene, material_of(k), &corners, bary[k]);
                assert_eq!(
                    bits(color[k]),
                    bits(lit_color(d, s)),
                    "case {case} pixel {k}"
                );
            }
        }
    }
}
