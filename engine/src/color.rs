//! Color helpers: RGB ↔ HSV (the book's 9.5.1 hexcone model, Smith 1978).
//!
//! HSV describes a color by its hue `h` (the angle around the gray axis, in degrees,
//! `[0, 360)`: 0 red, 120 green, 240 blue), saturation `s` (`[0, 1]`, 0 for grays) and value
//! `v` (the largest channel). The conversions work on any color space's components; limner
//! passes them linear values, but they are as often used on sRGB-encoded ones (color
//! pickers). Neither clamps: components outside `[0, 1]` (HDR values) keep their meaning
//! as long as they are not negative.

use glam::Vec3;

/// RGB to HSV: `(h, s, v)` with `h` in degrees in `[0, 360)`, `s` and `v` in `[0, 1]` for
/// RGB in `[0, 1]`. Grays (all channels equal) have `h = 0` and `s = 0`; black has `s = 0`.
pub fn rgb_to_hsv(rgb: Vec3) -> Vec3 {
    let (r, g, b) = (rgb.x, rgb.y, rgb.z);
    let max = r.max(g).max(b);
    let min = r.min(g).min(b);
    let chroma = max - min;
    let s = if max > 0.0 { chroma / max } else { 0.0 };
    if chroma <= 0.0 {
        return Vec3::new(0.0, s, max);
    }
    // Which sector of the hexcone: the channel that is largest, and how far the other two
    // are apart, in sixths of the circle.
    let sector = if max == r {
        (g - b) / chroma
    } else if max == g {
        2.0 + (b - r) / chroma
    } else {
        4.0 + (r - g) / chroma
    };
    let mut h = sector * 60.0;
    if h < 0.0 {
        h += 360.0;
    }
    // A tiny negative sector can round up to exactly 360.
    if h >= 360.0 {
        h -= 360.0;
    }
    Vec3::new(h, s, max)
}

/// HSV to RGB, the inverse of [`rgb_to_hsv`]: `h` in degrees (any value: it wraps around
/// the circle), `s` in `[0, 1]` (clamped), `v` the largest channel of the result.
pub fn hsv_to_rgb(hsv: Vec3) -> Vec3 {
    let (h, s, v) = (hsv.x, hsv.y.clamp(0.0, 1.0), hsv.z);
    let h = h.rem_euclid(360.0) / 60.0;
    let sector = (h.floor() as i32).clamp(0, 5);
    let f = h - sector as f32;
    let p = v * (1.0 - s);
    let q = v * (1.0 - s * f);
    let t = v * (1.0 - s * (1.0 - f));
    match sector {
        0 => Vec3::new(v, t, p),
        1 => Vec3::new(q, v, p),
        2 => Vec3::new(p, v, t),
        3 => Vec3::new(p, q, v),
        4 => Vec3::new(t, p, v),
        _ => Vec3::new(v, p, q),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn primaries_and_grays() {
        let cases = [
            (Vec3::new(1.0, 0.0, 0.0), Vec3::new(0.0, 1.0, 1.0)),
            (Vec3::new(0.0, 1.0, 0.0), Vec3::new(120.0, 1.0, 1.0)),
            (Vec3::new(0.0, 0.0, 1.0), Vec3::new(240.0, 1.0, 1.0)),
            (Vec3::new(1.0, 1.0, 0.0), Vec3::new(60.0, 1.0, 1.0)),
            (Vec3::new(0.0, 1.0, 1.0), Vec3::new(180.0, 1.0, 1.0)),
            (Vec3::new(1.0, 0.0, 1.0), Vec3::new(300.0, 1.0, 1.0)),
            (Vec3::new(0.5, 0.5, 0.5), Vec3::new(0.0, 0.0, 0.5)),
            (Vec3::ZERO, Vec3::ZERO),
        ];
        for (rgb, hsv) in cases {
            assert_eq!(rgb_to_hsv(rgb), hsv, "{rgb}");
            assert_eq!(hsv_to_rgb(hsv), rgb, "{hsv}");
        }
        // Hue wraps around.
        assert_eq!(hsv_to_rgb(Vec3::new(360.0 + 120.0, 1.0, 1.0)), Vec3::Y);
        assert_eq!(hsv_to_rgb(Vec3::new(-120.0, 1.0, 1.0)), Vec3::Z);
    }
}
