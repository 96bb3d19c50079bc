//! The CPU pipeline against the wgpu backend (a GPU, or lavapipe), scene by scene.
//!
//! Tolerances: for unlit, untextured triangles whose vertices land exactly on the 1/256
//! sub-pixel grid the two covered-pixel masks (and colors) must be identical: both follow the
//! Vulkan rules (top-left, 8 sub-pixel bits). For shaded scenes at least 99.9 % of pixels must
//! be within 2/255 per channel (the rest: edge pixels where the two backends snap a vertex
//! to different sub-pixel positions, and texel boundaries). On failure the test writes the
//! CPU, GPU and difference images under `target/tmp/crosscheck/`.
//!
//! GPU tests run whenever an adapter exists; with `LIMNER_REQUIRE_GPU=1` (CI) a missing
//! adapter fails them instead of skipping.
#![cfg(feature = "gpu")]

use limner::prelude::*;
use limner::{Backend, LimnerError};

fn gpu_app(width: u32, height: u32) -> Option<App> {
    match limner::app(width, height, Backend::Gpu) {
        Ok(app) => Some(app),
        Err(e @ LimnerError::NoGpuAdapter { .. }) => {
            if std::env::var("LIMNER_REQUIRE_GPU").is_ok_and(|v| v == "1") {
                panic!("LIMNER_REQUIRE_GPU=1 but the GPU backend is unavailable: {e}");
            }
            eprintln!("skipping GPU cross-check: {e}");
            None
        }
        Err(e) => panic!("GPU backend failed: {e}"),
    }
}

/// Renders the scene `build` makes on both backends.
fn both(width: u32, height: u32, build: impl Fn(&mut App)) -> Option<(Frame, Frame)> {
    let mut gpu = gpu_app(width, height)?;
    let mut cpu = limner::cpu_app(width, height).unwrap();
    build(&mut cpu);
    build(&mut gpu);
    let c = cpu.render().unwrap().clone();
    let g = gpu.render().unwrap().clone();
    Some((c, g))
}

struct Diff {
    total: usize,
    within: usize,
    max: u8,
}

fn diff(cpu: &Frame, gpu: &Frame, tolerance: u8) -> Diff {
    let mut d = Diff {
        total: 0,
        within: 0,
        max: 0,
    };
    for (a, b) in cpu.color().chunks(4).zip(gpu.color().chunks(4)) {
        let m = (0..4).map(|i| a[i].abs_diff(b[i])).max().unwrap();
        d.total += 1;
        d.within += usize::from(m <= tolerance);
        d.max = d.max.max(m);
    }
    d
}

/// Writes the two frames and an amplified difference image for a failed comparison.
fn dump(name: &str, cpu: &Frame, gpu: &Frame) -> String {
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("crosscheck");
    std::fs::create_dir_all(&dir).unwrap();
    cpu.save_png(dir.join(format!("{name}_cpu.png"))).unwrap();
    gpu.save_png(dir.join(format!("{name}_gpu.png"))).unwrap();
    let pixels: Vec<u8> = cpu
        .color()
        .chunks(4)
        .zip(gpu.color().chunks(4))
        .flat_map(|(a, b)| {
            let m = (0..3).map(|i| a[i].abs_diff(b[i])).max().unwrap();
            let v = m.saturating_mul(16);
            [v, v, v, 255]
        })
        .collect();
    image::save_buffer(
        dir.join(format!("{name}_diff.png")),
        &pixels,
        cpu.width(),
        cpu.height(),
        image::ColorType::Rgba8,
    )
    .unwrap();
    format!("images in {}", dir.display())
}

fn assert_close(name: &str, cpu: &Frame, gpu: &Frame) {
    let d = diff(cpu, gpu, 2);
    let share = d.within as f64 / d.total as f64;
    if share < 0.999 {
        let where_ = dump(name, cpu, gpu);
        panic!(
            "{name}: {:.3} % of pixels within 2/255 (max difference {}); {where_}",
            100.0 * share,
            d.max
        );
    }
}

/// A deterministic pseudo-random sequence (xorshift), so the scenes are the same every run.
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        self.0
    }
    /// A value on the 1/256 grid in [lo, hi).
    fn grid(&mut self, lo: i32, hi: i32) -> f32 {
        let span = ((hi - lo) * 256) as u64;
        (lo * 256 + (self.next() % span) as i32) as f32 / 256.0
    }
}

