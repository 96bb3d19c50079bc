//! Image-based lighting for the metallic-roughness model: an [`Environment`]'s map
//! prefiltered once on the CPU (deterministic, parallel over texels), then looked up per
//! pixel by both backends with the same formulas (`shader.wgsl` reads these very tables).
//!
//! - **Specular**: [`SPECULAR_LEVELS`] equirectangular images for roughness `0, ¼, ½, ¾, 1`
//!   (level 0 is the map itself, halved until it is at most [`MAX_LEVEL0_WIDTH`] wide). Each
//!   texel of the others is the GGX-importance-sampled integral of the radiance around its
//!   direction with `N = V = R` (the split-sum assumption), weighted by `N·L`; each sample
//!   reads the map's box-filtered mip chain at the level its solid angle covers (filtered
//!   importance sampling, Křivánek & Colbert 2008, as Khronos' sample viewer does), so
//!   [`SPECULAR_SAMPLES`] samples are free of noise. Looked up bilinearly, linearly between
//!   the two levels around the roughness.
//! - **Diffuse**: the irradiance's 9 spherical-harmonic coefficients (Ramamoorthi & Hanrahan
//!   2001), the map projected with exact per-row solid angles and convolved with the clamped
//!   cosine (`Â₀ = π, Â₁ = 2π/3, Â₂ = π/4`), stored divided by `π` (the Lambert factor), so
//!   that [`PrefilteredEnvironment::diffuse`] is the radiance a white Lambert surface reflects.
//! - **BRDF**: the split-sum scale and bias `(A, B)` of `F₀·A + B`, integrated here for our
//!   GGX distribution and height-correlated Smith visibility ([`brdf_lut`]).
//!
//! Shading combines them as Fdez-Agüera's single- and multiple-scattering split sum (2019,
//! the sample viewer's form, with the diffuse weight `1 − (FssEss + FmsEms)` that conserves
//! energy): a white non-metal in a uniform environment reflects exactly its radiance.

use super::pbr;
use bevy_ecs::prelude::*;
use bevy_ecs::system::SystemParam;
use glam::{Vec3, Vec4};
use limner_engine::environment::{coordinates_of, direction_of};
use limner_engine::{Environment, EnvironmentMap, WorkerPool};
use rayon::prelude::*;
use std::f32::consts::PI;
use std::sync::{Arc, OnceLock};

/// Prefiltered specular levels, for roughness `k / (SPECULAR_LEVELS − 1)`.
pub const SPECULAR_LEVELS: usize = 5;
/// The widest specular level 0 kept (wider maps are box-halved until they fit).
pub const MAX_LEVEL0_WIDTH: u32 = 2048;
/// GGX samples per prefiltered texel.
pub const SPECULAR_SAMPLES: u32 = 96;
/// The BRDF table's side: `N·V` and roughness at `i / (LUT_SIZE − 1)`.
pub const LUT_SIZE: usize = 32;
/// Samples per BRDF table entry.
pub const LUT_SAMPLES: u32 = 1024;

/// Where one specular level's texels lie in [`PrefilteredEnvironment::texels`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Level {
    /// Width in texels.
    pub width: u32,
    /// Height in texels.
    pub height: u32,
    /// Index of its first texel.
    pub offset: u32,
}

/// An environment prefiltered for shading (see the module docs); independent of the
/// [`Environment`]'s intensity, which scales what the lookups return.
#[derive(Debug, Clone, PartialEq)]
pub struct PrefilteredEnvironment {
    /// The specular levels, roughness 0 first.
    pub levels: [Level; SPECULAR_LEVELS],
    /// All levels' texels, row-major, RGB (`w` = 0: the GPU buffer's layout).
    pub texels: Vec<Vec4>,
    /// Diffuse coefficients `c₀..c₈` of `1, y, z, x, xy, yz, 3z² − 1, xz, x² − y²`.
    pub sh: [Vec3; 9],
    /// The map's mean radiance (the ambient light it gives the classic models).
    pub mean: Vec3,
}

