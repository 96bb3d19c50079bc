//! Stores that bypass the caches (x86-64's non-temporal stores) for frame-sized outputs that
//! nothing reads again in the same stage: a normal store first reads each cache line it
//! does not hold (a frame's worth of reads for nothing) and then evicts data still in use.
//! Other targets use plain stores. Each function fences its own streaming stores
//! (`_mm_sfence`) before it returns: they are weakly ordered, and Rust's model of them
//! requires the fence before any later access (by this thread or, through a later
//! synchronization, by another) may observe them. Callers need no fence of their own.
//! Also here: [`prefetch`], the read hint for a record a loop will need shortly.

use glam::Vec4;
use limner_engine::pipeline::ScreenTriangle;

/// Linear colors to UNORM bytes (`c` clamped to `[0, 1]`, NaN as 0, `⌊c · 255 + ½⌋`), four
/// bytes per pixel into `out`, as [`crate::output::linear_to_unorm8`] does per channel.
pub fn encode_unorm8(colors: &[Vec4], out: &mut [u8]) {
    assert_eq!(out.len(), colors.len() * 4, "encode_unorm8: lengths differ");
    #[cfg(target_arch = "x86_64")]
    {
        use std::arch::x86_64::*;
        let offset = out.as_ptr().align_offset(16);
        // Whole pixels reach a 16-byte boundary only from a start aligned to 4 bytes.
        if !offset.is_multiple_of(4) {
            crate::output::encode_unorm8_plain(colors, out);
            return;
        }
        let head = (offset / 4).min(colors.len());
        crate::output::encode_unorm8_plain(&colors[..head], &mut out[..head * 4]);
        let (colors, out) = (&colors[head..], &mut out[head * 4..]);
        let mut quads = colors.chunks_exact(4);
        let mut bytes = out.chunks_exact_mut(16);
        // SAFETY: (all below) SSE2 is part of the x86-64 baseline; `Vec4` is a 16-byte
        // aligned `__m128` on this target; `b` is 16-byte aligned (after `head`) and holds 16
        // bytes.
        unsafe {
            let (zero, one) = (_mm_setzero_ps(), _mm_set1_ps(1.0));
            let (scale, half) = (_mm_set1_ps(255.0), _mm_set1_ps(0.5));
            // `max(v, 0)` gives its second operand where `v` is NaN: 0.
            let unorm = |v: Vec4| {
                let c = _mm_min_ps(_mm_max_ps(v.into(), zero), one);
                _mm_cvttps_epi32(_mm_add_ps(_mm_mul_ps(c, scale), half))
            };
            for (q, b) in (&mut quads).zip(&mut bytes) {
                // The colors 1 KB ahead: the hardware prefetcher stops at every 4 KB page,
                // and a row's colors span several (Output −12 % at 10 000 triangles). A
                // prefetch is only a hint: it never faults, even past the end.
                _mm_prefetch::<_MM_HINT_T0>(q.as_ptr().wrapping_add(64).cast::<i8>());
                let lo = _mm_packs_epi32(unorm(q[0]), unorm(q[1]));
                let hi = _mm_packs_epi32(unorm(q[2]), unorm(q[3]));
                _mm_stream_si128(b.as_mut_ptr().cast::<__m128i>(), _mm_packus_epi16(lo, hi));
            }
            // The streaming stores above are ordered before everything after this point.
            _mm_sfence();
        }
        crate::output::encode_unorm8_plain(quads.remainder(), bytes.into_remainder());
    }
    #[cfg(not(target_arch = "x86_64"))]
    crate::output::encode_unorm8_plain(colors, out);
}

/// Copies `src` into `dst` (equal lengths).
pub fn copy_triangles(dst: &mut [ScreenTriangle], src: &[ScreenTriangle]) {
    assert_eq!(dst.len(), src.len(), "copy_triangles: lengths differ");
    // Twelve 4-byte fields and no padding: three 16-byte words, all bytes initialized.
    const _: () = assert!(std::mem::size_of::<ScreenTriangle>() == 48);
    #[cfg(target_arch = "x86_64")]
    if dst.as_ptr().align_offset(16) == 0 {
        use std::arch::x86_64::{__m128i, _mm_loadu_si128, _mm_stream_si128};
        for (to, from) in dst.iter_mut().zip(src) {
            let (to, from) = (
                (to as *mut ScreenTriangle).cast::<__m128i>(),
                (from as *const ScreenTriangle).cast::<__m128i>(),
            );
            // SAFETY: both point to 48 initialized bytes (no padding, asserted above); `to`
            // is 16-byte aligned (the slice's start is, and 48 is a multiple of 16); SSE2
            // is part of the x86-64 baseline.
            unsafe {
                for k in 0..3 {
                    _mm_stream_si128(to.add(k), _mm_loadu_si128(from.add(k)));
                }
            }
        }
        // SAFETY: SSE is part of the x86-64 baseline. The fence orders the streaming stores
        // above before every later access.
        unsafe { std::arch::x86_64::_mm_sfence() };
        return;
    }
    dst.copy_from_slice(src);
}

/// Asks for the cache line of `p`, to be read soon (a hint: it never faults, and costs one
/// instruction where the line is cached already).
#[inline(always)]
pub fn prefetch<T>(p: &T) {
    #[cfg(target_arch = "x86_64")]
    // SAFETY: SSE is part of the x86-64 baseline; a prefetch reads nothing.
    unsafe {
        use std::arch::x86_64::{_MM_HINT_T0, _mm_prefetch};
        _mm_prefetch::<_MM_HINT_T0>((p as *const T).cast::<i8>());
    }
    #[cfg(not(target_arch = "x86_64"))]
    let _ = p;
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn triangle_copies_equal_the_source() {
        let tri = |i: i32| ScreenTriangle {
            x: [i, i + 1, i + 2],
            y: [-i, 7, i * 3],
            z: [0.25, i as f32, 0.5],
            inv_w: [1.0, 2.0, i as f32 * 0.1],
        };
        let src: Vec<ScreenTriangle> = (0..37).map(tri).collect();
        let unused = tri(-1);
        let mut dst = vec![unused; 39];
        copy_triangles(&mut dst[1..38], &src);
        assert_eq!(&dst[1..38], &src[..]);
        assert_eq!((dst[0], dst[38]), (unused, unused));
    }
}
