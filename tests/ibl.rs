//! Image-based lighting: the white furnace, a mirror sphere against the analytic
//! reflection, CPU against GPU, thread counts, the committed sky and the CLI.

mod common;

use limner::engine::pipeline::{ColorBuffer, NO_TRIANGLE, VisibilityBuffer};
use limner::engine::{Environment, EnvironmentMap};
use limner::prelude::*;
use limner::systems::modeling::shapes;
use std::path::{Path, PathBuf};

/// The sky committed in `tests/assets/environment/sky.hdr`: a blue gradient overhead, a
/// pale horizon, brown ground and a sun 35° up towards −Z+X (radiance 40), 128 × 64.
fn sky() -> EnvironmentMap {
    let sun = Vec3::new(0.45, 35f32.to_radians().sin(), -0.75).normalize();
    EnvironmentMap::from_fn(128, 64, |d| {
        let up = d.y;
        let color = if up >= 0.0 {
            let t = up.sqrt();
            Vec3::new(0.85, 0.9, 1.0).lerp(Vec3::new(0.15, 0.35, 0.8), t)
        } else {
            Vec3::new(0.5, 0.45, 0.4).lerp(Vec3::new(0.2, 0.16, 0.12), (-up).sqrt())
        };
        if d.dot(sun) > 0.9985 {
            Vec3::splat(40.0)
        } else {
            color
        }
    })
    .unwrap()
}

fn sky_path() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/assets/environment/sky.hdr")
}

#[test]
fn the_committed_sky_is_what_the_generator_makes() {
    let path = sky_path();
    if std::env::var("LIMNER_BLESS").is_ok_and(|v| v == "1") {
        sky().save_hdr(&path).unwrap();
    }
    // Written and read back here, so that both went through the same RGBE rounding.
    let dir = limner::testing::output_dir().join("ibl");
    std::fs::create_dir_all(&dir).unwrap();
    let fresh = dir.join("sky.hdr");
    sky().save_hdr(&fresh).unwrap();
    let committed = EnvironmentMap::open(&path).unwrap();
    assert_eq!(committed, EnvironmentMap::open(&fresh).unwrap());
}

/// A sphere of radius 1 at the origin seen from +Z at distance 4, 40° field of view, with
/// the material given, lit by `environment` only (no lights, no ambient light).
fn sphere_scene(app: &mut App, material: Material, environment: Environment) {
    app.world_mut().insert_resource(AmbientLight {
        color: Vec3::ONE,
        intensity: 0.0,
    });
    app.world_mut().insert_resource(environment);
    app.world_mut().insert_resource(OutputEncoding::Linear);
    app.spawn_object(
        shapes::uv_sphere(1.0, 128, 64).unwrap(),
        material,
        Transform::IDENTITY,
    );
    app.spawn_camera_looking_at(Vec3::new(0.0, 0.0, 4.0), Vec3::ZERO, 40.0)
        .unwrap();
}

/// The CPU's linear colors of the pixels that show a surface.
fn surface_colors(app: &App) -> Vec<(u32, u32, Vec3)> {
    let vis = app.world().resource::<VisibilityBuffer>();
    let color = app.world().resource::<ColorBuffer>();
    let mut out = Vec::new();
    for y in 0..vis.height {
        for x in 0..vis.width {
            let i = (y * vis.width + x) as usize;
            if vis.triangle[i] != NO_TRIANGLE {
                out.push((x, y, color.color[i].truncate()));
            }
        }
    }
    out
}

const FURNACE: f32 = 0.6;

fn furnace_materials() -> Vec<(&'static str, Material)> {
    vec![
        (
            "rough dielectric",
            Material::metallic_roughness(Vec4::ONE, 0.0, 1.0),
        ),
        (
            "half-rough dielectric",
            Material::metallic_roughness(Vec4::ONE, 0.0, 0.5),
        ),
        (
            "rough metal",
            Material::metallic_roughness(Vec4::ONE, 1.0, 0.8),
        ),
    ]
}

#[test]
fn white_furnace_on_the_cpu() {
    for (name, material) in furnace_materials() {
        let mut app = limner::cpu_app(96, 96).unwrap();
        let env = Environment::new(EnvironmentMap::uniform(Vec3::splat(FURNACE)).unwrap());
        sphere_scene(&mut app, material, env);
        app.render().unwrap();
        let pixels = surface_colors(&app);
        assert!(pixels.len() > 2000, "{name}: {} pixels", pixels.len());
        let worst = pixels
            .iter()
            .map(|(_, _, c)| ((*c - Vec3::splat(FURNACE)).abs() / FURNACE).max_element())
            .fold(0.0f32, f32::max);
        println!("{name}: largest relative error {worst:e}");
        assert!(worst < 0.02, "{name}: {worst}");
    }
}

