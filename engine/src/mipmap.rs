//! Mip chains: each level half the size of the one before (rounded down, at least 1), made
//! by an exact box filter in linear color. Both backends sample the same level data: the CPU
//! sampler reads these levels, the GPU backend uploads them.
//!
//! A level texel of a side that halves from `n` to `m = max(⌊n/2⌋, 1)` texels covers
//! `n/m` source texels: exactly two for even `n`, a little more than two for odd `n` (so
//! three source texels contribute, the outer ones partly: weights `(m − i, m, i + 1)/n`
//! for level texel `i`, i.e. what a box of that width covers of each). The filter is
//! separable (rows, then columns). sRGB texels are decoded to linear before averaging and
//! encoded again after, so an average of black and white is linear 0.5 (sRGB 188), not
//! byte 128; alpha is averaged as it is. Each level is reduced from the previous one kept
//! in `f32`, so rounding to bytes happens once per level.

use crate::texture::ColorSpace;
use std::sync::LazyLock;

/// One mip level below the base image: its size and RGBA8 texels, row-major, top row first.
#[derive(Debug, Clone, PartialEq)]
pub struct MipLevel {
    pub(crate) width: u32,
    pub(crate) height: u32,
    pub(crate) texels: Vec<[u8; 4]>,
}

impl MipLevel {
    /// Width in texels.
    pub fn width(&self) -> u32 {
        self.width
    }

    /// Height in texels.
    pub fn height(&self) -> u32 {
        self.height
    }

    /// The texels, row-major, top row first.
    pub fn texels(&self) -> &[[u8; 4]] {
        &self.texels
    }
}

/// How many levels a full chain of a `width × height` image has, the base included:
/// `⌊log₂ max(width, height)⌋ + 1` (Vulkan's and wgpu's count).
pub fn level_count(width: u32, height: u32) -> u32 {
    32 - width.max(height).max(1).leading_zeros()
}

/// The size of level `level` of a `width × height` image: each side `⌊side / 2^level⌋`,
/// at least 1.
pub fn level_size(width: u32, height: u32, level: u32) -> (u32, u32) {
    let side = |s: u32| s.checked_shr(level).unwrap_or(0).max(1);
    (side(width), side(height))
}

/// sRGB byte to linear value, for all 256 bytes (IEC 61966-2-1).
pub static SRGB_TO_LINEAR: LazyLock<[f32; 256]> = LazyLock::new(|| {
    std::array::from_fn(|i| {
        let c = i as f32 / 255.0;
        if c <= 0.04045 {
            c / 12.92
        } else {
            ((c + 0.055) / 1.055).powf(2.4)
        }
    })
});

/// A linear value in `[0, 1]` to its nearest sRGB byte.
pub(crate) fn linear_to_srgb_byte(v: f32) -> u8 {
    let v = v.clamp(0.0, 1.0);
    let s = if v <= 0.003_130_8 {
        v * 12.92
    } else {
        1.055 * v.powf(1.0 / 2.4) - 0.055
    };
    (s * 255.0).round().clamp(0.0, 255.0) as u8
}

/// What each texel of a reduced side reads: `(first source texel, weights)`, one to three
/// weights, summing to 1.
fn taps(n: u32, m: u32) -> Vec<(u32, [f32; 3], usize)> {
    if n == m {
        return (0..n).map(|i| (i, [1.0, 0.0, 0.0], 1)).collect();
    }
    // In units of 1/m source texel (source texel j covers [j·m, (j+1)·m), level texel i
    // covers [i·n, (i+1)·n)), every overlap is a whole number; each weight is overlap / n.
    (0..m)
        .map(|i| {
            let (lo, hi) = (u64::from(i) * u64::from(n), u64::from(i + 1) * u64::from(n));
            let m = u64::from(m);
            let first = lo / m;
            let mut w = [0.0; 3];
            let mut count = 0;
            let mut j = first;
            while j * m < hi {
                let overlap = ((j + 1) * m).min(hi) - (j * m).max(lo);
                w[count] = overlap as f32 / n as f32;
                count += 1;
                j += 1;
            }
            (first as u32, w, count)
        })
        .collect()
}

