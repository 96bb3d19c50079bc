//! Output's exposure and tone curves: each curve against its published formula, written out
//! here in `f64` from the published constants; exposure steps; and rendered frames of unlit
//! surfaces of known HDR radiance on both backends (byte = sRGB(curve(radiance · 2^EV))).

mod common;

use common::*;
use limner::prelude::*;

/// Reinhard's simple operator, per channel.
fn reinhard(x: f64) -> f64 {
    x / (1.0 + x)
}

/// Narkowicz's ACES fit (2016): a = 2.51, b = 0.03, c = 2.43, d = 0.59, e = 0.14, saturated.
fn aces(x: f64) -> f64 {
    ((x * (2.51 * x + 0.03)) / (x * (2.43 * x + 0.59) + 0.14)).clamp(0.0, 1.0)
}

/// Khronos PBR Neutral, from the specification's equations (F90, Ks, Kd; f, p, pₙ, g).
fn neutral(c: [f64; 3]) -> [f64; 3] {
    let f90 = 0.04;
    let ks = 0.8 - f90;
    let kd = 0.15;
    let x = c[0].min(c[1]).min(c[2]);
    let f = if x <= 2.0 * f90 {
        x - x * x / (4.0 * f90)
    } else {
        f90
    };
    let p = (c[0] - f).max(c[1] - f).max(c[2] - f);
    if p <= ks {
        return c.map(|v| v - f);
    }
    let pn = 1.0 - (1.0 - ks) * (1.0 - ks) / (p + 1.0 - 2.0 * ks);
    let g = 1.0 / (kd * (p - pn) + 1.0);
    c.map(|v| (v - f) * pn / p * g + pn * (1.0 - g))
}

/// The reference of `op` on one color.
fn reference(op: ToneMapper, c: [f64; 3]) -> [f64; 3] {
    let c = c.map(|v| v.max(0.0));
    match op {
        ToneMapper::None => c.map(|v| v.min(1.0)),
        ToneMapper::Reinhard => c.map(reinhard),
        ToneMapper::Aces => c.map(aces),
        ToneMapper::Neutral => neutral(c),
    }
}

fn limner_curve(op: ToneMapper, c: [f64; 3]) -> [f64; 3] {
    let v = op.map(Vec3::new(c[0] as f32, c[1] as f32, c[2] as f32));
    v.to_array().map(f64::from)
}

/// Sample colors: grays over six decades, saturated and mixed colors, dark and bright.
fn samples() -> Vec<[f64; 3]> {
    let mut out = Vec::new();
    for k in -40..=40 {
        let v = 10f64.powf(k as f64 / 10.0) * 0.5;
        out.push([v, v, v]);
        out.push([v, 0.3 * v, 0.05 * v]);
        out.push([0.02 * v, v, 0.6 * v]);
    }
    out.extend([
        [0.0; 3],
        [0.5, 0.3, 0.2],
        [0.08, 0.8, 0.5],
        [10.0, 1.0, 1.0],
        [0.01, 0.02, 0.03],
        [-1.0, 0.5, 2.0],
    ]);
    out
}

#[test]
fn curves_match_their_published_formulas() {
    for op in ToneMapper::ALL {
        for c in samples() {
            let expected = reference(op, c);
            let got = limner_curve(op, c);
            for (g, e) in got.iter().zip(expected) {
                // f32 against f64: a few units of the last place of values up to 1.
                assert!(
                    (g - e).abs() <= 2e-6 * e.max(1.0),
                    "{op} of {c:?}: {got:?} vs {expected:?}"
                );
            }
        }
    }
}