impl PrefilteredEnvironment {
    /// Prefilters `map` (in parallel on the current rayon pool; the result does not depend
    /// on the thread count).
    pub fn new(map: &EnvironmentMap) -> Self {
        let mut chain = vec![Image::of(map)];
        while chain[0].width > MAX_LEVEL0_WIDTH {
            chain[0] = chain[0].halved();
        }
        while chain.last().is_some_and(|m| m.width > 1 || m.height > 1) {
            let next = chain.last().expect("non-empty").halved();
            chain.push(next);
        }
        let base = &chain[0];
        let mut levels = [Level {
            width: 0,
            height: 0,
            offset: 0,
        }; SPECULAR_LEVELS];
        let mut texels = base.texels.clone();
        levels[0] = Level {
            width: base.width,
            height: base.height,
            offset: 0,
        };
        let source_texel = 4.0 * PI / (base.width as f32 * base.height as f32);
        for (k, level) in levels.iter_mut().enumerate().skip(1) {
            let width = (base.width >> k).min(512 >> k).max(8);
            let height = ((base.height as u64 * width as u64 / base.width as u64) as u32).max(4);
            let roughness = k as f32 / (SPECULAR_LEVELS - 1) as f32;
            let alpha = (roughness * roughness).max(pbr::MIN_ALPHA);
            let offset = texels.len();
            texels.resize(offset + (width * height) as usize, Vec4::ZERO);
            texels[offset..]
                .par_chunks_mut(width as usize)
                .enumerate()
                .for_each(|(y, row)| {
                    for (x, out) in row.iter_mut().enumerate() {
                        let u = (x as f32 + 0.5) / width as f32;
                        let v = (y as f32 + 0.5) / height as f32;
                        *out =
                            prefilter(&chain, direction_of(u, v), alpha, source_texel).extend(0.0);
                    }
                });
            *level = Level {
                width,
                height,
                offset: offset as u32,
            };
        }
        // The harmonics from the first level at most 256 wide, read at a fixed grid of
        // directions (so that a small map still integrates the harmonics accurately).
        let small = chain
            .iter()
            .find(|m| m.width <= 256)
            .unwrap_or(chain.last().expect("non-empty"));
        let (sh, mean) = project_sh(small);
        Self {
            levels,
            texels,
            sh,
            mean,
        }
    }

    /// Level `k`'s radiance in direction `d` (unit), bilinear (wrapping in longitude).
    #[inline]
    pub fn sample(&self, k: usize, d: Vec3) -> Vec3 {
        let level = self.levels[k];
        let (u, v) = coordinates_of(d);
        bilinear(
            &self.texels[level.offset as usize..],
            level.width,
            level.height,
            u,
            v,
        )
    }

    /// Prefiltered radiance reflected around `r` by a surface of perceptual `roughness`.
    #[inline]
    pub fn specular(&self, r: Vec3, roughness: f32) -> Vec3 {
        let at = roughness.clamp(0.0, 1.0) * (SPECULAR_LEVELS - 1) as f32;
        let k = (at as usize).min(SPECULAR_LEVELS - 2);
        let t = at - k as f32;
        let low = self.sample(k, r);
        if t > 0.0 {
            low.lerp(self.sample(k + 1, r), t)
        } else {
            low
        }
    }

    /// The radiance a white Lambert surface with unit normal `n` reflects (irradiance / π),
    /// from the harmonics; clamped at 0 (ringing around a strong sun can dip below).
    #[inline]
    pub fn diffuse(&self, n: Vec3) -> Vec3 {
        let c = &self.sh;
        let (x, y, z) = (n.x, n.y, n.z);
        let e = c[0]
            + c[1] * y
            + c[2] * z
            + c[3] * x
            + c[4] * (x * y)
            + c[5] * (y * z)
            + c[6] * (3.0 * z * z - 1.0)
            + c[7] * (x * z)
            + c[8] * (x * x - y * y);
        e.max(Vec3::ZERO)
    }
}

/// The environment lighting of a frame: the prefiltered map and its intensity.
#[derive(Debug, Clone)]
pub struct EnvironmentLighting {
    /// The map, prefiltered.
    pub map: Arc<PrefilteredEnvironment>,
    /// Multiplier on its radiance.
    pub intensity: f32,
    /// Whether uncovered pixels show it.
    pub background: bool,
}