/// Reduces a linear RGBA image one level (sides `max(⌊side/2⌋, 1)`).
fn reduce(width: u32, height: u32, src: &[[f32; 4]]) -> (u32, u32, Vec<[f32; 4]>) {
    let (w2, h2) = level_size(width, height, 1);
    let (tx, ty) = (taps(width, w2), taps(height, h2));
    // Rows first: height × w2.
    let mut rows = Vec::with_capacity(height as usize * w2 as usize);
    for y in 0..height as usize {
        let row = &src[y * width as usize..][..width as usize];
        for &(first, w, count) in &tx {
            let mut acc = [0.0f32; 4];
            for (k, &wk) in w[..count].iter().enumerate() {
                let t = row[first as usize + k];
                for c in 0..4 {
                    acc[c] += wk * t[c];
                }
            }
            rows.push(acc);
        }
    }
    let mut out = Vec::with_capacity(h2 as usize * w2 as usize);
    for &(first, w, count) in &ty {
        for x in 0..w2 as usize {
            let mut acc = [0.0f32; 4];
            for (k, &wk) in w[..count].iter().enumerate() {
                let t = rows[(first as usize + k) * w2 as usize + x];
                for c in 0..4 {
                    acc[c] += wk * t[c];
                }
            }
            out.push(acc);
        }
    }
    (w2, h2, out)
}