#[test]
fn known_values_of_the_curves() {
    let gray = |op: ToneMapper, v: f32| op.map(Vec3::splat(v)).x;
    assert_eq!(gray(ToneMapper::None, 0.25), 0.25);
    assert_eq!(gray(ToneMapper::None, 3.0), 1.0);
    assert_eq!(gray(ToneMapper::Reinhard, 1.0), 0.5);
    assert_eq!(gray(ToneMapper::Reinhard, 3.0), 0.75);
    // ACES fit at 1: (2.51 + 0.03) / (2.43 + 0.59 + 0.14) = 2.54 / 3.16 (about 0.8, the
    // pre-exposure Narkowicz describes); 0 stays 0 and very bright values saturate at 1.
    assert!((gray(ToneMapper::Aces, 1.0) - 2.54 / 3.16).abs() < 1e-6);
    assert_eq!(gray(ToneMapper::Aces, 0.0), 0.0);
    assert_eq!(gray(ToneMapper::Aces, 1e4), 1.0);
    // PBR Neutral: base colors with every channel in [0.08, 0.8] come out as c − 0.04
    // (the spec's first note).
    let base = ToneMapper::Neutral.map(Vec3::new(0.5, 0.3, 0.2));
    assert!(
        (base - Vec3::new(0.46, 0.26, 0.16)).abs().max_element() < 1e-6,
        "{base}"
    );
    // Negative and NaN components count as 0 everywhere.
    for op in ToneMapper::ALL {
        assert_eq!(op.map(Vec3::new(-2.0, f32::NAN, 0.0)), Vec3::ZERO, "{op}");
    }
}

#[test]
fn pbr_neutral_compresses_peaks_and_desaturates_without_hue_shifts() {
    let ks = 0.8 - 0.04;
    // Below the start of compression the peak is only offset.
    let below = ToneMapper::Neutral.map(Vec3::new(0.79, 0.2, 0.1));
    assert!((below.x - 0.75).abs() < 1e-6, "{below}");
    let mut last_peak = 0.0;
    for k in 0..60 {
        let peak_in = 0.85 + k as f32 * 0.5;
        let c = Vec3::new(peak_in, 0.4 * peak_in, 0.1 * peak_in);
        let out = ToneMapper::Neutral.map(c);
        let peak = out.max_element();
        // Compressed: rising, above the start, below 1.
        assert!(peak > last_peak && peak >= ks && peak < 1.0, "{c} -> {out}");
        last_peak = peak;
        // No hue shift: the output is in the plane of the offset input and white, i.e.
        // out − w·1 is parallel to c − offset for some w; equivalently the channel
        // differences keep their ratio.
        let offset = 0.04;
        let ratio_in = (c.x - c.y) / (c.y - c.z);
        let ratio_out = (out.x - out.y) / (out.y - out.z);
        assert!((ratio_in - ratio_out).abs() < 1e-3, "{c} -> {out}");
        // Desaturated: the smallest channel rises towards the peak faster than it would
        // by scaling alone.
        let scaled = (c.z - offset) * peak / (c.x - offset);
        assert!(out.z >= scaled - 1e-6, "{c} -> {out}");
        if k > 5 {
            assert!(out.z > scaled + 1e-3, "{c} -> {out}");
        }
    }
}

#[test]
fn each_ev_doubles_the_linear_color() {
    let c = Vec3::new(0.01, 0.1, 0.4);
    for op in ToneMapper::ALL {
        for ev in [-3.0f32, -1.0, 0.0, 1.0, 2.5] {
            let t = ToneMapping::new(op, ev).unwrap();
            assert_eq!(t.scale(), 2f32.powf(ev), "{ev}");
            assert_eq!(t.apply(c), op.map(c * 2f32.powf(ev)), "{op} at {ev} EV");
        }
        // One EV more is the same curve of twice the color.
        let plus_one = ToneMapping::new(op, 1.0).unwrap().apply(c);
        assert_eq!(plus_one, ToneMapping::new(op, 0.0).unwrap().apply(2.0 * c));
    }
    // Without a curve, +1 EV is exactly twice the clamped value.
    let t = ToneMapping::new(ToneMapper::None, 1.0).unwrap();
    assert_eq!(t.apply(Vec3::new(0.1, 0.2, 0.7)), Vec3::new(0.2, 0.4, 1.0));
}

/// HDR radiances of the test surfaces (exact in half floats, the GPU's HDR target).
const RADIANCE: Vec3 = Vec3::new(2.0, 0.375, 6.5);
const CLEAR: Vec4 = Vec4::new(0.25, 1.5, 0.0625, 1.0);