impl EnvironmentLighting {
    /// The image-based light a metallic-roughness surface reflects: unit normal `n`, unit
    /// view vector `v`, `n_dot_v = |N·V|`, diffuse color `c_diff` and `f0`.
    #[inline]
    pub fn reflect(
        &self,
        n: Vec3,
        v: Vec3,
        n_dot_v: f32,
        roughness: f32,
        c_diff: Vec3,
        f0: Vec3,
    ) -> Vec3 {
        let [a, b] = brdf(n_dot_v, roughness);
        let fr = Vec3::splat(1.0 - roughness).max(f0) - f0;
        let k = 1.0 - n_dot_v;
        let k_s = f0 + fr * (k * k * k * k * k);
        let fss_ess = k_s * a + Vec3::splat(b);
        let ems = 1.0 - (a + b);
        let f_avg = f0 + (Vec3::ONE - f0) / 21.0;
        let fms_ems = fss_ess * f_avg * ems / (Vec3::ONE - f_avg * ems);
        let k_d = c_diff * (Vec3::ONE - fss_ess - fms_ems);
        let r = 2.0 * n.dot(v) * n - v;
        let specular = self.map.specular(r, roughness);
        let diffuse = self.map.diffuse(n);
        (fss_ess * specular + (fms_ems + k_d) * diffuse) * self.intensity
    }

    /// The background radiance in direction `d` (level 0, unfiltered).
    #[inline]
    pub fn background(&self, d: Vec3) -> Vec3 {
        self.map.sample(0, d) * self.intensity
    }
}

/// What the stages that prefilter need: the scene's environment, the worker pool and the
/// last prefiltered map (recomputed only when the [`Environment`]'s map changes).
#[derive(SystemParam)]
pub struct EnvironmentInputs<'w, 's> {
    environment: Option<Res<'w, Environment>>,
    pool: Res<'w, WorkerPool>,
    cache: Local<'s, IblCache>,
}

impl EnvironmentInputs<'_, '_> {
    /// The frame's environment lighting (`None` without an [`Environment`]); an invalid
    /// intensity is an error.
    pub fn lighting(&mut self) -> limner_engine::Result<Option<EnvironmentLighting>> {
        let Some(env) = self.environment.as_deref() else {
            return Ok(None);
        };
        env.validate()?;
        let pool = &*self.pool;
        let map = self.cache.get(&env.map, pool);
        Ok(Some(EnvironmentLighting {
            map,
            intensity: env.intensity,
            background: env.background,
        }))
    }
}

/// The last map prefiltered, held by the allocation it came from.
#[derive(Default)]
pub struct IblCache {
    source: Option<Arc<EnvironmentMap>>,
    prefiltered: Option<Arc<PrefilteredEnvironment>>,
}

impl IblCache {
    /// `map` prefiltered: the cached result when it is the same allocation.
    pub fn get(
        &mut self,
        map: &Arc<EnvironmentMap>,
        pool: &WorkerPool,
    ) -> Arc<PrefilteredEnvironment> {
        if let (Some(source), Some(done)) = (&self.source, &self.prefiltered)
            && Arc::ptr_eq(source, map)
        {
            return done.clone();
        }
        let done = Arc::new(pool.install(|| PrefilteredEnvironment::new(map)));
        self.source = Some(map.clone());
        self.prefiltered = Some(done.clone());
        done
    }
}

/// Bilinear lookup in an equirectangular image at `(u, v)`: texel centers at half-integers,
/// wrapping in `u`, clamped in `v` (`shader.wgsl`'s `env_bilinear` is the same).
#[inline]
fn bilinear(texels: &[Vec4], width: u32, height: u32, u: f32, v: f32) -> Vec3 {
    let x = u * width as f32 - 0.5;
    let y = v * height as f32 - 0.5;
    let (xf, yf) = (x.floor(), y.floor());
    let (fx, fy) = (x - xf, y - yf);
    let w = width as i32;
    let x0 = (xf as i32).rem_euclid(w);
    let x1 = (x0 + 1) % w;
    let y0 = (yf as i32).clamp(0, height as i32 - 1);
    let y1 = (yf as i32 + 1).clamp(0, height as i32 - 1);
    let at = |x: i32, y: i32| texels[(y * w + x) as usize].truncate();
    let top = at(x0, y0).lerp(at(x1, y0), fx);
    let bottom = at(x0, y1).lerp(at(x1, y1), fx);
    top.lerp(bottom, fy)
}

