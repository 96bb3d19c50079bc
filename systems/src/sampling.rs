//! Texture sampling shared by the stages that read textures (Rasterization's alpha test,
//! Shading's material inputs, Texturing): wrap modes, nearest and bilinear filters, sRGB
//! decode, and with a pixel footprint ([`sample_footprint`]) Vulkan's level-of-detail
//! rules: mip level selection, trilinear blending, anisotropic taps.

use glam::{Vec2, Vec4};
use limner_engine::{ColorSpace, FilterMode, MipLevel, MipmapMode, Sampler, Texture, WrapMode};

/// sRGB byte to linear value, for all 256 bytes (the sRGB transfer function, IEC 61966-2-1;
/// the mip chain builder decodes with the same table).
pub use limner_engine::mipmap::SRGB_TO_LINEAR;

/// Maps texel coordinate `i` into `0..size` by the wrap mode.
#[inline]
pub fn wrap(i: i64, size: u32, mode: WrapMode) -> u32 {
    let n = i64::from(size);
    let w = match mode {
        WrapMode::Repeat => i.rem_euclid(n),
        WrapMode::ClampToEdge => i.clamp(0, n - 1),
        WrapMode::MirroredRepeat => {
            let m = i.rem_euclid(2 * n);
            if m >= n { 2 * n - 1 - m } else { m }
        }
    };
    w as u32
}

/// One level of a texture as the filters read it.
#[derive(Clone, Copy)]
struct Level<'a> {
    width: u32,
    height: u32,
    texels: &'a [[u8; 4]],
}

impl<'a> Level<'a> {
    #[inline]
    fn base(texture: &'a Texture) -> Self {
        Self {
            width: texture.width(),
            height: texture.height(),
            texels: texture.texels(),
        }
    }

    #[inline]
    fn mip(level: &'a MipLevel) -> Self {
        Self {
            width: level.width(),
            height: level.height(),
            texels: level.texels(),
        }
    }

    /// A texel as linear RGBA.
    #[inline]
    fn fetch(&self, space: ColorSpace, x: u32, y: u32) -> Vec4 {
        let t = self.texels[y as usize * self.width as usize + x as usize];
        let a = f32::from(t[3]) / 255.0;
        match space {
            ColorSpace::Srgb => {
                let lut = &*SRGB_TO_LINEAR;
                Vec4::new(
                    lut[t[0] as usize],
                    lut[t[1] as usize],
                    lut[t[2] as usize],
                    a,
                )
            }
            ColorSpace::Linear => Vec4::new(
                f32::from(t[0]) / 255.0,
                f32::from(t[1]) / 255.0,
                f32::from(t[2]) / 255.0,
                a,
            ),
        }
    }

    /// The level filtered at `uv`: linear RGBA and the texel reads made.
    #[inline]
    fn filter(&self, space: ColorSpace, s: &Sampler, filter: FilterMode, uv: Vec2) -> (Vec4, u64) {
        let (w, h) = (self.width, self.height);
        // Texel coordinates kept where the integer steps below cannot overflow (a file's uvs
        // may be huge or not finite: found by the glTF fuzzer).
        let bounded = |v: f64| {
            if v.is_finite() {
                v.clamp(-1e15, 1e15)
            } else {
                0.0
            }
        };
        let x = bounded(f64::from(uv.x) * f64::from(w));
        let y = bounded(f64::from(uv.y) * f64::from(h));
        match filter {
            FilterMode::Nearest => {
                let tx = wrap(x.floor() as i64, w, s.wrap_u);
                let ty = wrap(y.floor() as i64, h, s.wrap_v);
                (self.fetch(space, tx, ty), 1)
            }
            FilterMode::Linear => {
                // Texel centers sit at half-integers: blend the four around the sample point.
                let (fx, fy) = (x - 0.5, y - 0.5);
                let (x0, y0) = (fx.floor(), fy.floor());
                let (ax, ay) = ((fx - x0) as f32, (fy - y0) as f32);
                let (x0, y0) = (x0 as i64, y0 as i64);
                let (xa, xb) = (wrap(x0, w, s.wrap_u), wrap(x0 + 1, w, s.wrap_u));
                let (ya, yb) = (wrap(y0, h, s.wrap_v), wrap(y0 + 1, h, s.wrap_v));
                let top = self
                    .fetch(space, xa, ya)
                    .lerp(self.fetch(space, xb, ya), ax);
                let bottom = self
                    .fetch(space, xa, yb)
                    .lerp(self.fetch(space, xb, yb), ax);
                (top.lerp(bottom, ay), 4)
            }
        }
    }
}