#[test]
fn unlit_triangles_cover_identical_pixels() {
    // Orthographic camera at the origin, 256 × 128 world units on 256 × 128 pixels: world x, y
    // map to pixels exactly (powers of two), so both backends see the same 24.8 vertices.
    let build = |app: &mut App| {
        app.spawn((
            Camera::orthographic(128.0, 0.5, 1000.0).unwrap(),
            Transform::IDENTITY,
        ));
        let mut rng = Rng(0x9E37_79B9_7F4A_7C15);
        let colors = [
            Vec4::new(1.0, 0.0, 0.0, 1.0),
            Vec4::new(0.0, 1.0, 0.0, 1.0),
            Vec4::new(0.0, 0.0, 1.0, 1.0),
            Vec4::new(1.0, 1.0, 0.0, 1.0),
            Vec4::new(0.0, 1.0, 1.0, 1.0),
            Vec4::new(1.0, 0.0, 1.0, 1.0),
            Vec4::new(1.0, 1.0, 1.0, 1.0),
        ];
        for k in 0..300 {
            // Constant depth per triangle, distinct between triangles: no ties, no intersections.
            let z = -1.0 - k as f32;
            // Inside the screen: a GPU may clip triangles at the viewport, which moves their
            // vertices off the sub-pixel grid (the screen-edge case is checked with a tolerance
            // in `near_plane_and_screen_edges_agree`).
            let p = [(); 3].map(|_| Vec3::new(rng.grid(-128, 128), rng.grid(-64, 64), z));
            let small = k % 3 == 0; // a third are small, near each other's vertices
            let p = if small {
                [
                    p[0],
                    p[0] + (p[1] - p[0]) * 0.0625,
                    p[0] + (p[2] - p[0]) * 0.0625,
                ]
            } else {
                p
            };
            let p = p.map(|v| (v * 256.0).round() / 256.0);
            let mesh = Mesh::new(p.to_vec(), vec![0, 1, 2]).unwrap();
            let mesh = app.add_mesh(mesh);
            let material = app.add_material(Material {
                double_sided: true,
                ..Material::unlit(colors[k % 7])
            });
            app.spawn((Mesh3d(mesh), MeshMaterial(material), Transform::IDENTITY));
        }
    };
    let Some((cpu, gpu)) = both(256, 128, build) else {
        return;
    };
    let mismatched = cpu
        .color()
        .chunks(4)
        .zip(gpu.color().chunks(4))
        .filter(|(a, b)| a != b)
        .count();
    if mismatched != 0 {
        let where_ = dump("unlit_triangles", &cpu, &gpu);
        panic!("{mismatched} pixels differ between the backends; {where_}");
    }
    assert!(
        cpu.color()
            .chunks(4)
            .filter(|p| p[..3] != [0, 0, 0])
            .count()
            > 256 * 128 / 2
    );
}

#[test]
fn lit_textured_scene_agrees() {
    let Some((cpu, gpu)) = both(320, 240, |app| {
        limner::scenes::spinning_cube(app).unwrap();
        app.update(0.7).unwrap();
    }) else {
        return;
    };
    assert_close("spinning_cube", &cpu, &gpu);
    // Depth agrees where both drew.
    let close = cpu
        .depth()
        .iter()
        .zip(gpu.depth())
        .filter(|(a, b)| (*a - *b).abs() < 1e-4)
        .count();
    assert!(close as f64 > 0.999 * cpu.depth().len() as f64, "{close}");
}

#[test]
fn shading_models_and_lights_agree() {
    for shading in [
        ShadingModel::Flat,
        ShadingModel::Gouraud,
        ShadingModel::Phong,
        ShadingModel::Unlit,
    ] {
        let Some((cpu, gpu)) = both(200, 150, |app| {
            app.spawn((
                Camera::perspective(0.9, 0.1, 50.0).unwrap(),
                Transform::from_xyz(0.0, 2.5, 5.0).looking_at(Vec3::ZERO, Vec3::Y),
            ));
            app.world_mut().insert_resource(AmbientLight {
                color: Vec3::ONE,
                intensity: 0.1,
            });
            let sphere = app.add_mesh(shapes::uv_sphere(1.0, 24, 12).unwrap());
            let torus = app.add_mesh(shapes::torus(1.2, 0.3, 32, 12).unwrap());
            let floor = app.add_mesh(shapes::plane(8.0, 8.0).unwrap());
            for (k, (mesh, t, spec)) in [
                (
                    sphere,
                    Transform::from_xyz(-1.2, 1.0, 0.0),
                    SpecularModel::Phong,
                ),
                (
                    torus,
                    Transform::from_xyz(1.3, 0.8, 0.0).with_rotation(Quat::from_rotation_x(0.9)),
                    SpecularModel::BlinnPhong,
                ),
                (floor, Transform::IDENTITY, SpecularModel::BlinnPhong),
            ]
            .into_iter()
            .enumerate()
            {
                let m = app.add_material(Material {
                    base_color: Vec4::new(0.3 + 0.3 * k as f32, 0.5, 0.8 - 0.2 * k as f32, 1.0),
                    shading,
                    specular_model: spec,
                    specular: 0.5,
                    shininess: 24.0,
                    double_sided: k == 1,
                    ..Material::default()
                });
                app.spawn((Mesh3d(mesh), MeshMaterial(m), t));
            }
            app.spawn((
                Light::point(6.0, 12.0).with_color(Vec3::new(1.0, 0.8, 0.6)),
                Transform::from_xyz(2.0, 3.0, 2.0),
            ));
            app.spawn((
                Light::spot(10.0, 20.0, 0.3, 0.5),
                Transform::from_xyz(-2.0, 4.0, 1.0).looking_at(Vec3::new(-1.0, 0.0, 0.0), Vec3::Y),
            ));
            app.spawn((
                Light::directional(0.4),
                Transform::IDENTITY.looking_to(Vec3::new(0.3, -1.0, -0.2), Vec3::Y),
            ));
        }) else {
            return;
        };
        assert_close(&format!("shading_{shading:?}"), &cpu, &gpu);
    }
}

