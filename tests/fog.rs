//! Fog: flat unlit planes at known distances from the eye get exactly each formula's blend
//! factor (the expected factor of every pixel computed here from its own world position,
//! `|p − eye|`), on both backends; blended surfaces are fogged by their own distance; the
//! background is left alone; frames do not depend on the thread count.

mod common;

use common::*;
use limner::prelude::*;

const SIZE: u32 = 16;
/// The orthographic view's height (and width) in world units, and the camera's height.
const VIEW: f32 = 2.0;
const EYE_HEIGHT: f32 = 10.0;
/// Half the side of the fogged plane: the frame's corners show the background.
const HALF_PLANE: f32 = 0.75;
const SURFACE: Vec3 = Vec3::new(0.2, 0.5, 0.9);
const FOG_COLOR: Vec3 = Vec3::new(0.9, 0.6, 0.3);
const CLEAR: Vec4 = Vec4::new(0.05, 0.1, 0.15, 1.0);

/// `f` of each formula at distance `d`, written out (OpenGL's fog equations).
fn reference_factor(fog: &Fog, d: f64) -> f64 {
    let f = match fog.falloff() {
        FogFalloff::Linear { start, end } => (f64::from(end) - d) / f64::from(end - start),
        FogFalloff::Exponential { density } => (-f64::from(density) * d).exp(),
        FogFalloff::ExponentialSquared { density } => (-(f64::from(density) * d).powi(2)).exp(),
    };
    f.clamp(0.0, 1.0)
}

/// An unlit plane at height `y` under a top-down orthographic camera, linear output (so a
/// byte is 255 × the blended value).
fn plane_scene(app: &mut App, fog: Fog, y: f32) {
    app.world_mut().insert_resource(OutputEncoding::Linear);
    app.world_mut().insert_resource(fog);
    app.spawn((
        Camera::orthographic(VIEW, 0.1, 100.0)
            .unwrap()
            .with_clear_color(CLEAR),
        Transform::from_xyz(0.0, EYE_HEIGHT, 0.0).looking_at(Vec3::ZERO, Vec3::NEG_Z),
    ));
    let plane = app.add_mesh(shapes::plane(2.0 * HALF_PLANE, 2.0 * HALF_PLANE).unwrap());
    let material = unlit(app, SURFACE.x, SURFACE.y, SURFACE.z);
    app.spawn((
        Mesh3d(plane),
        MeshMaterial(material),
        Transform::from_xyz(0.0, y, 0.0),
    ));
}

/// The world x and z of pixel `(px, py)`'s center (the camera's right is +X, its up −Z).
fn pixel_xz(px: u32, py: u32) -> (f64, f64) {
    let step = f64::from(VIEW) / f64::from(SIZE);
    let x = -f64::from(VIEW) / 2.0 + (f64::from(px) + 0.5) * step;
    let z = -f64::from(VIEW) / 2.0 + (f64::from(py) + 0.5) * step;
    (x, z)
}

fn linear_byte(v: f64) -> u8 {
    (v.clamp(0.0, 1.0) * 255.0).round() as u8
}

/// Every pixel of `frame`: the fogged surface where the plane is, the clear color elsewhere.
fn check_plane(what: &str, frame: &Frame, fog: &Fog, y: f32) -> (f64, f64) {
    let (mut lo, mut hi) = (1.0f64, 0.0f64);
    for py in 0..SIZE {
        for px in 0..SIZE {
            let got = frame.pixel(px, py).unwrap();
            let (x, z) = pixel_xz(px, py);
            let on_plane = x.abs() < f64::from(HALF_PLANE) && z.abs() < f64::from(HALF_PLANE);
            let want = if on_plane {
                let d = (f64::from(EYE_HEIGHT - y).powi(2) + x * x + z * z).sqrt();
                let f = reference_factor(fog, d);
                (lo, hi) = (lo.min(f), hi.max(f));
                let c = |s: f32, g: f32| f64::from(s) * f + f64::from(g) * (1.0 - f);
                [
                    linear_byte(c(SURFACE.x, FOG_COLOR.x)),
                    linear_byte(c(SURFACE.y, FOG_COLOR.y)),
                    linear_byte(c(SURFACE.z, FOG_COLOR.z)),
                ]
            } else {
                // The background is not fogged.
                [CLEAR.x, CLEAR.y, CLEAR.z].map(|v| linear_byte(f64::from(v)))
            };
            for (k, (&g, w)) in got.iter().zip(want).enumerate() {
                assert_close_u8(g, w, 1, &format!("{what} ({px}, {py})[{k}]"));
            }
            assert_eq!(got[3], 255, "{what} ({px}, {py}) alpha");
        }
    }
    (lo, hi)
}