/// An unlit square of [`RADIANCE`] filling the middle of an 8×8 frame over [`CLEAR`].
fn hdr_scene(app: &mut App) {
    app.spawn((
        Camera::orthographic(2.0, 0.1, 100.0)
            .unwrap()
            .with_clear_color(CLEAR),
        Transform::from_xyz(0.0, 10.0, 0.0).looking_at(Vec3::ZERO, Vec3::NEG_Z),
    ));
    let plane = app.add_mesh(shapes::plane(1.0, 1.0).unwrap());
    let material = app.add_material(Material::unlit(RADIANCE.extend(1.0)));
    app.spawn((Mesh3d(plane), MeshMaterial(material), Transform::IDENTITY));
}

/// The bytes `op` at `ev` must give for `c`: the reference curve, then sRGB.
fn expected_bytes(op: ToneMapper, ev: f32, c: Vec3) -> [u8; 3] {
    let scale = 2f64.powf(f64::from(ev));
    let c = c.to_array().map(|v| f64::from(v) * scale);
    reference(op, c).map(|v| srgb_encode(v as f32))
}

fn check_frame(backend: &str, app: &mut App) {
    for op in ToneMapper::ALL {
        for ev in [0.0f32, -1.5, 1.0] {
            app.world_mut()
                .insert_resource(ToneMapping::new(op, ev).unwrap());
            let frame = app.render().unwrap();
            let what = format!("{backend} {op} at {ev} EV");
            let surface = frame.pixel(4, 4).unwrap();
            let background = frame.pixel(0, 0).unwrap();
            let want = expected_bytes(op, ev, RADIANCE);
            let want_clear = expected_bytes(op, ev, CLEAR.truncate());
            let channels = surface
                .iter()
                .zip(background)
                .zip(want.iter().zip(want_clear));
            for (k, ((&s, b), (&w, wc))) in channels.enumerate() {
                assert_close_u8(s, w, 1, &format!("{what}: surface[{k}]"));
                assert_close_u8(b, wc, 1, &format!("{what}: background[{k}]"));
            }
            assert_eq!(surface[3], 255, "{what}");
        }
    }
}

#[test]
fn rendered_hdr_radiance_gives_the_tone_mapped_byte_on_the_cpu() {
    let mut app = limner::cpu_app(8, 8).unwrap();
    hdr_scene(&mut app);
    // Without a ToneMapping resource: plain clamping.
    let plain = app.render().unwrap().pixel(4, 4).unwrap();
    assert_eq!(plain, [255, srgb_encode(0.375), 255, 255]);
    check_frame("cpu", &mut app);
}

#[cfg(feature = "gpu")]
#[test]
fn rendered_hdr_radiance_gives_the_tone_mapped_byte_on_the_gpu() {
    let Some(mut app) = common::gpu::gpu_app(8, 8) else {
        return;
    };
    hdr_scene(&mut app);
    let plain = app.render().unwrap().pixel(4, 4).unwrap();
    assert_eq!(plain, [255, srgb_encode(0.375), 255, 255]);
    check_frame("gpu", &mut app);
    // Back to no tone mapping: the fast path again.
    app.world_mut().insert_resource(ToneMapping::default());
    assert_eq!(app.render().unwrap().pixel(4, 4).unwrap(), plain);
}

#[test]
fn linear_output_is_tone_mapped_too() {
    let mut app = limner::cpu_app(8, 8).unwrap();
    hdr_scene(&mut app);
    app.world_mut().insert_resource(OutputEncoding::Linear);
    app.world_mut()
        .insert_resource(ToneMapping::new(ToneMapper::Reinhard, 0.0).unwrap());
    let px = app.render().unwrap().pixel(4, 4).unwrap();
    let want = RADIANCE
        .to_array()
        .map(|v| (reinhard(f64::from(v)) * 255.0).round() as u8);
    assert_eq!(&px[..3], &want);
}
