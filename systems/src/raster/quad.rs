//! Four `f64` lanes for the rasterizer's exact edge functions: `wide`'s `f64x4` (two SSE
//! registers on baseline x86-64) or, where the processor has it, one AVX register. Both
//! perform the same IEEE operations, so they give the same bits; the walks are written once,
//! generic over [`Quad`], and compiled a second time for AVX.

use std::ops::{Add, Mul};
use wide::{CmpGe, f32x4, f64x4};

/// Four `f64` lanes, added, multiplied, compared and rounded as SSE does them.
pub(super) trait Quad: Copy + Add<Output = Self> + Mul<Output = Self> {
    fn splat(v: f64) -> Self;
    fn from_array(v: [f64; 4]) -> Self;
    /// All-ones `f32` lanes where lane `k` of each `ev[i]` is at least `bias[i]` (zero
    /// elsewhere): a mask for the `f32` depths and `u32` triangles of the same samples.
    fn inside(ev: &[Self; 3], bias: &[Self; 3]) -> f32x4;
    /// Each lane rounded to `f32` as `as f32` rounds it.
    fn to_f32(self) -> f32x4;
}

impl Quad for f64x4 {
    #[inline(always)]
    fn splat(v: f64) -> Self {
        f64x4::splat(v)
    }
    #[inline(always)]
    fn from_array(v: [f64; 4]) -> Self {
        f64x4::from(v)
    }
    #[inline(always)]
    fn inside(ev: &[Self; 3], bias: &[Self; 3]) -> f32x4 {
        let inside = ev[0].cmp_ge(bias[0]) & ev[1].cmp_ge(bias[1]) & ev[2].cmp_ge(bias[2]);
        crate::lane_masks::lane_mask(inside.move_mask() as u32)
    }
    #[inline(always)]
    fn to_f32(self) -> f32x4 {
        super::lanes::to_f32(self)
    }
}

#[cfg(target_arch = "x86_64")]
pub(super) use avx::{Avx4, AvxToken};

#[cfg(not(target_arch = "x86_64"))]
pub(super) use no_avx::AvxToken;

#[cfg(not(target_arch = "x86_64"))]
mod no_avx {
    /// Uninhabited: [`AvxToken::detect`] always answers `None`.
    #[derive(Clone, Copy, Debug, PartialEq, Eq)]
    pub(in crate::raster) enum AvxToken {}

    impl AvxToken {
        /// No AVX off x86-64.
        pub(in crate::raster) fn detect() -> Option<Self> {
            None
        }
    }
}

#[cfg(target_arch = "x86_64")]
mod avx {
    use super::Quad;
    use std::arch::x86_64::*;
    use std::ops::{Add, Mul};
    use wide::f32x4;

    /// Proof that the processor has AVX: its field is private to this module, so the
    /// only way to get one is [`AvxToken::detect`], which asks
    /// `is_x86_feature_detected!`. The walk compiled for AVX takes one as an argument,
    /// so it cannot be called where AVX was not found.
    #[derive(Clone, Copy, Debug, PartialEq, Eq)]
    pub(in crate::raster) struct AvxToken(());

    impl AvxToken {
        /// A token where the processor has AVX (`std` caches the answer).
        pub(in crate::raster) fn detect() -> Option<Self> {
            std::arch::is_x86_feature_detected!("avx").then_some(AvxToken(()))
        }
    }

    /// Four `f64` lanes in one AVX register. They are operated on only inside the walk
    /// compiled for AVX, which takes an [`AvxToken`]: that is what makes every `unsafe`
    /// block below sound.
    #[derive(Clone, Copy)]
    pub(in crate::raster) struct Avx4(__m256d);

    impl Add for Avx4 {
        type Output = Avx4;
        #[inline(always)]
        fn add(self, o: Avx4) -> Avx4 {
            // SAFETY: AVX is present (see `Avx4`).
            Avx4(unsafe { _mm256_add_pd(self.0, o.0) })
        }
    }

    impl Mul for Avx4 {
        type Output = Avx4;
        #[inline(always)]
        fn mul(self, o: Avx4) -> Avx4 {
            // SAFETY: AVX is present (see `Avx4`).
            Avx4(unsafe { _mm256_mul_pd(self.0, o.0) })
        }
    }

    impl Quad for Avx4 {
        #[inline(always)]
        fn splat(v: f64) -> Self {
            // SAFETY: AVX is present (see `Avx4`).
            Avx4(unsafe { _mm256_set1_pd(v) })
        }
        #[inline(always)]
        fn from_array(v: [f64; 4]) -> Self {
            // SAFETY: AVX is present (see `Avx4`); the load reads the four `f64` of `v`.
            Avx4(unsafe { _mm256_loadu_pd(v.as_ptr()) })
        }
        #[inline(always)]
        fn inside(ev: &[Self; 3], bias: &[Self; 3]) -> f32x4 {
            // SAFETY: AVX is present (see `Avx4`). The lanes are whole numbers, never
            // NaN: the ordered comparison is `>=` as SSE's. Each 64-bit mask lane is all
            // ones or zero, so its low half is the `f32` lane's mask: the even halves of
            // both 128-bit parts, gathered by one shuffle. `f32x4` is four `f32` like
            // `__m128`.
            unsafe {
                let a = _mm256_cmp_pd::<_CMP_GE_OQ>(ev[0].0, bias[0].0);
                let b = _mm256_cmp_pd::<_CMP_GE_OQ>(ev[1].0, bias[1].0);
                let c = _mm256_cmp_pd::<_CMP_GE_OQ>(ev[2].0, bias[2].0);
                let mask = _mm256_castpd_ps(_mm256_and_pd(_mm256_and_pd(a, b), c));
                let (low, high) = (
                    _mm256_castps256_ps128(mask),
                    _mm256_extractf128_ps::<1>(mask),
                );
                std::mem::transmute::<__m128, f32x4>(_mm_shuffle_ps::<0b10_00_10_00>(low, high))
            }
        }
        #[inline(always)]
        fn to_f32(self) -> f32x4 {
            // SAFETY: AVX is present (see `Avx4`); `f32x4` is four `f32` like `__m128`.
            // The conversion rounds by the current mode, to nearest as `as f32` does.
            unsafe { std::mem::transmute::<__m128, f32x4>(_mm256_cvtpd_ps(self.0)) }
        }
    }
}
