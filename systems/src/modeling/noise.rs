//! Ken Perlin's improved gradient noise (SIGGRAPH 2002) in 2D and 3D, and its fractal sums
//! (book ch. 10): fractional Brownian motion (`fbm`, octaves of noise at doubling frequency
//! and halving amplitude) and turbulence (the same with `|noise|`, which creases).
//!
//! "Improved" means the quintic fade `6t⁵ − 15t⁴ + 10t³` (continuous second derivative, so
//! no lattice artifacts in shading) and gradients taken from the 12 edges of a cube. The
//! noise is exactly 0 at every lattice point (all offsets to the cell corner vanish there),
//! deterministic for a seed, and within `[−1, 1]`. Seed 0 is Perlin's reference permutation;
//! other seeds shuffle it with a seeded SplitMix64.

use super::lsystem::SplitMix64;
use glam::{Vec2, Vec3};
use limner_engine::error::{LimnerError, Result};

/// Perlin's reference permutation of 0..=255.
const REFERENCE: [u8; 256] = [
    151, 160, 137, 91, 90, 15, 131, 13, 201, 95, 96, 53, 194, 233, 7, 225, 140, 36, 103, 30, 69,
    142, 8, 99, 37, 240, 21, 10, 23, 190, 6, 148, 247, 120, 234, 75, 0, 26, 197, 62, 94, 252, 219,
    203, 117, 35, 11, 32, 57, 177, 33, 88, 237, 149, 56, 87, 174, 20, 125, 136, 171, 168, 68, 175,
    74, 165, 71, 134, 139, 48, 27, 166, 77, 146, 158, 231, 83, 111, 229, 122, 60, 211, 133, 230,
    220, 105, 92, 41, 55, 46, 245, 40, 244, 102, 143, 54, 65, 25, 63, 161, 1, 216, 80, 73, 209, 76,
    132, 187, 208, 89, 18, 169, 200, 196, 135, 130, 116, 188, 159, 86, 164, 100, 109, 198, 173,
    186, 3, 64, 52, 217, 226, 250, 124, 123, 5, 202, 38, 147, 118, 126, 255, 82, 85, 212, 207, 206,
    59, 227, 47, 16, 58, 17, 182, 189, 28, 42, 223, 183, 170, 213, 119, 248, 152, 2, 44, 154, 163,
    70, 221, 153, 101, 155, 167, 43, 172, 9, 129, 22, 39, 253, 19, 98, 108, 110, 79, 113, 224, 232,
    178, 185, 112, 104, 218, 246, 97, 228, 251, 34, 242, 193, 238, 210, 144, 12, 191, 179, 162,
    241, 81, 51, 145, 235, 249, 14, 239, 107, 49, 192, 214, 31, 181, 199, 106, 157, 184, 84, 204,
    176, 115, 121, 50, 45, 127, 4, 150, 254, 138, 236, 205, 93, 222, 114, 67, 29, 24, 72, 243, 141,
    128, 195, 78, 66, 215, 61, 156, 180,
];

/// A seeded noise generator: the doubled permutation table. Build one and reuse it when
/// sampling many points (`perlin3` builds one per call).
#[derive(Debug, Clone, PartialEq)]
pub struct Perlin {
    perm: [u8; 512],
}

fn fade(t: f64) -> f64 {
    t * t * t * (t * (t * 6.0 - 15.0) + 10.0)
}

fn lerp(t: f64, a: f64, b: f64) -> f64 {
    a + t * (b - a)
}

/// Perlin's 12 cube-edge gradients (16 cases, four repeated) dotted with `(x, y, z)`.
fn grad3(hash: u8, x: f64, y: f64, z: f64) -> f64 {
    let h = hash & 15;
    let u = if h < 8 { x } else { y };
    let v = if h < 4 {
        y
    } else if h == 12 || h == 14 {
        x
    } else {
        z
    };
    (if h & 1 == 0 { u } else { -u }) + (if h & 2 == 0 { v } else { -v })
}

