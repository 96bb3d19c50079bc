//! Helpers shared by the integration tests. Expected values in the tests are derived
//! independently of the pipeline code (formulas written out here, not calls into limner).
#![allow(dead_code)]

use limner::prelude::*;

#[cfg(feature = "gpu")]
pub mod gpu;

/// The sRGB transfer function (IEC 61966-2-1), written out independently of limner's Output.
pub fn srgb_encode(linear: f32) -> u8 {
    let c = f64::from(linear.clamp(0.0, 1.0));
    let s = if c <= 0.0031308 {
        12.92 * c
    } else {
        1.055 * c.powf(1.0 / 2.4) - 0.055
    };
    (s * 255.0).round() as u8
}

/// Inverse of [`srgb_encode`] for a byte.
pub fn srgb_decode(byte: u8) -> f32 {
    let c = f64::from(byte) / 255.0;
    (if c <= 0.04045 {
        c / 12.92
    } else {
        ((c + 0.055) / 1.055).powf(2.4)
    }) as f32
}

/// A camera high above the origin looking straight down, with −Z up on screen, showing
/// `height` world units vertically.
pub fn top_down_ortho(app: &mut App, height: f32) -> Entity {
    app.spawn((
        Camera::orthographic(height, 0.1, 100.0).unwrap(),
        Transform::from_xyz(0.0, 10.0, 0.0).looking_at(Vec3::ZERO, Vec3::NEG_Z),
    ))
}

/// An unlit material of an sRGB-ish linear color.
pub fn unlit(app: &mut App, r: f32, g: f32, b: f32) -> Handle<Material> {
    app.add_material(Material::unlit(Vec4::new(r, g, b, 1.0)))
}

/// Asserts two bytes differ by at most `tol`.
pub fn assert_close_u8(actual: u8, expected: u8, tol: u8, what: &str) {
    assert!(
        actual.abs_diff(expected) <= tol,
        "{what}: got {actual}, expected {expected} ± {tol}"
    );
}
