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

mod common;

use common::gpu::{assert_close, both, dump, gpu_app};
use limner::LimnerError;
use limner::engine::{TextureSlot, UvTransform};
use limner::prelude::*;
use limner::testing::{Bound, Comparison};

#[test]
fn unlit_triangles_cover_identical_pixels() {
    // Orthographic camera at the origin, 256 × 128 world units on 256 × 128 pixels: world x, y
    // map to pixels exactly (powers of two), so both backends see the same 24.8 vertices.
    let build = |app: &mut App| {
        app.spawn((
            Camera::orthographic(128.0, 0.5, 1000.0).unwrap(),
            Transform::IDENTITY,
        ));
        let mut rng = limner::testing::Rng::seeded(0x9E37_79B9_7F4A_7C15);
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
            let p = [(); 3].map(|_| {
                Vec3::new(
                    rng.subpixel(-128, 128) as f32 / 256.0,
                    rng.subpixel(-64, 64) as f32 / 256.0,
                    z,
                )
            });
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
    let mismatched = Comparison::measure((&gpu).into(), (&cpu).into())
        .unwrap()
        .pixels_over(0);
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
        // The horizon stays above the view, so no texture is minified to aliasing. Level 0
        // only: the floor's far end is minified, and lavapipe's level of detail (an
        // approximate log2 of quad differences) differs from the CPU's exact one there
        // (tests/mipmaps.rs cross-checks mipmapping itself).
        level_zero_only(app);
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

/// Samples textures at level 0 only, for the cross-checks that are not about mipmapping.
fn level_zero_only(app: &mut App) {
    app.set_texture_filtering(limner::engine::TextureFiltering {
        mipmaps: false,
        ..Default::default()
    })
    .unwrap();
}

#[test]
fn linear_output_encoding_agrees() {
    let Some((cpu, gpu)) = both(64, 48, |app| {
        limner::scenes::spinning_cube(app).unwrap();
        app.world_mut().insert_resource(OutputEncoding::Linear);
        // The small frame minifies the cube's checker (see `level_zero_only`).
        level_zero_only(app);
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

// ---------------------------------------------------------------------------------------------
// The glTF material model: metallic-roughness, texture slots, alpha modes, lines and points.
//
// Tolerance for these: at least 99.5 % of the *covered* pixels (drawn by either backend)
// within 3/255 per channel. The rest: silhouette edges, texel boundaries of nearest-filtered
// textures (uv transforms round differently), and GGX highlights, whose steep peaks amplify
// float differences between the shader and the CPU.

/// How the pixels either backend covered (depth < 1) compare.
struct Covered {
    /// Pixels covered by either frame.
    total: usize,
    /// Pixels covered by exactly one frame.
    coverage_mismatch: usize,
    /// The kit's comparison of the covered pixels.
    comparison: Comparison,
}

fn diff_covered(cpu: &Frame, gpu: &Frame) -> Covered {
    let covered = |i: usize| cpu.depth()[i] < 1.0 || gpu.depth()[i] < 1.0;
    let coverage_mismatch = cpu
        .depth()
        .iter()
        .zip(gpu.depth())
        .filter(|(a, b)| (**a < 1.0) != (**b < 1.0))
        .count();
    let comparison =
        Comparison::measure_where(gpu.into(), cpu.into(), covered).expect("frames of one size");
    Covered {
        total: comparison.pixels,
        coverage_mismatch,
        comparison,
    }
}

/// Asserts at most 0.5 % of covered pixels are over 3/255 (and that something was drawn);
/// prints the measured agreement either way.
fn assert_covered_close(name: &str, cpu: &Frame, gpu: &Frame) -> Covered {
    let d = diff_covered(cpu, gpu);
    let verdict = d.comparison.verdict(Bound::PixelsOver {
        threshold: 3,
        share: 0.005,
    });
    eprintln!(
        "{name}: covered pixels: {}, coverage mismatch {}",
        d.comparison.summary(),
        d.coverage_mismatch
    );
    assert!(d.total > 1000, "{name}: only {} pixels covered", d.total);
    if std::env::var("LIMNER_DUMP").is_ok() {
        dump(name, cpu, gpu);
    }
    if !verdict.passed {
        let where_ = dump(name, cpu, gpu);
        panic!("{name}: covered pixels: {verdict}; {where_}");
    }
    d
}

/// An RGBA8 texture from a per-texel function.
fn texture_from(
    size: u32,
    color_space: ColorSpace,
    sampler: Sampler,
    f: impl Fn(u32, u32) -> [u8; 4],
) -> Texture {
    let bytes: Vec<u8> = (0..size * size)
        .flat_map(|i| f(i % size, i / size))
        .collect();
    let mut t = Texture::from_rgba8(size, size, &bytes, color_space).unwrap();
    t.sampler = sampler;
    t
}

fn sampler(wrap: WrapMode, filter: FilterMode) -> Sampler {
    Sampler {
        wrap_u: wrap,
        wrap_v: wrap,
        filter,
        ..Sampler::default()
    }
}

fn pbr_lights(app: &mut App) {
    app.world_mut().insert_resource(AmbientLight {
        color: Vec3::new(0.6, 0.7, 1.0),
        intensity: 0.08,
    });
    app.spawn((
        Light::directional(2.5).with_color(Vec3::new(1.0, 0.95, 0.85)),
        Transform::IDENTITY.looking_to(Vec3::new(-0.4, -1.0, -0.6), Vec3::Y),
    ));
    app.spawn((
        Light::point(25.0, 30.0).with_color(Vec3::new(0.7, 0.8, 1.0)),
        Transform::from_xyz(2.5, 3.0, 3.5),
    ));
}

#[test]
fn metallic_roughness_spheres_agree() {
    let Some((cpu, gpu)) = both(256, 192, |app| {
        app.spawn((
            Camera::perspective(0.8, 0.1, 50.0).unwrap(),
            Transform::from_xyz(0.0, 2.0, 7.5).looking_at(Vec3::new(0.0, 0.3, 0.0), Vec3::Y),
        ));
        pbr_lights(app);
        let sphere = app.add_mesh(shapes::uv_sphere(0.42, 32, 16).unwrap());
        for (i, roughness) in [0.05f32, 0.3, 0.6, 1.0].into_iter().enumerate() {
            for (j, metallic) in [0.0f32, 0.5, 1.0].into_iter().enumerate() {
                let base = Vec4::new(0.9 - 0.25 * j as f32, 0.4 + 0.15 * i as f32, 0.3, 1.0);
                let m = app.add_material(Material::metallic_roughness(base, metallic, roughness));
                app.spawn((
                    Mesh3d(sphere),
                    MeshMaterial(m),
                    Transform::from_xyz(-1.65 + 1.1 * i as f32, 0.45 + 1.0 * j as f32, 0.0),
                ));
            }
        }
        // A floor, and a double-sided quad seen from its back (normals flip towards the eye).
        let floor = app.add_mesh(shapes::plane(8.0, 6.0).unwrap());
        let m = app.add_material(Material {
            emissive: Vec3::new(0.02, 0.0, 0.01),
            ..Material::metallic_roughness(Vec4::new(0.5, 0.5, 0.55, 1.0), 0.0, 0.7)
        });
        app.spawn((Mesh3d(floor), MeshMaterial(m), Transform::IDENTITY));
        let quad = app.add_mesh(shapes::plane(1.2, 1.2).unwrap());
        let m = app.add_material(Material {
            double_sided: true,
            ..Material::metallic_roughness(Vec4::new(0.2, 0.6, 0.9, 1.0), 0.3, 0.4)
        });
        app.spawn((
            Mesh3d(quad),
            MeshMaterial(m),
            Transform::from_xyz(2.7, 1.4, 0.6)
                .with_rotation(Quat::from_rotation_y(-0.4) * Quat::from_rotation_x(-2.0)),
        ));
    }) else {
        return;
    };
    assert_covered_close("pbr_spheres", &cpu, &gpu);
}

/// A metallic-roughness quad using all five texture slots: a normal map with generated
/// tangents, the occlusion texture on uv set 1, a non-identity `UvTransform` on the
/// metallic-roughness texture, sRGB color textures and linear data textures, every wrap mode
/// and both filters; and a Phong quad with a transformed base color texture on uv set 1.
#[test]
fn metallic_roughness_texture_slots_agree() {
    let scene = |app: &mut App| {
        app.spawn((
            Camera::perspective(0.9, 0.1, 50.0).unwrap(),
            Transform::from_xyz(0.0, 2.6, 2.4).looking_at(Vec3::new(0.0, 0.0, -0.2), Vec3::Y),
        ));
        pbr_lights(app);
        // Strong ambient light, so that the occlusion texture shows.
        app.world_mut().insert_resource(AmbientLight {
            color: Vec3::new(0.6, 0.7, 1.0),
            intensity: 0.7,
        });
        let base = texture_from(
            8,
            ColorSpace::Srgb,
            sampler(WrapMode::Repeat, FilterMode::Linear),
            |x, y| {
                [
                    40 + 25 * x as u8,
                    200 - 20 * y as u8,
                    90 + 15 * ((x + y) % 4) as u8,
                    255,
                ]
            },
        );
        let mr = texture_from(
            4,
            ColorSpace::Linear,
            sampler(WrapMode::MirroredRepeat, FilterMode::Nearest),
            |x, y| [0, 50 + 60 * x as u8, 85 * y as u8, 255],
        );
        // Bumps: the tangent-space normal tilts along u and v in a 4-texel period.
        let normal = texture_from(
            8,
            ColorSpace::Linear,
            sampler(WrapMode::Repeat, FilterMode::Linear),
            |x, y| {
                let tilt = |i: u32| [128u8, 200, 128, 56][(i % 4) as usize];
                [tilt(x), tilt(y + 1), 230, 255]
            },
        );
        let occlusion = texture_from(
            4,
            ColorSpace::Linear,
            sampler(WrapMode::Repeat, FilterMode::Linear),
            |x, y| [255 - 50 * ((x + 2 * y) % 5) as u8, 0, 0, 255],
        );
        let emissive = texture_from(
            2,
            ColorSpace::Srgb,
            sampler(WrapMode::ClampToEdge, FilterMode::Linear),
            |x, y| [255 * x as u8, 128, 255 * y as u8, 255],
        );
        let [base, mr, normal, occlusion, emissive] =
            [base, mr, normal, occlusion, emissive].map(|t| app.add_texture(t));
        let plane = shapes::plane(3.0, 3.0).unwrap();
        let uv1: Vec<Vec2> = plane
            .uvs()
            .iter()
            .map(|uv| Vec2::new(1.0 - uv.y, uv.x) * 1.5)
            .collect();
        let mesh = app.add_mesh(plane.with_uvs1(uv1).unwrap().with_generated_tangents(0));
        let m = app.add_material(Material {
            base_color_texture: Some(base.into()),
            metallic_roughness_texture: Some(TextureSlot {
                texture: mr,
                tex_coord: 0,
                transform: UvTransform {
                    offset: Vec2::new(0.25, -0.1),
                    rotation: 0.4,
                    scale: Vec2::new(1.5, 2.0),
                },
            }),
            normal_texture: Some(normal.into()),
            normal_scale: 0.8,
            occlusion_texture: Some(TextureSlot {
                texture: occlusion,
                tex_coord: 1,
                transform: UvTransform::default(),
            }),
            occlusion_strength: 0.9,
            emissive: Vec3::new(0.2, 0.1, 0.05),
            emissive_texture: Some(emissive.into()),
            ..Material::metallic_roughness(Vec4::new(1.0, 0.9, 0.8, 1.0), 1.0, 1.0)
        });
        app.spawn((
            Mesh3d(mesh),
            MeshMaterial(m),
            Transform::from_rotation(Quat::from_rotation_y(0.35)),
        ));
        // A Phong quad whose base color texture reads uv set 1 through a transform (the
        // non-PBR path applies the slot's mapping too).
        let m = app.add_material(Material {
            base_color_texture: Some(TextureSlot {
                texture: base,
                tex_coord: 1,
                transform: UvTransform {
                    offset: Vec2::new(0.1, 0.3),
                    rotation: -0.7,
                    scale: Vec2::new(0.8, 1.3),
                },
            }),
            ..Material::default()
        });
        app.spawn((
            Mesh3d(mesh),
            MeshMaterial(m),
            Transform::from_xyz(0.9, 0.6, 0.4).with_scale(Vec3::splat(0.3)),
        ));
    };
    let Some((cpu, gpu)) = both(240, 180, scene) else {
        return;
    };
    let d = assert_covered_close("pbr_texture_slots", &cpu, &gpu);
    assert!(
        d.total > 240 * 180 / 3,
        "the quad should fill the view: {}",
        d.total
    );
}

/// A mask texture: alpha falls off from the center (`1 − r/R` over the quad), so the
/// default 0.5 cutoff keeps a disk; the quad's base alpha and vertex colors scale it too.
fn masked_quad(app: &mut App) {
    common_top_down(app);
    let size = 32u32;
    let alpha = texture_from(
        size,
        ColorSpace::Srgb,
        sampler(WrapMode::ClampToEdge, FilterMode::Linear),
        |x, y| {
            let c = (size as f32 - 1.0) / 2.0;
            let r = ((x as f32 - c).powi(2) + (y as f32 - c).powi(2)).sqrt() / c;
            let a = (1.0 - r).clamp(0.0, 1.0);
            [
                200,
                120 + 4 * x as u8,
                60 + 5 * y as u8,
                (a * 255.0).round() as u8,
            ]
        },
    );
    let alpha = app.add_texture(alpha);
    let plane = shapes::plane(4.0, 4.0).unwrap();
    let colors = vec![
        Vec4::new(1.0, 1.0, 1.0, 1.0),
        Vec4::new(1.0, 0.8, 0.8, 0.9),
        Vec4::new(0.8, 1.0, 1.0, 1.0),
        Vec4::new(1.0, 1.0, 0.7, 1.0),
    ];
    let mesh = app.add_mesh(plane.with_colors(colors).unwrap());
    let m = app.add_material(Material {
        base_color_texture: Some(alpha.into()),
        alpha_mode: AlphaMode::Mask { cutoff: 0.5 },
        ..Material::metallic_roughness(Vec4::new(1.0, 1.0, 1.0, 0.95), 0.0, 0.5)
    });
    app.spawn((Mesh3d(mesh), MeshMaterial(m), Transform::IDENTITY));
    app.spawn((
        Light::directional(2.0),
        Transform::IDENTITY.looking_to(Vec3::new(0.3, -1.0, 0.2), Vec3::Y),
    ));
}

/// A camera high above the origin looking straight down, −Z up on screen, 5 units tall.
fn common_top_down(app: &mut App) {
    app.spawn((
        Camera::orthographic(5.0, 0.1, 100.0).unwrap(),
        Transform::from_xyz(0.0, 10.0, 0.0).looking_at(Vec3::ZERO, Vec3::NEG_Z),
    ));
}

#[test]
fn alpha_mask_cuts_the_gpu_frame_where_alpha_is_low() {
    // GPU only: the disk is drawn, the quad's corners are not, and what is drawn is opaque.
    let Some(mut gpu) = gpu_app(128, 128) else {
        return;
    };
    masked_quad(&mut gpu);
    let frame = gpu.render().unwrap().clone();
    let at = |x: usize, y: usize| {
        (
            frame.depth()[y * 128 + x],
            &frame.color()[(y * 128 + x) * 4..][..4],
        )
    };
    let (center_depth, center) = at(64, 64);
    assert!(
        center_depth < 1.0 && center[3] == 255,
        "{center_depth} {center:?}"
    );
    // 4 of 5 world units are the quad: pixel 20 is inside it, near its corner (r ≈ 0.9 R).
    assert_eq!(at(20, 20).0, 1.0, "the quad's corner is masked out");
    let covered = frame.depth().iter().filter(|&&d| d < 1.0).count();
    // A disk of radius ≈ R/2 = 1 world unit ≈ 25.6 px: π r² ≈ 2060 pixels.
    assert!((1500..2700).contains(&covered), "{covered} pixels covered");
}

#[test]
fn alpha_mask_agrees() {
    // Needs the CPU side of AlphaMode::Mask (Rasterization's alpha test), being written in main.
    let Some((cpu, gpu)) = both(128, 128, masked_quad) else {
        return;
    };
    let d = assert_covered_close("alpha_mask", &cpu, &gpu);
    let share = d.coverage_mismatch as f64 / d.total as f64;
    if share > 0.005 {
        let where_ = dump("alpha_mask_coverage", &cpu, &gpu);
        panic!(
            "alpha_mask: {} of {} covered pixels drawn by one backend only; {where_}",
            d.coverage_mismatch, d.total
        );
    }
}

/// A quad in the XY plane facing +Z, `[x0, x1] × [y0, y1]` at depth `z`.
fn xy_quad(x0: f32, y0: f32, x1: f32, y1: f32, z: f32) -> Mesh {
    let p = vec![
        Vec3::new(x0, y0, z),
        Vec3::new(x1, y0, z),
        Vec3::new(x1, y1, z),
        Vec3::new(x0, y1, z),
    ];
    Mesh::new(p, vec![0, 1, 2, 0, 2, 3]).unwrap()
}

/// Blend colors (linear): the back quad, and the two translucent quads over it.
const BACK: Vec3 = Vec3::new(0.2, 0.8, 0.2);
const NEAR_RED: Vec4 = Vec4::new(1.0, 0.0, 0.0, 0.6);
const FAR_BLUE: Vec4 = Vec4::new(0.0, 0.0, 1.0, 0.6);

/// An orthographic camera looking down −Z at an opaque green quad, a translucent blue one
/// in front of it and a translucent red one in front of that, overlapping in the middle; a
/// small opaque white quad in front of everything covers part of the overlap. The red one is
/// spawned first, so draw order is front to back: only the back-to-front sort composites
/// it right. 1 world unit = 10 pixels on the 160 × 120 frame.
fn blend_scene(app: &mut App) {
    app.spawn((
        Camera::orthographic(12.0, 0.5, 100.0).unwrap(),
        Transform::IDENTITY,
    ));
    let quad = |app: &mut App, mesh: Mesh, material: Material| {
        let mesh = app.add_mesh(mesh);
        let m = app.add_material(material);
        app.spawn((Mesh3d(mesh), MeshMaterial(m), Transform::IDENTITY));
    };
    let blend = |c: Vec4| Material {
        alpha_mode: AlphaMode::Blend,
        ..Material::unlit(c)
    };
    quad(app, xy_quad(-5.0, -3.0, 3.0, 3.0, -5.0), blend(NEAR_RED));
    quad(app, xy_quad(-3.0, -4.0, 5.0, 4.0, -7.0), blend(FAR_BLUE));
    quad(
        app,
        xy_quad(-7.0, -5.0, 7.0, 5.0, -10.0),
        Material::unlit(BACK.extend(1.0)),
    );
    quad(
        app,
        xy_quad(1.0, 1.0, 2.0, 2.0, -3.0),
        Material::unlit(Vec4::ONE),
    );
}

/// "Over", linear: `src·a + dst·(1 − a)`.
fn over(dst: Vec3, src: Vec4) -> Vec3 {
    src.truncate() * src.w + dst * (1.0 - src.w)
}

fn srgb_byte(c: f32) -> u8 {
    let c = c.clamp(0.0, 1.0);
    let s = if c <= 0.003_130_8 {
        12.92 * c
    } else {
        1.055 * c.powf(1.0 / 2.4) - 0.055
    };
    (s * 255.0).round() as u8
}

#[test]
fn alpha_blend_composites_back_to_front_on_the_gpu() {
    // GPU only, against the "over" operator written out.
    let Some(mut gpu) = gpu_app(160, 120) else {
        return;
    };
    blend_scene(&mut gpu);
    let frame = gpu.render().unwrap().clone();
    let pixel = |wx: f32, wy: f32| {
        let (x, y) = ((wx * 10.0 + 80.0) as usize, (60.0 - wy * 10.0) as usize);
        let i = y * 160 + x;
        (frame.depth()[i], frame.color()[i * 4..][..4].to_vec())
    };
    let expect = |c: Vec3| [c.x, c.y, c.z].map(srgb_byte).to_vec();
    let right = over(over(BACK, FAR_BLUE), NEAR_RED);
    let wrong = over(over(BACK, NEAR_RED), FAR_BLUE);
    let (depth, overlap) = pixel(0.25, -1.25);
    for (k, want) in expect(right).into_iter().enumerate() {
        assert!(
            overlap[k].abs_diff(want) <= 2,
            "overlap {overlap:?}, want {right} (the wrong order gives {wrong})"
        );
    }
    assert_eq!(
        overlap[3], 255,
        "alpha: a + dst.a·(1 − a) over an opaque quad is 1"
    );
    // Blended quads do not write depth: the overlap keeps the back quad's depth.
    assert_eq!(depth, pixel(6.5, 4.5).0);
    // The opaque quad in front hides both.
    assert_eq!(pixel(1.5, 1.5).1, vec![255; 4]);
    // Blue alone, red alone.
    assert_eq!(pixel(4.0, -3.5).1[..3], expect(over(BACK, FAR_BLUE))[..]);
    assert_eq!(pixel(-4.5, 2.5).1[..3], expect(over(BACK, NEAR_RED))[..]);
}

#[test]
fn alpha_blend_agrees() {
    // Needs the CPU side of AlphaMode::Blend (the blend pass), being written in main. The
    // overlap's color depends on the order: compositing red under blue fails by ~90/255.
    let Some((cpu, gpu)) = both(160, 120, blend_scene) else {
        return;
    };
    assert_covered_close("alpha_blend", &cpu, &gpu);
}

#[test]
fn gpu_points_and_lines_are_one_pixel_wide() {
    // GPU only (tests/lines.rs compares line pixels with the CPU): an orthographic camera mapping
    // 1 world unit to 1 pixel; points at pixel centers and a horizontal segment along a row
    // of pixel centers.
    let Some(mut gpu) = gpu_app(64, 32) else {
        return;
    };
    gpu.spawn((
        Camera::orthographic(32.0, 0.5, 100.0).unwrap(),
        Transform::IDENTITY,
    ));
    // Pixel (px, py)'s center in world units.
    let at = |px: f32, py: f32| Vec3::new(px + 0.5 - 32.0, 16.0 - (py + 0.5), -5.0);
    let points = Mesh::points(
        vec![at(3.0, 4.0), at(40.0, 20.0), at(63.0, 31.0)],
        &[0, 1, 2],
    )
    .unwrap();
    let line = Mesh::lines(vec![at(10.0, 10.0), at(30.0, 10.0)], &[0, 1]).unwrap();
    for (mesh, color) in [
        (points, Vec4::new(1.0, 0.0, 0.0, 1.0)),
        (line, Vec4::new(0.0, 1.0, 0.0, 1.0)),
    ] {
        let mesh = gpu.add_mesh(mesh);
        let m = gpu.add_material(Material::unlit(color));
        gpu.spawn((Mesh3d(mesh), MeshMaterial(m), Transform::IDENTITY));
    }
    let frame = gpu.render().unwrap().clone();
    let lit: Vec<(usize, usize, u8, u8)> = frame
        .color()
        .chunks(4)
        .enumerate()
        .filter(|(_, p)| p[..3] != [0, 0, 0])
        .map(|(i, p)| (i % 64, i / 64, p[0], p[1]))
        .collect();
    let red: Vec<_> = lit
        .iter()
        .filter(|p| p.2 == 255)
        .map(|p| (p.0, p.1))
        .collect();
    assert_eq!(red, [(3, 4), (40, 20), (63, 31)]);
    let green: Vec<_> = lit
        .iter()
        .filter(|p| p.3 == 255)
        .map(|p| (p.0, p.1))
        .collect();
    assert!(green.iter().all(|p| p.1 == 10), "{green:?}");
    assert!((19..=21).contains(&green.len()), "{green:?}");
    assert_eq!(lit.len(), red.len() + green.len());
}

/// Where a device cannot copy depth textures into buffers (OpenGL), the backend reads each
/// frame's depth back through a color target holding its bits. That path, forced on this
/// device, gives the same depth bits and colors as the direct copy, at 1×, 4× (where the
/// backend has it) and 2×2 supersampling, and after a resize.
#[test]
fn depth_read_through_color_is_the_copied_depth() {
    use limner::engine::Antialiasing;
    use limner::systems::gpu::{GpuPipeline, context::GpuContext};
    let Some(mut direct) = gpu_app(96, 64) else {
        return;
    };
    let context = GpuContext::new().unwrap().reading_depth_through_color();
    // wgpu's OpenGL backend has no 4× multisampling here (a typed error, gfx-rs/wgpu#6084).
    let multisamples = context.renders_bindable_multisampled();
    let mut through_color = limner::engine::App::new(96, 64).unwrap();
    through_color.add_plugin(GpuPipeline::with_context(context));
    for (k, aa) in [
        Antialiasing::default(),
        Antialiasing::msaa(4).unwrap(),
        Antialiasing::ssaa(2).unwrap(),
    ]
    .into_iter()
    .enumerate()
    {
        if aa.samples() > 1 && !multisamples {
            continue;
        }
        for app in [&mut direct, &mut through_color] {
            if k == 0 {
                limner::scenes::spinning_cube(app).unwrap();
            }
            app.set_antialiasing(aa);
            if k == 2 {
                app.resize(80, 50).unwrap();
            }
            app.update(0.4).unwrap();
        }
        let a = direct.render().unwrap().clone();
        let b = through_color.render().unwrap().clone();
        let bits = |f: &Frame| f.depth().iter().map(|d| d.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&a), bits(&b), "{aa:?}");
        assert_eq!(a.color(), b.color(), "{aa:?}");
        let drawn = a.depth().iter().filter(|&&d| d < 1.0).count();
        assert!(drawn > a.depth().len() / 10, "{aa:?}: {drawn}");
    }
}