/// Eight unit-length gradients in 2D (the axes and the diagonals), dotted with `(x, y)`.
fn grad2(hash: u8, x: f64, y: f64) -> f64 {
    const D: f64 = std::f64::consts::FRAC_1_SQRT_2;
    match hash & 7 {
        0 => x,
        1 => -x,
        2 => y,
        3 => -y,
        4 => D * (x + y),
        5 => D * (x - y),
        6 => D * (-x + y),
        _ => D * (-x - y),
    }
}

impl Perlin {
    /// The generator for `seed` (0: Perlin's reference table).
    pub fn new(seed: u32) -> Self {
        let mut p = REFERENCE;
        if seed != 0 {
            let mut rng = SplitMix64(seed as u64);
            for i in (1..256).rev() {
                let j = (rng.next_u64() % (i as u64 + 1)) as usize;
                p.swap(i, j);
            }
        }
        let mut perm = [0u8; 512];
        for i in 0..512 {
            perm[i] = p[i & 255];
        }
        Self { perm }
    }

    fn p(&self, i: usize) -> usize {
        self.perm[i] as usize
    }

    /// Improved noise at `p` (period 256 along each axis).
    pub fn noise3(&self, p: Vec3) -> f32 {
        if !p.is_finite() {
            return 0.0;
        }
        let (x, y, z) = (p.x as f64, p.y as f64, p.z as f64);
        let (fx, fy, fz) = (x.floor(), y.floor(), z.floor());
        let (xi, yi, zi) = (
            (fx as i64 & 255) as usize,
            (fy as i64 & 255) as usize,
            (fz as i64 & 255) as usize,
        );
        let (x, y, z) = (x - fx, y - fy, z - fz);
        let (u, v, w) = (fade(x), fade(y), fade(z));
        let a = self.p(xi) + yi;
        let (aa, ab) = (self.p(a) + zi, self.p(a + 1) + zi);
        let b = self.p(xi + 1) + yi;
        let (ba, bb) = (self.p(b) + zi, self.p(b + 1) + zi);
        let g = |i: usize, dx: f64, dy: f64, dz: f64| grad3(self.perm[i], dx, dy, dz);
        let r = lerp(
            w,
            lerp(
                v,
                lerp(u, g(aa, x, y, z), g(ba, x - 1.0, y, z)),
                lerp(u, g(ab, x, y - 1.0, z), g(bb, x - 1.0, y - 1.0, z)),
            ),
            lerp(
                v,
                lerp(u, g(aa + 1, x, y, z - 1.0), g(ba + 1, x - 1.0, y, z - 1.0)),
                lerp(
                    u,
                    g(ab + 1, x, y - 1.0, z - 1.0),
                    g(bb + 1, x - 1.0, y - 1.0, z - 1.0),
                ),
            ),
        );
        r as f32
    }

    /// Improved noise in 2D at `p` (unit gradients in eight directions).
    pub fn noise2(&self, p: Vec2) -> f32 {
        if !p.is_finite() {
            return 0.0;
        }
        let (x, y) = (p.x as f64, p.y as f64);
        let (fx, fy) = (x.floor(), y.floor());
        let (xi, yi) = ((fx as i64 & 255) as usize, (fy as i64 & 255) as usize);
        let (x, y) = (x - fx, y - fy);
        let (u, v) = (fade(x), fade(y));
        let (a, b) = (self.p(xi) + yi, self.p(xi + 1) + yi);
        let g = |i: usize, dx: f64, dy: f64| grad2(self.perm[i], dx, dy);
        lerp(
            v,
            lerp(u, g(a, x, y), g(b, x - 1.0, y)),
            lerp(u, g(a + 1, x, y - 1.0), g(b + 1, x - 1.0, y - 1.0)),
        ) as f32
    }
}

