//! Texture sampling shared by the stages that read textures (Rasterization's alpha test,
//! Shading's material inputs, Texturing): wrap modes, nearest and bilinear filters, sRGB decode.

use glam::{Vec2, Vec4};
use limner_engine::{ColorSpace, FilterMode, Texture, WrapMode};
use std::sync::LazyLock;

/// sRGB byte to linear value, for all 256 bytes (the sRGB transfer function, IEC 61966-2-1).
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

/// A texel as linear RGBA.
#[inline]
fn fetch(texture: &Texture, x: u32, y: u32) -> Vec4 {
    let t = texture.texel(x, y);
    let a = f32::from(t[3]) / 255.0;
    match texture.color_space {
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

/// Samples `texture` at `uv` with its sampler; returns linear RGBA and the texel reads made.
#[inline]
pub fn sample(texture: &Texture, uv: Vec2) -> (Vec4, u64) {
    let s = texture.sampler;
    let (w, h) = (texture.width(), texture.height());
    let x = f64::from(uv.x) * f64::from(w);
    let y = f64::from(uv.y) * f64::from(h);
    match s.filter {
        FilterMode::Nearest => {
            let tx = wrap(x.floor() as i64, w, s.wrap_u);
            let ty = wrap(y.floor() as i64, h, s.wrap_v);
            (fetch(texture, tx, ty), 1)
        }
        FilterMode::Linear => {
            // Texel centers sit at half-integers: blend the four around the sample point.
            let (fx, fy) = (x - 0.5, y - 0.5);
            let (x0, y0) = (fx.floor(), fy.floor());
            let (ax, ay) = ((fx - x0) as f32, (fy - y0) as f32);
            let (x0, y0) = (x0 as i64, y0 as i64);
            let (xa, xb) = (wrap(x0, w, s.wrap_u), wrap(x0 + 1, w, s.wrap_u));
            let (ya, yb) = (wrap(y0, h, s.wrap_v), wrap(y0 + 1, h, s.wrap_v));
            let top = fetch(texture, xa, ya).lerp(fetch(texture, xb, ya), ax);
            let bottom = fetch(texture, xa, yb).lerp(fetch(texture, xb, yb), ax);
            (top.lerp(bottom, ay), 4)
        }
    }
}