/// The levels below a `width × height` base image (levels 1 to `level_count − 1`), each
/// reduced from the one before in linear color and encoded as `color_space` says.
pub(crate) fn build_chain(
    width: u32,
    height: u32,
    texels: &[[u8; 4]],
    color_space: ColorSpace,
) -> Vec<MipLevel> {
    let lut = &*SRGB_TO_LINEAR;
    let decode = |t: &[u8; 4]| -> [f32; 4] {
        let a = f32::from(t[3]) / 255.0;
        match color_space {
            ColorSpace::Srgb => [
                lut[t[0] as usize],
                lut[t[1] as usize],
                lut[t[2] as usize],
                a,
            ],
            ColorSpace::Linear => [
                f32::from(t[0]) / 255.0,
                f32::from(t[1]) / 255.0,
                f32::from(t[2]) / 255.0,
                a,
            ],
        }
    };
    let unorm = |v: f32| (v.clamp(0.0, 1.0) * 255.0).round() as u8;
    let encode = |t: &[f32; 4]| -> [u8; 4] {
        match color_space {
            ColorSpace::Srgb => [
                linear_to_srgb_byte(t[0]),
                linear_to_srgb_byte(t[1]),
                linear_to_srgb_byte(t[2]),
                unorm(t[3]),
            ],
            ColorSpace::Linear => [unorm(t[0]), unorm(t[1]), unorm(t[2]), unorm(t[3])],
        }
    };
    let levels = level_count(width, height);
    let mut chain = Vec::with_capacity(levels.saturating_sub(1) as usize);
    let mut current: Vec<[f32; 4]> = texels.iter().map(decode).collect();
    let (mut w, mut h) = (width, height);
    for _ in 1..levels {
        let (w2, h2, next) = reduce(w, h, &current);
        chain.push(MipLevel {
            width: w2,
            height: h2,
            texels: next.iter().map(encode).collect(),
        });
        (w, h, current) = (w2, h2, next);
    }
    chain
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counts_and_sizes_follow_the_floor_rule() {
        assert_eq!(level_count(1, 1), 1);
        assert_eq!(level_count(2, 1), 2);
        assert_eq!(level_count(256, 256), 9);
        assert_eq!(level_count(5, 3), 3);
        assert_eq!(level_count(1000, 7), 10);
        assert_eq!(level_size(5, 3, 1), (2, 1));
        assert_eq!(level_size(5, 3, 2), (1, 1));
        assert_eq!(level_size(1000, 7, 9), (1, 1));
        assert_eq!(level_size(1000, 7, 3), (125, 1));
    }

    #[test]
    fn odd_sides_weigh_what_the_box_covers() {
        // 5 → 2: each level texel covers 2.5 source texels.
        let t = taps(5, 2);
        assert_eq!(t[0], (0, [0.4, 0.4, 0.2], 3));
        assert_eq!(t[1], (2, [0.2, 0.4, 0.4], 3));
        // 3 → 1: all three, equally.
        let t = taps(3, 1);
        assert_eq!(t[0].0, 0);
        assert_eq!(t[0].2, 3);
        assert!(t[0].1.iter().all(|&w| (w - 1.0 / 3.0).abs() < 1e-7));
        // Even sides: pairs.
        assert_eq!(
            taps(4, 2),
            vec![(0, [0.5, 0.5, 0.0], 2), (2, [0.5, 0.5, 0.0], 2)]
        );
        for n in 2..40 {
            let m = (n / 2).max(1);
            for (first, w, count) in taps(n, m) {
                let sum: f32 = w[..count].iter().sum();
                assert!((sum - 1.0).abs() < 1e-6, "{n}→{m}: {w:?}");
                assert!(first + count as u32 <= n);
            }
        }
    }

    #[test]
    fn srgb_texels_average_in_linear_light() {
        // Black and white columns: the level texel is linear 0.5, sRGB byte 188 (not 128).
        let texels = [[0, 0, 0, 255], [255, 255, 255, 255]];
        let chain = build_chain(2, 1, &texels, ColorSpace::Srgb);
        assert_eq!(chain.len(), 1);
        assert_eq!(chain[0].texels(), &[[188, 188, 188, 255]]);
        // Linear data averages as it is; alpha is never decoded.
        let texels = [[0, 0, 0, 0], [255, 255, 255, 255]];
        let chain = build_chain(2, 1, &texels, ColorSpace::Linear);
        assert_eq!(chain[0].texels(), &[[128, 128, 128, 128]]);
        let chain = build_chain(2, 1, &texels, ColorSpace::Srgb);
        assert_eq!(chain[0].texels(), &[[188, 188, 188, 128]]);
    }

    #[test]
    fn every_byte_round_trips_and_flat_images_stay_flat() {
        for b in 0..=255u8 {
            assert_eq!(linear_to_srgb_byte(SRGB_TO_LINEAR[b as usize]), b);
        }
        // A flat odd-sized image keeps its color at every level, sRGB or linear.
        for space in [ColorSpace::Srgb, ColorSpace::Linear] {
            let texels = vec![[200, 17, 93, 250]; 7 * 5];
            let chain = build_chain(7, 5, &texels, space);
            let sizes: Vec<_> = chain.iter().map(|l| (l.width(), l.height())).collect();
            assert_eq!(sizes, [(3, 2), (1, 1)]);
            for level in &chain {
                assert!(level.texels().iter().all(|&t| t == [200, 17, 93, 250]));
            }
        }
    }

    #[test]
    fn npot_reduction_keeps_the_mean() {
        // A 7×3 linear ramp: every level's mean (weighted by texel area) equals the base's,
        // as a box filter with exact coverage must.
        let (w, h) = (7u32, 3u32);
        let texels: Vec<[u8; 4]> = (0..w * h)
            .map(|i| {
                [
                    (i * 12) as u8,
                    (255 - i * 12) as u8,
                    ((i % w) * 40) as u8,
                    255,
                ]
            })
            .collect();
        let mean = |t: &[[u8; 4]]| {
            let mut m = [0.0f64; 3];
            for texel in t {
                for c in 0..3 {
                    m[c] += f64::from(texel[c]) / t.len() as f64;
                }
            }
            m
        };
        let base = mean(&texels);
        let chain = build_chain(w, h, &texels, ColorSpace::Linear);
        assert_eq!(chain.len(), 2);
        assert_eq!((chain[0].width(), chain[0].height()), (3, 1));
        for level in &chain {
            let m = mean(level.texels());
            for c in 0..3 {
                // Each level rounds to bytes once: at most half a step off per level.
                assert!((m[c] - base[c]).abs() <= 1.0, "{m:?} vs {base:?}");
            }
        }
        // 7 → 3, first texel: source columns 0, 1 fully and 2 by a third (width 7/3).
        // Rows 3 → 1: the three rows equally.
        let col = |x: usize| (0..3).map(|y| f64::from(texels[y * 7 + x][0])).sum::<f64>() / 3.0;
        let expected = (col(0) + col(1) + col(2) / 3.0) * 3.0 / 7.0;
        assert_eq!(chain[0].texels()[0][0], expected.round() as u8);
    }
}