/// Each formula, with planes at heights whose distances span its ramp.
fn cases() -> Vec<(&'static str, Fog, Vec<f32>)> {
    vec![
        (
            "linear",
            Fog::linear(FOG_COLOR, 9.5, 14.0).unwrap(),
            // Distances ≈ 10 (partly fogged), 12, 15.5 (only fog), 9 (no fog).
            vec![0.0, -2.0, -5.5, 1.0],
        ),
        (
            "exponential",
            Fog::exponential(FOG_COLOR, 0.08).unwrap(),
            vec![0.0, -6.0, 5.0],
        ),
        (
            "exponential squared",
            Fog::exponential_squared(FOG_COLOR, 0.07).unwrap(),
            vec![0.0, -6.0, 5.0],
        ),
    ]
}

#[test]
fn planes_at_known_distances_get_each_formulas_blend_factor_on_the_cpu() {
    for (name, fog, heights) in cases() {
        let mut seen = Vec::new();
        for &y in &heights {
            let mut app = limner::cpu_app(SIZE, SIZE).unwrap();
            plane_scene(&mut app, fog, y);
            let frame = app.render().unwrap();
            seen.push(check_plane(
                &format!("cpu {name} at y = {y}"),
                frame,
                &fog,
                y,
            ));
        }
        // The planes really are spread over the ramp: some nearly clear, some thick.
        let lo = seen.iter().map(|s| s.0).fold(1.0, f64::min);
        let hi = seen.iter().map(|s| s.1).fold(0.0, f64::max);
        assert!(lo < 0.45 && hi > 0.6, "{name}: factors {lo}..{hi}");
    }
}

#[cfg(feature = "gpu")]
#[test]
fn planes_at_known_distances_get_each_formulas_blend_factor_on_the_gpu() {
    for (name, fog, heights) in cases() {
        for &y in &heights {
            let Some((cpu, gpu)) = common::gpu::both(SIZE, SIZE, |app| plane_scene(app, fog, y))
            else {
                return;
            };
            let what = format!("{name} at y = {y}");
            check_plane(&format!("gpu {what}"), &gpu, &fog, y);
            common::gpu::assert_within(
                &format!("fog {what}"),
                &cpu,
                &gpu,
                &limner::testing::Tolerance::max_channel(1),
            );
        }
    }
}

/// A translucent unlit square over the plane, nearer the eye: each is fogged by its own
/// distance, then the square is composed over the plane.
fn blended_scene(app: &mut App) {
    let fog = Fog::exponential(FOG_COLOR, 0.08).unwrap();
    plane_scene(app, fog, -4.0);
    let square = app.add_mesh(shapes::plane(0.5, 0.5).unwrap());
    let glass = app.add_material(Material {
        alpha_mode: AlphaMode::Blend,
        ..Material::unlit(Vec4::new(0.1, 0.9, 0.2, 0.5))
    });
    app.spawn((
        Mesh3d(square),
        MeshMaterial(glass),
        Transform::from_xyz(0.0, 2.0, 0.0),
    ));
}