/// An equirectangular RGB image of the mip chain.
struct Image {
    width: u32,
    height: u32,
    texels: Vec<Vec4>,
}

impl Image {
    fn of(map: &EnvironmentMap) -> Self {
        Self {
            width: map.width(),
            height: map.height(),
            texels: map.texels().iter().map(|t| t.extend(0.0)).collect(),
        }
    }

    /// The 2×2 box-filtered half (an odd last row or column averaged with itself).
    fn halved(&self) -> Self {
        let (w, h) = ((self.width / 2).max(1), (self.height / 2).max(1));
        let at = |x: u32, y: u32| {
            let x = x.min(self.width - 1);
            let y = y.min(self.height - 1);
            self.texels[(y * self.width + x) as usize]
        };
        let mut texels = Vec::with_capacity((w * h) as usize);
        for y in 0..h {
            for x in 0..w {
                let (sx, sy) = (x * 2, y * 2);
                texels.push(
                    (at(sx, sy) + at(sx + 1, sy) + at(sx, sy + 1) + at(sx + 1, sy + 1)) * 0.25,
                );
            }
        }
        Self {
            width: w,
            height: h,
            texels,
        }
    }

    fn sample(&self, d: Vec3) -> Vec3 {
        let (u, v) = coordinates_of(d);
        bilinear(&self.texels, self.width, self.height, u, v)
    }
}

/// The `i`-th of `n` points of the Hammersley set in `[0, 1)²`.
#[inline]
pub fn hammersley(i: u32, n: u32) -> (f32, f32) {
    (
        i as f32 / n as f32,
        i.reverse_bits() as f32 * (1.0 / 4_294_967_296.0),
    )
}

/// A GGX-distributed half vector around +Z for the sample point `(ξ₁, ξ₂)`.
#[inline]
fn ggx_half_vector((e1, e2): (f32, f32), alpha: f32) -> Vec3 {
    let a2 = alpha * alpha;
    let cos_t = ((1.0 - e1) / (1.0 + (a2 - 1.0) * e1)).max(0.0).sqrt();
    let sin_t = (1.0 - cos_t * cos_t).max(0.0).sqrt();
    let phi = std::f32::consts::TAU * e2;
    Vec3::new(sin_t * phi.cos(), sin_t * phi.sin(), cos_t)
}

/// One prefiltered texel: around unit direction `n`, GGX of `alpha`.
fn prefilter(chain: &[Image], n: Vec3, alpha: f32, source_texel: f32) -> Vec3 {
    let (t, b) = n.any_orthonormal_pair();
    let max_lod = (chain.len() - 1) as f32;
    let (mut sum, mut weight) = (Vec3::ZERO, 0.0f32);
    for i in 0..SPECULAR_SAMPLES {
        let h = ggx_half_vector(hammersley(i, SPECULAR_SAMPLES), alpha);
        let h = t * h.x + b * h.y + n * h.z;
        let n_dot_h = n.dot(h);
        let l = 2.0 * n_dot_h * h - n;
        let n_dot_l = n.dot(l);
        if n_dot_l <= 0.0 {
            continue;
        }
        // With N = V the sample's density in L is D(N·H) / 4.
        let pdf = pbr::distribution_ggx(n_dot_h.max(0.0), alpha) * 0.25;
        let sample_solid_angle = 1.0 / (SPECULAR_SAMPLES as f32 * pdf.max(1e-8));
        let lod = (0.5 * (sample_solid_angle / source_texel).log2() + 1.0).clamp(0.0, max_lod);
        let low = lod.floor();
        let k = low as usize;
        let mut radiance = chain[k].sample(l);
        if lod > low {
            radiance = radiance.lerp(chain[k + 1].sample(l), lod - low);
        }
        sum += radiance * n_dot_l;
        weight += n_dot_l;
    }
    if weight > 0.0 {
        sum / weight
    } else {
        chain[0].sample(n)
    }
}