/// Improved Perlin noise at `p` for `seed`: 0 at integer points, in `[−1, 1]`.
pub fn perlin3(p: Vec3, seed: u32) -> f32 {
    Perlin::new(seed).noise3(p)
}

/// 2D improved Perlin noise at `p` for `seed`: 0 at integer points, in `[−1, 1]`.
pub fn perlin2(p: Vec2, seed: u32) -> f32 {
    Perlin::new(seed).noise2(p)
}

/// How octaves are summed: `octaves` layers, each `lacunarity` times the frequency and
/// `gain` times the amplitude of the one before; octave `k` uses seed `seed + k`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Fractal {
    /// Number of octaves, 1..=16.
    pub octaves: u32,
    /// Frequency factor per octave (finite, > 0; 2 is classic).
    pub lacunarity: f32,
    /// Amplitude factor per octave (finite, in (0, 1]; 0.5 is classic).
    pub gain: f32,
    /// Seed of the first octave.
    pub seed: u32,
}

impl Default for Fractal {
    fn default() -> Self {
        Self {
            octaves: 5,
            lacunarity: 2.0,
            gain: 0.5,
            seed: 0,
        }
    }
}

impl Fractal {
    /// Checks the parameters.
    pub fn validate(&self) -> Result<()> {
        let bad = |name: &'static str, value: String, expected: &'static str| {
            Err(LimnerError::InvalidParameter {
                name,
                value,
                expected,
            })
        };
        if !(1..=16).contains(&self.octaves) {
            return bad("octaves", self.octaves.to_string(), "1..=16");
        }
        if !(self.lacunarity.is_finite() && self.lacunarity > 0.0) {
            return bad("lacunarity", self.lacunarity.to_string(), "finite and > 0");
        }
        if !(self.gain.is_finite() && self.gain > 0.0 && self.gain <= 1.0) {
            return bad("gain", self.gain.to_string(), "in (0, 1]");
        }
        Ok(())
    }

    /// The generators of the octaves, built once.
    pub fn octave_generators(&self) -> Vec<Perlin> {
        (0..self.octaves)
            .map(|k| Perlin::new(self.seed.wrapping_add(k)))
            .collect()
    }
}

/// Sums octaves of `noise` and divides by the sum of amplitudes, so the result keeps the
/// noise's range.
fn octaves(f: &Fractal, gens: &[Perlin], mut sample: impl FnMut(&Perlin, f32) -> f32) -> f32 {
    let (mut sum, mut amp, mut total, mut freq) = (0.0f32, 1.0f32, 0.0f32, 1.0f32);
    for g in gens.iter().take(f.octaves as usize) {
        sum += amp * sample(g, freq);
        total += amp;
        amp *= f.gain;
        freq *= f.lacunarity;
    }
    sum / total
}

/// Fractional Brownian motion in 3D: `Σ gainᵏ noise(lacunarityᵏ p) / Σ gainᵏ`, in `[−1, 1]`.
/// Build `gens` with [`Fractal::octave_generators`].
pub fn fbm3(p: Vec3, f: &Fractal, gens: &[Perlin]) -> f32 {
    octaves(f, gens, |g, freq| g.noise3(p * freq))
}

/// Fractional Brownian motion in 2D, in `[−1, 1]`.
pub fn fbm2(p: Vec2, f: &Fractal, gens: &[Perlin]) -> f32 {
    octaves(f, gens, |g, freq| g.noise2(p * freq))
}

/// Turbulence in 3D: octaves of `|noise|`, in `[0, 1]`.
pub fn turbulence3(p: Vec3, f: &Fractal, gens: &[Perlin]) -> f32 {
    octaves(f, gens, |g, freq| g.noise3(p * freq).abs())
}

/// Turbulence in 2D, in `[0, 1]`.
pub fn turbulence2(p: Vec2, f: &Fractal, gens: &[Perlin]) -> f32 {
    octaves(f, gens, |g, freq| g.noise2(p * freq).abs())
}