fn check_blended(what: &str, frame: &Frame) {
    let fog = Fog::exponential(FOG_COLOR, 0.08).unwrap();
    let (px, py) = (8, 8);
    let (x, z) = pixel_xz(px, py);
    let lateral = x * x + z * z;
    let fogged = |c: f64, g: f64, d: f64| {
        let f = reference_factor(&fog, d);
        c * f + g * (1.0 - f)
    };
    let d_plane = (f64::from(EYE_HEIGHT + 4.0).powi(2) + lateral).sqrt();
    let d_glass = (f64::from(EYE_HEIGHT - 2.0).powi(2) + lateral).sqrt();
    let glass = [0.1, 0.9, 0.2];
    let got = frame.pixel(px, py).unwrap();
    let channels = SURFACE.to_array().into_iter().zip(FOG_COLOR.to_array());
    for (k, ((surface, fog_color), glass)) in channels.zip(glass).enumerate() {
        let plane = fogged(f64::from(surface), f64::from(fog_color), d_plane);
        let src = fogged(glass, f64::from(fog_color), d_glass);
        let want = linear_byte(src * 0.5 + plane * 0.5);
        assert_close_u8(got[k], want, 1, &format!("{what} [{k}]"));
    }
}

#[test]
fn blended_surfaces_are_fogged_by_their_own_distance() {
    let mut app = limner::cpu_app(SIZE, SIZE).unwrap();
    blended_scene(&mut app);
    check_blended("cpu", app.render().unwrap());
}

#[cfg(feature = "gpu")]
#[test]
fn blended_surfaces_are_fogged_alike_on_the_gpu() {
    let Some((cpu, gpu)) = common::gpu::both(SIZE, SIZE, blended_scene) else {
        return;
    };
    check_blended("gpu", &gpu);
    common::gpu::assert_within(
        "fog blended",
        &cpu,
        &gpu,
        &limner::testing::Tolerance::max_channel(1),
    );
}

/// A lit sphere, a translucent square, fog and a tone curve, sRGB output.
fn effects_scene(app: &mut App) {
    app.world_mut()
        .insert_resource(Fog::exponential_squared(FOG_COLOR, 0.12).unwrap());
    app.world_mut()
        .insert_resource(ToneMapping::new(ToneMapper::Aces, 0.5).unwrap());
    app.spawn((
        Camera::perspective(0.8, 0.1, 50.0).unwrap(),
        Transform::from_xyz(0.0, 0.5, 8.0),
    ));
    app.spawn((
        Light::directional(3.0),
        Transform::IDENTITY.looking_to(Vec3::new(-0.3, -0.5, -1.0), Vec3::Y),
    ));
    let sphere = app.add_mesh(shapes::uv_sphere(1.5, 32, 16).unwrap());
    let lit = app.add_material(Material::default());
    app.spawn((Mesh3d(sphere), MeshMaterial(lit), Transform::IDENTITY));
    let ground = app.add_mesh(shapes::plane(30.0, 30.0).unwrap());
    app.spawn((
        Mesh3d(ground),
        MeshMaterial(lit),
        Transform::from_xyz(0.0, -1.5, 0.0),
    ));
    let square = app.add_mesh(shapes::regular_polygon(4, 0.8).unwrap());
    let glass = app.add_material(Material {
        alpha_mode: AlphaMode::Blend,
        ..Material::unlit(Vec4::new(2.0, 0.3, 0.1, 0.5))
    });
    app.spawn((
        Mesh3d(square),
        MeshMaterial(glass),
        Transform::from_xyz(0.8, 0.3, 2.0),
    ));
}

#[test]
fn fog_and_tone_mapping_give_identical_bytes_at_one_and_two_threads() {
    let render = |threads: usize| {
        let mut app = limner::cpu_app(160, 120).unwrap();
        app.set_threads(threads).unwrap();
        effects_scene(&mut app);
        app.render().unwrap().clone()
    };
    let one = render(1);
    assert_eq!(one.color(), render(2).color());
    // The effects are on: the frame differs from the same scene without them.
    let mut plain = limner::cpu_app(160, 120).unwrap();
    effects_scene(&mut plain);
    plain.world_mut().remove_resource::<Fog>();
    plain.world_mut().remove_resource::<ToneMapping>();
    assert_ne!(plain.render().unwrap().color(), one.color());
}

#[cfg(feature = "gpu")]
#[test]
fn fog_and_tone_mapping_agree_across_backends() {
    let Some((cpu, gpu)) = common::gpu::both(160, 120, effects_scene) else {
        return;
    };
    common::gpu::assert_close("fog and tone mapping", &cpu, &gpu);
}