/// The grid of directions the harmonics are integrated over (texel centers of an
/// equirectangular image this size, weighted by their solid angle).
const SH_GRID: (usize, usize) = (128, 64);

/// Projects `image` (sampled bilinearly on [`SH_GRID`]) onto the 9 harmonics and convolves
/// with the clamped cosine (see the module docs); also returns the mean radiance. Rows are
/// summed in parallel and combined in order.
fn project_sh(image: &Image) -> ([Vec3; 9], Vec3) {
    let (w, h) = SH_GRID;
    let rows: Vec<([[f64; 3]; 9], f64)> = (0..h)
        .into_par_iter()
        .map(|y| {
            let v = (y as f32 + 0.5) / h as f32;
            let weight = f64::from((v * PI).sin());
            let mut acc = [[0.0f64; 3]; 9];
            for x in 0..w {
                let u = (x as f32 + 0.5) / w as f32;
                let d = direction_of(u, v);
                let radiance = image.sample(d).to_array();
                for (slot, basis) in acc.iter_mut().zip(sh_basis(d)) {
                    for (s, r) in slot.iter_mut().zip(radiance) {
                        *s += f64::from(r * basis) * weight;
                    }
                }
            }
            (acc, weight * w as f64)
        })
        .collect();
    let mut total = [[0.0f64; 3]; 9];
    let mut weights = 0.0f64;
    for (acc, weight) in &rows {
        for (t, a) in total.iter_mut().zip(acc) {
            for (t, a) in t.iter_mut().zip(a) {
                *t += a;
            }
        }
        weights += weight;
    }
    // Weights normalized to the sphere's 4π, so a constant map projects exactly.
    let solid_angle = 4.0 * std::f64::consts::PI / weights;
    // Clamped-cosine convolution over π (Lambert), times each basis' constant.
    let band = [
        1.0,
        2.0 / 3.0,
        2.0 / 3.0,
        2.0 / 3.0,
        0.25,
        0.25,
        0.25,
        0.25,
        0.25,
    ];
    let sh = std::array::from_fn(|k| {
        let scale = solid_angle * band[k] * f64::from(SH_CONSTANTS[k]);
        Vec3::from_array(total[k].map(|t| (t * scale) as f32))
    });
    let mean = Vec3::from_array(total[0].map(|t| {
        (t * solid_angle / (4.0 * std::f64::consts::PI) / f64::from(SH_CONSTANTS[0])) as f32
    }));
    (sh, mean)
}

/// The real harmonics' constants for `1, y, z, x, xy, yz, 3z² − 1, xz, x² − y²`.
const SH_CONSTANTS: [f32; 9] = [
    0.282_094_8,
    0.488_602_5,
    0.488_602_5,
    0.488_602_5,
    1.092_548_4,
    1.092_548_4,
    0.315_391_57,
    1.092_548_4,
    0.546_274_2,
];

/// The 9 real harmonics at unit direction `d`.
#[inline]
fn sh_basis(d: Vec3) -> [f32; 9] {
    let (x, y, z) = (d.x, d.y, d.z);
    let c = SH_CONSTANTS;
    [
        c[0],
        c[1] * y,
        c[2] * z,
        c[3] * x,
        c[4] * x * y,
        c[5] * y * z,
        c[6] * (3.0 * z * z - 1.0),
        c[7] * x * z,
        c[8] * (x * x - y * y),
    ]
}