#[cfg(feature = "gpu")]
#[test]
fn white_furnace_on_the_gpu() {
    for (name, material) in furnace_materials() {
        let Some(mut app) = common::gpu::gpu_app(96, 96) else {
            return;
        };
        let env = Environment::new(EnvironmentMap::uniform(Vec3::splat(FURNACE)).unwrap());
        sphere_scene(&mut app, material, env);
        let frame = app.render().unwrap();
        let mut worst = 0.0f32;
        let mut count = 0;
        for y in 0..96 {
            for x in 0..96 {
                if frame.depth_at(x, y).unwrap() < 1.0 {
                    let p = frame.pixel(x, y).unwrap();
                    for c in &p[..3] {
                        worst = worst.max((f32::from(*c) / 255.0 - FURNACE).abs() / FURNACE);
                    }
                    count += 1;
                }
            }
        }
        println!("{name}: largest relative error {worst:e} (8-bit)");
        assert!(count > 2000, "{name}: {count}");
        // 2 %, plus half an 8-bit step of rounding.
        assert!(worst < 0.02 + 0.5 / 255.0 / FURNACE, "{name}: {worst}");
    }
}

/// A map of 8 × 8-texel blocks, each its own color (64 × 32 texels).
fn blocks() -> EnvironmentMap {
    let color = |bx: u32, by: u32| {
        let h = (bx * 7 + by * 13 + 3) % 17;
        Vec3::new(
            0.1 + 0.05 * h as f32,
            0.9 - 0.04 * ((bx * 5 + by) % 16) as f32,
            0.2 + 0.1 * ((bx + by * 3) % 7) as f32,
        )
    };
    let mut texels = Vec::new();
    for y in 0..32 {
        for x in 0..64 {
            texels.push(color(x / 8, y / 8));
        }
    }
    EnvironmentMap::new(64, 32, texels).unwrap()
}

#[test]
fn a_mirror_sphere_reflects_the_texel_in_the_reflected_direction() {
    let size = 128u32;
    let mut app = limner::cpu_app(size, size).unwrap();
    let map = blocks();
    sphere_scene(
        &mut app,
        Material::metallic_roughness(Vec4::ONE, 1.0, 0.0),
        Environment::new(map.clone()),
    );
    app.render().unwrap();
    let eye = Vec3::new(0.0, 0.0, 4.0);
    let tan = 20f32.to_radians().tan();
    let (mut checked, mut worst) = (0, 0.0f32);
    for (x, y, got) in surface_colors(&app) {
        // The pixel's ray, the sphere point it hits and the reflection there.
        let ndc_x = (x as f32 + 0.5) / size as f32 * 2.0 - 1.0;
        let ndc_y = 1.0 - (y as f32 + 0.5) / size as f32 * 2.0;
        let d = Vec3::new(ndc_x * tan, ndc_y * tan, -1.0).normalize();
        let b = eye.dot(d);
        let disc = b * b - (eye.length_squared() - 1.0);
        if disc <= 0.0 {
            continue;
        }
        let n = eye + d * (-b - disc.sqrt());
        let v = -d;
        if n.dot(v) < 0.3 {
            continue;
        }
        let r = 2.0 * n.dot(v) * n - v;
        let (u, t) = limner::engine::environment::coordinates_of(r);
        let (tx, ty) = (u * 64.0, t * 32.0);
        // Only where the reflection lands well inside a block (the mesh's normals are not
        // quite the sphere's): within 1.5 texels of no block edge.
        let inside = |c: f32| {
            let m = c.rem_euclid(8.0);
            (1.5..=6.5).contains(&m)
        };
        if !inside(tx) || !inside(ty) {
            continue;
        }
        let want = map.texel((tx as u32).min(63), (ty as u32).min(31));
        let error = ((got - want).abs() / want).max_element();
        worst = worst.max(error);
        assert!(error < 0.01, "pixel ({x}, {y}): {got} vs texel {want}");
        checked += 1;
    }
    println!("{checked} pixels checked, largest relative error {worst:e}");
    assert!(checked > 1000, "{checked}");
}

/// Spheres of several roughness and metalness under the sky, with a key light, the sky as
/// the background.
fn gallery(app: &mut App) {
    app.world_mut()
        .insert_resource(Environment::open(sky_path()).unwrap().with_background(true));
    app.world_mut().insert_resource(AmbientLight {
        color: Vec3::ONE,
        intensity: 0.0,
    });
    let sphere = shapes::uv_sphere(0.45, 48, 24).unwrap();
    for (i, roughness) in [0.0, 0.3, 0.6, 1.0].into_iter().enumerate() {
        for (j, metallic) in [0.0, 1.0].into_iter().enumerate() {
            let color = Vec4::new(0.9, 0.6, 0.3, 1.0);
            app.spawn_object(
                sphere.clone(),
                Material::metallic_roughness(color, metallic, roughness),
                Transform::from_xyz(i as f32 - 1.5, j as f32 - 0.5, 0.0),
            );
        }
    }
    let mut phong = Material::from_color(Vec4::new(0.3, 0.6, 0.9, 1.0));
    phong.shading = ShadingModel::Phong;
    app.spawn_object(sphere.clone(), phong, Transform::from_xyz(0.0, -1.5, 0.0));
    app.spawn_sun(Light::directional(2.0), Vec3::new(-0.4, -0.6, -0.7));
    app.spawn_camera_looking_at(Vec3::new(0.0, 0.3, 5.0), Vec3::new(0.0, -0.3, 0.0), 45.0)
        .unwrap();
}