#[test]
fn many_small_triangles_agree() {
    let Some((cpu, gpu)) = both(320, 180, |app| {
        let s = limner::scenes::spheres(app, 40_000).unwrap();
        *app.world_mut().get_mut::<Transform>(s.camera).unwrap() =
            limner::scenes::spheres_camera(7);
    }) else {
        return;
    };
    assert_close("spheres_40k", &cpu, &gpu);
}

#[test]
fn near_plane_and_screen_edges_agree() {
    let Some((cpu, gpu)) = both(160, 120, |app| {
        // Looking 45° down at a floor that runs from behind the camera to far ahead (so its two
        // triangles cross the near plane), with a box whose faces reach past the screen's sides.
        // The horizon stays above the view, so no texture is minified to aliasing.
        app.spawn((
            Camera::perspective(1.2, 0.3, 200.0).unwrap(),
            Transform::from_xyz(0.0, 1.0, 0.0).looking_at(Vec3::new(0.0, -0.68, -2.0), Vec3::Y),
        ));
        let floor = app.add_mesh(shapes::plane(40.0, 40.0).unwrap());
        let checker = app
            .add_texture(Texture::checker(16, 4, [230, 230, 230, 255], [40, 60, 90, 255]).unwrap());
        let m = app.add_material(Material {
            base_color_texture: Some(checker.into()),
            ..Material::unlit(Vec4::ONE)
        });
        app.spawn((
            Mesh3d(floor),
            MeshMaterial(m),
            Transform::from_xyz(0.0, 0.0, -15.0),
        ));
        let wall = app.add_mesh(shapes::cube(2.0).unwrap());
        let w = app.add_material(Material::from_color(Vec4::new(0.8, 0.4, 0.2, 1.0)));
        app.spawn((
            Mesh3d(wall),
            MeshMaterial(w),
            Transform::from_xyz(-2.6, 0.0, -3.0),
        ));
        app.spawn((
            Light::directional(1.0),
            Transform::IDENTITY.looking_to(Vec3::new(0.5, -1.0, -0.3), Vec3::Y),
        ));
    }) else {
        return;
    };
    if std::env::var("LIMNER_DUMP").is_ok() {
        dump("near_plane_edges", &cpu, &gpu);
    }
    assert_close("near_plane_edges", &cpu, &gpu);
}

#[test]
fn first_gpu_frame_is_complete_and_resizes_work() {
    let Some(mut app) = gpu_app(64, 48) else {
        return;
    };
    limner::scenes::spinning_cube(&mut app).unwrap();
    let frame = app.render().unwrap();
    assert_eq!((frame.width(), frame.height()), (64, 48));
    // The very first frame already shows the scene (not a black or partial frame).
    assert!(frame.depth().iter().filter(|&&d| d < 1.0).count() > 500);
    app.resize(50, 30).unwrap();
    let frame = app.render().unwrap();
    assert_eq!(frame.color().len(), 50 * 30 * 4);
}

#[test]
fn bad_backend_names_and_missing_adapters_are_typed_errors() {
    use limner::systems::gpu::context::{GpuContext, parse_backends};
    assert!(matches!(parse_backends("vulkan, gl"), Ok(b) if b == wgpu_backends_vk_gl()));
    assert!(matches!(
        parse_backends("warp-drive"),
        Err(LimnerError::InvalidParameter {
            name: "LIMNER_BACKENDS",
            ..
        })
    ));
    assert!(matches!(
        parse_backends(""),
        Err(LimnerError::InvalidParameter { .. })
    ));
    // Metal and DX12 do not exist on Linux: asking only for them finds no adapter.
    if cfg!(target_os = "linux") {
        let err = GpuContext::with_backends(parse_backends("metal,dx12").unwrap()).unwrap_err();
        assert!(matches!(err, LimnerError::NoGpuAdapter { .. }), "{err}");
        assert!(
            err.to_string().contains("METAL") || err.to_string().contains("Metal"),
            "{err}"
        );
    }
}

fn wgpu_backends_vk_gl() -> limner::systems::gpu::context::Backends {
    limner::systems::gpu::context::Backends::VULKAN | limner::systems::gpu::context::Backends::GL
}

#[test]
fn linear_output_encoding_agrees() {
    let Some((cpu, gpu)) = both(64, 48, |app| {
        limner::scenes::spinning_cube(app).unwrap();
        app.world_mut().insert_resource(OutputEncoding::Linear);
    }) else {
        return;
    };
    assert_close("linear_encoding", &cpu, &gpu);
    // Linear output is darker than sRGB for mid tones: the two encodings really differ.
    let mut srgb = limner::cpu_app(64, 48).unwrap();
    limner::scenes::spinning_cube(&mut srgb).unwrap();
    let srgb = srgb.render().unwrap().clone();
    let mean = |f: &Frame| f.color().iter().map(|&b| u64::from(b)).sum::<u64>();
    assert!(mean(&cpu) < mean(&srgb));
}