/// The split-sum BRDF table, row `j` for roughness `j / (LUT_SIZE − 1)`, column `i` for
/// `N·V = i / (LUT_SIZE − 1)` (at least 10⁻⁴), `(A, B)`: `∫ f·N·L dω = F₀·A + B` with
/// Schlick's Fresnel. Computed once, deterministically (Hammersley GGX samples).
pub fn brdf_lut() -> &'static [[f32; 2]] {
    static LUT: OnceLock<Vec<[f32; 2]>> = OnceLock::new();
    LUT.get_or_init(|| {
        let mut lut = Vec::with_capacity(LUT_SIZE * LUT_SIZE);
        for j in 0..LUT_SIZE {
            let roughness = j as f32 / (LUT_SIZE - 1) as f32;
            for i in 0..LUT_SIZE {
                let n_dot_v = (i as f32 / (LUT_SIZE - 1) as f32).max(1e-4);
                lut.push(integrate_brdf(n_dot_v, roughness, LUT_SAMPLES));
            }
        }
        lut
    })
}

/// `(A, B)` at one `N·V` and roughness, from `samples` GGX-importance samples: each adds
/// `4 V N·L (V·H) / (N·H)` (the BRDF without Fresnel over the sample's density), times
/// `1 − F_c` to `A` and `F_c = (1 − V·H)⁵` to `B`.
pub fn integrate_brdf(n_dot_v: f32, roughness: f32, samples: u32) -> [f32; 2] {
    let alpha = (roughness * roughness).max(pbr::MIN_ALPHA);
    let v = Vec3::new((1.0 - n_dot_v * n_dot_v).max(0.0).sqrt(), 0.0, n_dot_v);
    let (mut a, mut b) = (0.0f64, 0.0f64);
    for s in 0..samples {
        let h = ggx_half_vector(hammersley(s, samples), alpha);
        let v_dot_h = v.dot(h);
        let l = 2.0 * v_dot_h * h - v;
        let (n_dot_l, n_dot_h) = (l.z, h.z);
        if n_dot_l <= 0.0 || v_dot_h <= 0.0 || n_dot_h <= 0.0 {
            continue;
        }
        let vis = pbr::visibility_smith_ggx(n_dot_l, n_dot_v, alpha);
        let g = f64::from(4.0 * vis * n_dot_l * v_dot_h / n_dot_h);
        let fc = f64::from((1.0 - v_dot_h).powi(5));
        a += (1.0 - fc) * g;
        b += fc * g;
    }
    let n = f64::from(samples);
    [(a / n) as f32, (b / n) as f32]
}

/// The table's `(A, B)` at `N·V` and roughness, bilinear between its entries (clamped).
#[inline]
pub fn brdf(n_dot_v: f32, roughness: f32) -> [f32; 2] {
    let lut = brdf_lut();
    let last = (LUT_SIZE - 1) as f32;
    let x = n_dot_v.clamp(0.0, 1.0) * last;
    let y = roughness.clamp(0.0, 1.0) * last;
    let (x0, y0) = (
        (x as usize).min(LUT_SIZE - 2),
        (y as usize).min(LUT_SIZE - 2),
    );
    let (fx, fy) = (x - x0 as f32, y - y0 as f32);
    let at = |i: usize, j: usize| glam::Vec2::from_array(lut[j * LUT_SIZE + i]);
    let top = at(x0, y0).lerp(at(x0 + 1, y0), fx);
    let bottom = at(x0, y0 + 1).lerp(at(x0 + 1, y0 + 1), fx);
    top.lerp(bottom, fy).to_array()
}

/// `F₀` of a dielectric, re-exported for the tests' closed forms.
#[cfg(test)]
pub const F0_DIELECTRIC: f32 = pbr::DIELECTRIC_F0;

#[cfg(test)]
mod tests {
    use super::*;

    fn prefiltered(f: impl Fn(Vec3) -> Vec3) -> PrefilteredEnvironment {
        PrefilteredEnvironment::new(&EnvironmentMap::from_fn(64, 32, f).unwrap())
    }

    #[test]
    fn a_constant_map_has_only_the_dc_term_and_prefilters_to_itself() {
        let c = Vec3::new(0.25, 1.0, 3.0);
        let p = prefiltered(|_| c);
        // The DC term exactly (the weights are normalized), the others within the
        // quadrature's error (relative 10⁻⁴).
        assert!((p.sh[0] - c).abs().max_element() < 1e-5, "{}", p.sh[0]);
        for (k, ck) in p.sh.iter().enumerate().skip(1) {
            assert!((*ck / c).abs().max_element() < 1e-4, "c{k} = {ck}");
        }
        assert!((p.mean - c).abs().max_element() < 1e-5);
        for d in [Vec3::X, Vec3::NEG_Y, Vec3::new(0.3, 0.5, -0.8).normalize()] {
            assert!(((p.diffuse(d) - c) / c).abs().max_element() < 3e-4);
            for r in [0.0, 0.3, 0.5, 1.0] {
                assert!((p.specular(d, r) - c).abs().max_element() < 1e-5);
            }
        }
    }