#[cfg(feature = "gpu")]
#[test]
fn cpu_and_gpu_agree_on_an_environment_lit_scene() {
    let Some((cpu, gpu)) = common::gpu::both(192, 128, gallery) else {
        return;
    };
    common::gpu::assert_close("ibl_gallery", &cpu, &gpu);
}

#[test]
fn frames_are_byte_identical_at_one_and_two_threads() {
    let render = |threads| {
        let mut app = limner::cpu_app(160, 100).unwrap();
        app.set_threads(threads).unwrap();
        gallery(&mut app);
        app.render().unwrap().clone()
    };
    let one = render(1);
    assert_eq!(one, render(2));
    // The background and the spheres were drawn.
    assert!(one.pixel(0, 0).unwrap()[..3] != [0, 0, 0]);
}

#[test]
fn the_environment_changes_only_what_it_lights() {
    // Without an Environment the frame is what it was; with one, metals are no longer black
    // and the background shows the sky only when asked to.
    let render = |env: Option<Environment>| {
        let mut app = limner::cpu_app(64, 64).unwrap();
        if let Some(env) = env {
            app.world_mut().insert_resource(env);
        }
        app.spawn_object(
            shapes::uv_sphere(1.0, 32, 16).unwrap(),
            Material::metallic_roughness(Vec4::ONE, 1.0, 0.2),
            Transform::IDENTITY,
        );
        app.spawn_camera_looking_at(Vec3::new(0.0, 0.0, 4.0), Vec3::ZERO, 40.0)
            .unwrap();
        app.render().unwrap().clone()
    };
    let sky = || Environment::open(sky_path()).unwrap();
    let none = render(None);
    let lit = render(Some(sky()));
    let behind = render(Some(sky().with_background(true)));
    let center = |f: &Frame| f.pixel(32, 32).unwrap();
    // A metal lit by the default ambient light only (0.05) is dark; the sky's horizon
    // behind the camera shows in it.
    let (dark, bright) = (center(&none), center(&lit));
    assert!(
        (0..3).all(|c| bright[c] > dark[c] + 100),
        "{dark:?} {bright:?}"
    );
    assert_eq!(center(&lit), center(&behind));
    assert_eq!(none.pixel(0, 0), lit.pixel(0, 0));
    assert_ne!(lit.pixel(0, 0), behind.pixel(0, 0));
}

#[test]
fn an_invalid_intensity_is_a_typed_error() {
    let mut app = limner::cpu_app(16, 16).unwrap();
    app.world_mut()
        .insert_resource(Environment::neutral().with_intensity(f32::NAN));
    app.spawn_camera_looking_at(Vec3::new(0.0, 0.0, 4.0), Vec3::ZERO, 40.0)
        .unwrap();
    assert!(matches!(
        app.render(),
        Err(LimnerError::InvalidParameter { .. })
    ));
}