/// Samples `texture` at `uv` with its sampler's magnification filter on level 0; returns
/// linear RGBA and the texel reads made. What [`sample_footprint`] does where no level of
/// detail matters.
#[inline]
pub fn sample(texture: &Texture, uv: Vec2) -> (Vec4, u64) {
    let s = &texture.sampler;
    Level::base(texture).filter(texture.color_space, s, s.filter, uv)
}

/// Vulkan's level of detail of a pixel footprint: `(λ, taps)` for a texture of `size`
/// texels whose coordinates change by `dx` and `dy` per pixel step in x and y. Isotropic:
/// `λ = log₂ ρ_max` with `ρ = |(du·width, dv·height)|` per axis, one tap. With anisotropy
/// up to `max_anisotropy`: `η = min(ρ_max/ρ_min, max_anisotropy)`, `⌈η⌉` taps along the
/// major axis, `λ = log₂(ρ_max/η)` (the spec's approximation).
#[inline]
pub fn level_of_detail(size: Vec2, dx: Vec2, dy: Vec2, max_anisotropy: u8) -> (f32, u32) {
    let (rx, ry) = ((dx * size).length(), (dy * size).length());
    let (max, min) = (rx.max(ry), rx.min(ry));
    if max_anisotropy > 1 && max > 0.0 {
        let cap = f32::from(max_anisotropy);
        let eta = if min > 0.0 { (max / min).min(cap) } else { cap };
        ((max / eta).log2(), eta.ceil() as u32)
    } else {
        (max.log2(), 1)
    }
}

/// Samples `texture` over a pixel footprint (Vulkan's rules): the level of detail from the
/// coordinate derivatives `dx`, `dy` ([`level_of_detail`]); `λ ≤ 0` (or no footprint)
/// magnifies (level 0, the magnification filter); else the minification filter on the
/// level(s) the sampler's mipmap mode picks from `mips` (the levels below the base; empty:
/// level 0 only): nearest `⌈d + ½⌉ − 1`, linear the two around `d = min(λ, levels)`,
/// blended by its fraction. With anisotropy, the `N` taps sit at `uv + (i/(N+1) − ½)·d_major`,
/// `i = 1..N`, and are averaged. Returns linear RGBA and the texel reads made.
#[inline]
pub fn sample_footprint(
    texture: &Texture,
    mips: &[MipLevel],
    max_anisotropy: u8,
    uv: Vec2,
    dx: Vec2,
    dy: Vec2,
) -> (Vec4, u64) {
    let s = &texture.sampler;
    let space = texture.color_space;
    let base = Level::base(texture);
    let size = Vec2::new(base.width as f32, base.height as f32);
    let (lambda, taps) = level_of_detail(size, dx, dy, max_anisotropy);
    // NaN (a zero footprint) magnifies too.
    if lambda.is_nan() || lambda <= 0.0 {
        return base.filter(space, s, s.filter, uv);
    }
    let filter = s.min();
    let mips = if s.mipmap == MipmapMode::None {
        &[]
    } else {
        mips
    };
    let d = lambda.min(mips.len() as f32);
    let level = |k: usize| {
        if k == 0 {
            base
        } else {
            Level::mip(&mips[k - 1])
        }
    };
    let one = |uv: Vec2| -> (Vec4, u64) {
        match s.mipmap {
            _ if mips.is_empty() => base.filter(space, s, filter, uv),
            MipmapMode::None => base.filter(space, s, filter, uv),
            MipmapMode::Nearest => {
                let k = ((d + 0.5).ceil() - 1.0) as usize;
                level(k).filter(space, s, filter, uv)
            }
            MipmapMode::Linear => {
                let k = d.floor();
                let delta = d - k;
                let k = k as usize;
                let (hi, reads) = level(k).filter(space, s, filter, uv);
                if delta == 0.0 {
                    return (hi, reads);
                }
                let (lo, more) = level((k + 1).min(mips.len())).filter(space, s, filter, uv);
                (hi * (1.0 - delta) + lo * delta, reads + more)
            }
        }
    };
    if taps <= 1 {
        return one(uv);
    }
    let (rx, ry) = ((dx * size).length(), (dy * size).length());
    let major = if rx >= ry { dx } else { dy };
    let (mut sum, mut reads) = (Vec4::ZERO, 0);
    for i in 1..=taps {
        let t = i as f32 / (taps + 1) as f32 - 0.5;
        let (c, r) = one(uv + major * t);
        sum += c;
        reads += r;
    }
    (sum / taps as f32, reads)
}