    #[test]
    fn harmonics_apply_the_cosine_convolution_constants() {
        // L = 1 + z: band 1 scaled by Â₁/π = 2/3, so E/π = 1 + (2/3) n_z.
        let p = prefiltered(|d| Vec3::splat(1.0 + d.z));
        for (n, want) in [
            (Vec3::Z, 5.0 / 3.0),
            (Vec3::NEG_Z, 1.0 / 3.0),
            (Vec3::X, 1.0),
        ] {
            let got = p.diffuse(n).x;
            assert!((got - want).abs() < 2e-3, "{n}: {got} vs {want}");
        }
        // L = y²: E/π = 1/3 + (3 n_y² − 1)/12 (band 2 by Â₂/π = 1/4); at +Y the exact
        // hemisphere integral (1/π)∫ cos³θ dω = 1/2.
        let p = prefiltered(|d| Vec3::splat(d.y * d.y));
        for (n, want) in [(Vec3::Y, 0.5), (Vec3::X, 1.0 / 3.0 - 1.0 / 12.0)] {
            let got = p.diffuse(n).x;
            assert!((got - want).abs() < 2e-3, "{n}: {got} vs {want}");
        }
    }

    #[test]
    fn roughness_zero_is_the_map_itself() {
        let map =
            EnvironmentMap::from_fn(32, 16, |d| Vec3::new(d.x.abs(), d.y.max(0.0), 0.2)).unwrap();
        let p = PrefilteredEnvironment::new(&map);
        assert_eq!(p.levels[0].width, 32);
        for (a, b) in map.texels().iter().zip(&p.texels) {
            assert_eq!(a.extend(0.0), *b);
        }
        // Rougher levels are smoother: a bright spot spreads and dims.
        let spot = |d: Vec3| Vec3::splat(if d.y > 0.97 { 50.0 } else { 0.0 });
        let p = prefiltered(spot);
        let peak: Vec<f32> = (0..SPECULAR_LEVELS)
            .map(|k| p.sample(k, Vec3::Y).x)
            .collect();
        assert!(peak.windows(2).all(|w| w[1] < w[0]), "{peak:?}");
        let side = p.sample(4, Vec3::new(0.6, 0.8, 0.0)).x;
        assert!(side > 0.0 && side < peak[4]);
    }

    #[test]
    fn prefiltering_does_not_depend_on_the_thread_count() {
        let f = |d: Vec3| Vec3::new((d.x * 9.0).sin().abs(), d.y.max(0.0) * 5.0, 0.1);
        let map = EnvironmentMap::from_fn(64, 32, f).unwrap();
        let one = rayon::ThreadPoolBuilder::new()
            .num_threads(1)
            .build()
            .unwrap();
        let three = rayon::ThreadPoolBuilder::new()
            .num_threads(3)
            .build()
            .unwrap();
        let a = one.install(|| PrefilteredEnvironment::new(&map));
        let b = three.install(|| PrefilteredEnvironment::new(&map));
        assert_eq!(a, b);
    }

