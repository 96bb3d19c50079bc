//! RGB ↔ HSV (the book's 9.5.1): every 8-bit RGB color round-trips within 1/255, and known
//! conversions hold.

use limner::engine::{hsv_to_rgb, rgb_to_hsv};
use limner::prelude::*;

#[test]
fn every_8_bit_color_round_trips_within_one_step() {
    let step = 1.0 / 255.0;
    let mut worst = 0.0f32;
    for r in 0..=255u32 {
        for g in 0..=255u32 {
            for b in 0..=255u32 {
                let rgb = Vec3::new(r as f32, g as f32, b as f32) * step;
                let hsv = rgb_to_hsv(rgb);
                assert!(
                    (0.0..360.0).contains(&hsv.x)
                        && (0.0..=1.0).contains(&hsv.y)
                        && (0.0..=1.0).contains(&hsv.z),
                    "({r}, {g}, {b}) -> {hsv}"
                );
                let back = hsv_to_rgb(hsv);
                let error = (back - rgb).abs().max_element();
                worst = worst.max(error);
                // Checked once per color without formatting (a message per color would
                // dominate the loop).
                if error > step {
                    panic!("({r}, {g}, {b}) -> {hsv} -> {back}: off by {error}");
                }
            }
        }
    }
    // In practice far inside the bound: a few units of f32 rounding.
    assert!(worst < 1e-5, "worst round-trip error {worst}");
}

#[test]
fn known_conversions() {
    let close = |a: Vec3, b: Vec3| (a - b).abs().max_element() < 1e-5;
    let cases = [
        // (r, g, b) → (h°, s, v)
        (Vec3::new(1.0, 0.0, 0.0), Vec3::new(0.0, 1.0, 1.0)),
        (Vec3::new(1.0, 0.5, 0.0), Vec3::new(30.0, 1.0, 1.0)),
        (Vec3::new(0.0, 0.5, 0.0), Vec3::new(120.0, 1.0, 0.5)),
        (Vec3::new(0.5, 1.0, 1.0), Vec3::new(180.0, 0.5, 1.0)),
        (Vec3::new(0.25, 0.25, 0.5), Vec3::new(240.0, 0.5, 0.5)),
        (
            Vec3::new(0.75, 0.25, 0.75),
            Vec3::new(300.0, 2.0 / 3.0, 0.75),
        ),
        (Vec3::new(0.6, 0.2, 0.4), Vec3::new(330.0, 2.0 / 3.0, 0.6)),
        (Vec3::splat(0.3), Vec3::new(0.0, 0.0, 0.3)),
        (Vec3::ONE, Vec3::new(0.0, 0.0, 1.0)),
        (Vec3::ZERO, Vec3::ZERO),
    ];
    for (rgb, hsv) in cases {
        assert!(close(rgb_to_hsv(rgb), hsv), "{rgb} -> {}", rgb_to_hsv(rgb));
        assert!(close(hsv_to_rgb(hsv), rgb), "{hsv} -> {}", hsv_to_rgb(hsv));
    }
    // Hue is an angle: whole turns change nothing.
    for h in [0.0f32, 45.0, 200.0] {
        let c = Vec3::new(h, 0.7, 0.8);
        assert!(close(
            hsv_to_rgb(c),
            hsv_to_rgb(c + Vec3::new(720.0, 0.0, 0.0))
        ));
        assert!(close(
            hsv_to_rgb(c),
            hsv_to_rgb(c - Vec3::new(360.0, 0.0, 0.0))
        ));
    }
    // HDR values keep hue and saturation; value is the largest channel.
    let hdr = rgb_to_hsv(Vec3::new(4.0, 2.0, 0.0));
    assert!(close(hdr, Vec3::new(30.0, 1.0, 4.0)), "{hdr}");
}