fn limner(args: &[&str]) -> (bool, String) {
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_limner"))
        .args(args)
        .output()
        .unwrap();
    (
        out.status.success(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn render_lights_a_file_with_an_environment_and_assemble_re_renders_it() {
    let dir = limner::testing::output_dir().join("ibl-cli");
    std::fs::remove_dir_all(&dir).ok();
    std::fs::create_dir_all(&dir).unwrap();
    let model = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/assets/gltf/Duck/glTF/Duck.gltf"
    );
    let sky = sky_path();
    let frames = dir.join("frames");
    let (ok, stderr) = limner(&[
        "render",
        model,
        "--environment",
        sky.to_str().unwrap(),
        "--environment-background",
        "--camera",
        "auto",
        "--frames",
        "2",
        "--size",
        "64x48",
        "-o",
        &format!("{}/", frames.display()),
    ]);
    assert!(ok, "{stderr}");
    // The settings went into the manifest: the check re-renders the same bytes.
    let (ok, stderr) = limner(&["assemble", frames.to_str().unwrap(), "--check"]);
    assert!(ok, "{stderr}");
    let png = std::fs::read_dir(&frames)
        .unwrap()
        .map(|e| e.unwrap().path())
        .find(|p| p.extension().is_some_and(|e| e == "png"))
        .unwrap();
    let img = image::open(&png).unwrap().to_rgba8();
    // The sky is behind the duck: the top row is blue-ish, not the black clear color.
    let p = img.get_pixel(0, 0);
    assert!(p[2] > p[0] && p[2] > 100, "{p:?}");

    // A file that is no HDR image, and one that is missing: typed errors naming them.
    let bogus = dir.join("bogus.hdr");
    std::fs::write(&bogus, b"not an image").unwrap();
    for env in [bogus.clone(), dir.join("missing.hdr")] {
        let (ok, stderr) = limner(&[
            "render",
            model,
            "--environment",
            env.to_str().unwrap(),
            "-o",
            dir.join("x.png").to_str().unwrap(),
        ]);
        assert!(
            !ok && stderr.contains(env.file_name().unwrap().to_str().unwrap()),
            "{stderr}"
        );
    }
}

/// Where the 8 corners of `bounds` land in normalized device coordinates through the
/// camera entity `camera` of `app`: (min x, max x, min y, max y).
fn projected_extent(
    app: &App,
    camera: Entity,
    bounds: limner::engine::Aabb,
    aspect: f32,
) -> [f32; 4] {
    let cam = app.world().get::<Camera>(camera).unwrap();
    let transform = app.world().get::<Transform>(camera).unwrap();
    let clip = cam.projection_matrix(aspect).unwrap() * transform.to_matrix().inverse();
    let mut e = [f32::MAX, f32::MIN, f32::MAX, f32::MIN];
    for i in 0..8 {
        let pick = |bit: usize, lo: f32, hi: f32| if i & bit == 0 { lo } else { hi };
        let corner = Vec3::new(
            pick(1, bounds.min.x, bounds.max.x),
            pick(2, bounds.min.y, bounds.max.y),
            pick(4, bounds.min.z, bounds.max.z),
        );
        let p = clip * corner.extend(1.0);
        assert!(p.w > 0.0, "corner {corner} behind the camera");
        let (x, y) = (p.x / p.w, p.y / p.w);
        e = [e[0].min(x), e[1].max(x), e[2].min(y), e[3].max(y)];
    }
    e
}

#[test]
fn a_file_without_lights_is_framed_to_ninety_percent_and_lit_by_the_neutral_environment() {
    use limner::systems::io::gltf::{CameraChoice, SpawnOptions, load};
    let cases = [
        ("Duck/glTF/Duck.gltf", (160, 90)),
        ("Duck/glTF/Duck.gltf", (90, 160)),
        ("Box/glTF/Box.gltf", (128, 128)),
        ("Fox/glTF/Fox.gltf", (200, 100)),
        ("CesiumMilkTruck/glTF/CesiumMilkTruck.gltf", (120, 90)),
    ];
    for (model, (w, h)) in cases {
        let path = format!("{}/tests/assets/gltf/{model}", env!("CARGO_MANIFEST_DIR"));
        let mut app = limner::cpu_app(w, h).unwrap();
        let (scene, camera) = load(
            &mut app,
            &path,
            &SpawnOptions::default(),
            CameraChoice::Auto,
        )
        .unwrap();
        let e = projected_extent(&app, camera, scene.bounds.unwrap(), w as f32 / h as f32);
        let fill = ((e[1] - e[0]) * 0.5).max((e[3] - e[2]) * 0.5);
        assert!(
            (fill - 0.9).abs() < 0.01,
            "{model} at {w}x{h}: fill {fill} ({e:?})"
        );
        // About centered, so inside the frame on every side.
        assert!(
            e.iter().all(|c| c.abs() <= 0.95),
            "{model} at {w}x{h}: {e:?}"
        );
        assert!(
            ((e[0] + e[1]) * 0.5).abs() < 0.03 && ((e[2] + e[3]) * 0.5).abs() < 0.03,
            "{model} at {w}x{h}: {e:?}"
        );
        assert!(app.world().contains_resource::<Environment>(), "{model}");
        let lights = app.world_mut().query::<&Light>().iter(app.world()).count();
        assert_eq!(lights, 1, "{model}: the key light");
        // The rendered model is as wide or as high as most of the frame.
        let frame = app.render().unwrap();
        let (mut x0, mut x1, mut y0, mut y1) = (w, 0, h, 0);
        for y in 0..h {
            for x in 0..w {
                if frame.depth_at(x, y).unwrap() < 1.0 {
                    (x0, x1, y0, y1) = (x0.min(x), x1.max(x + 1), y0.min(y), y1.max(y + 1));
                }
            }
        }
        let covered = ((x1 - x0) as f32 / w as f32).max((y1 - y0) as f32 / h as f32);
        assert!(
            (0.6..=0.92).contains(&covered),
            "{model} at {w}x{h}: {covered}"
        );
    }
}