    /// `(A, B)` by a Riemann sum over the hemisphere in `f64` (an independent check of the
    /// importance-sampled table).
    fn brdf_by_quadrature(n_dot_v: f64, roughness: f64) -> [f64; 2] {
        let alpha = (roughness * roughness).max(1e-3);
        let a2 = alpha * alpha;
        let v = [(1.0 - n_dot_v * n_dot_v).sqrt(), 0.0, n_dot_v];
        let (steps_t, steps_p) = (600, 600);
        let (mut a, mut b) = (0.0, 0.0);
        for i in 0..steps_t {
            let theta = (i as f64 + 0.5) / steps_t as f64 * std::f64::consts::FRAC_PI_2;
            for j in 0..steps_p {
                let phi = (j as f64 + 0.5) / steps_p as f64 * std::f64::consts::TAU;
                let l = [
                    theta.sin() * phi.cos(),
                    theta.sin() * phi.sin(),
                    theta.cos(),
                ];
                let h = [l[0] + v[0], l[1] + v[1], l[2] + v[2]];
                let len = (h[0] * h[0] + h[1] * h[1] + h[2] * h[2]).sqrt();
                let h = h.map(|c| c / len);
                let n_dot_h = h[2];
                let v_dot_h = v[0] * h[0] + v[1] * h[1] + v[2] * h[2];
                let n_dot_l = l[2];
                let dd = n_dot_h * n_dot_h * (a2 - 1.0) + 1.0;
                let d = a2 / (std::f64::consts::PI * dd * dd);
                let gv = n_dot_l * (n_dot_v * n_dot_v * (1.0 - a2) + a2).sqrt();
                let gl = n_dot_v * (n_dot_l * n_dot_l * (1.0 - a2) + a2).sqrt();
                let vis = 0.5 / (gv + gl);
                let fc = (1.0 - v_dot_h).powi(5);
                let dw = theta.sin()
                    * (std::f64::consts::FRAC_PI_2 / steps_t as f64)
                    * (std::f64::consts::TAU / steps_p as f64);
                let f = d * vis * n_dot_l * dw;
                a += (1.0 - fc) * f;
                b += fc * f;
            }
        }
        [a, b]
    }

    #[test]
    fn brdf_table_matches_quadrature_and_its_limits() {
        for (n_dot_v, roughness) in [(0.5, 0.5), (0.9, 0.3), (0.2, 0.8), (1.0, 1.0), (0.7, 0.6)] {
            let [a, b] = integrate_brdf(n_dot_v, roughness, LUT_SAMPLES);
            let [qa, qb] = brdf_by_quadrature(f64::from(n_dot_v), f64::from(roughness));
            assert!(
                (f64::from(a) - qa).abs() < 0.01 && (f64::from(b) - qb).abs() < 0.005,
                "N·V {n_dot_v}, roughness {roughness}: ({a}, {b}) vs ({qa}, {qb})"
            );
        }
        // Smooth: a mirror reflects everything, F₀ head-on.
        let [a, b] = brdf(1.0, 0.0);
        assert!((a - 1.0).abs() < 1e-3 && b.abs() < 1e-3, "({a}, {b})");
        for n_dot_v in [0.3, 0.6, 0.95] {
            let [a, b] = brdf(n_dot_v, 0.0);
            assert!((a + b - 1.0).abs() < 2e-3, "N·V {n_dot_v}: {a} + {b}");
        }
        // Energy is lost, never gained; rough grazing reflection loses most.
        assert!(
            brdf_lut()
                .iter()
                .all(|&[a, b]| a >= 0.0 && b >= 0.0 && a + b <= 1.0 + 1e-3)
        );
        let total = |r: f32| brdf(0.5, r)[0] + brdf(0.5, r)[1];
        assert!(total(1.0) < total(0.5) && total(0.5) < total(0.0));
    }

    #[test]
    fn a_white_non_metal_in_a_uniform_environment_reflects_its_radiance() {
        let env = EnvironmentLighting {
            map: Arc::new(prefiltered(|_| Vec3::splat(0.8))),
            intensity: 1.5,
            background: false,
        };
        for roughness in [0.0, 0.2, 0.5, 0.8, 1.0] {
            for n_dot_v in [0.05f32, 0.4, 1.0] {
                let v = Vec3::new((1.0 - n_dot_v * n_dot_v).sqrt(), 0.0, n_dot_v);
                let got = env.reflect(
                    Vec3::Z,
                    v,
                    n_dot_v,
                    roughness,
                    Vec3::ONE,
                    Vec3::splat(F0_DIELECTRIC),
                );
                assert!((got - Vec3::splat(1.2)).abs().max_element() < 1e-4, "{got}");
            }
        }
    }
}
