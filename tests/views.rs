//! Views: a camera with a texture target renders before the frame, into its texture, and
//! the frame's draws sample that texture. The frame must show exactly the picture the
//! first camera renders on its own.

mod common;

use limner::prelude::*;

const SIZE: u32 = 64;

/// A few unlit triangles around x = 20 (one behind the other), seen by an orthographic
/// camera looking down −Z.
fn inner_scene(app: &mut App) -> Camera {
    let colors = [
        Vec4::new(0.9, 0.2, 0.1, 1.0),
        Vec4::new(0.1, 0.8, 0.3, 1.0),
        Vec4::new(0.2, 0.3, 0.95, 1.0),
    ];
    for (i, color) in colors.into_iter().enumerate() {
        let k = i as f32;
        let mesh = Mesh::new(
            vec![
                Vec3::new(19.2 + 0.3 * k, -0.8 + 0.5 * k, -k),
                Vec3::new(20.7, -0.6 + 0.4 * k, -k),
                Vec3::new(19.9 - 0.2 * k, 0.9 - 0.1 * k, -k),
            ],
            vec![0, 1, 2],
        )
        .unwrap();
        let mesh = app.add_mesh(mesh);
        let material = app.add_material(Material {
            double_sided: true,
            ..Material::unlit(color)
        });
        app.spawn((Mesh3d(mesh), MeshMaterial(material), Transform::IDENTITY));
    }
    Camera::orthographic(2.0, 0.1, 20.0)
        .unwrap()
        .with_clear_color(Vec4::new(0.05, 0.05, 0.1, 1.0))
}

fn inner_camera_transform() -> Transform {
    Transform::from_xyz(20.0, 0.0, 5.0).looking_at(Vec3::new(20.0, 0.0, 0.0), Vec3::Y)
}

/// The inner scene rendered into a texture by one camera, and a quad at the origin showing
/// that texture texel for pixel to the frame's camera.
fn monitor_scene(app: &mut App) -> Handle<Texture> {
    let camera = inner_scene(app);
    let blank = vec![0u8; (SIZE * SIZE * 4) as usize];
    let screen = Texture::from_rgba8(SIZE, SIZE, &blank, ColorSpace::Srgb)
        .unwrap()
        .with_sampler(Sampler {
            wrap_u: WrapMode::ClampToEdge,
            wrap_v: WrapMode::ClampToEdge,
            filter: FilterMode::Nearest,
            ..Sampler::default()
        });
    let screen = app.add_texture(screen);
    app.spawn((
        camera.with_target(CameraTarget::Texture(screen)),
        inner_camera_transform(),
    ));
    // The quad covers the frame camera's view exactly, uv (0, 0) at the top left.
    let quad = Mesh::new(
        vec![
            Vec3::new(-1.0, 1.0, 0.0),
            Vec3::new(1.0, 1.0, 0.0),
            Vec3::new(1.0, -1.0, 0.0),
            Vec3::new(-1.0, -1.0, 0.0),
        ],
        vec![0, 2, 1, 0, 3, 2],
    )
    .unwrap()
    .with_uvs(vec![
        Vec2::new(0.0, 0.0),
        Vec2::new(1.0, 0.0),
        Vec2::new(1.0, 1.0),
        Vec2::new(0.0, 1.0),
    ])
    .unwrap();
    let quad = app.add_mesh(quad);
    let material = app.add_material(Material {
        base_color_texture: Some(screen.into()),
        double_sided: true,
        ..Material::unlit(Vec4::ONE)
    });
    app.spawn((Mesh3d(quad), MeshMaterial(material), Transform::IDENTITY));
    app.spawn((
        Camera::orthographic(2.0, 0.1, 20.0).unwrap(),
        Transform::from_xyz(0.0, 0.0, 5.0).looking_at(Vec3::ZERO, Vec3::Y),
    ));
    screen
}

#[test]
fn a_texture_target_shows_the_first_cameras_picture_in_the_frame() {
    let mut alone = limner::cpu_app(SIZE, SIZE).unwrap();
    let camera = inner_scene(&mut alone);
    alone.spawn((camera, inner_camera_transform()));
    let reference = alone.render().unwrap().clone();

    let mut app = limner::cpu_app(SIZE, SIZE).unwrap();
    let screen = monitor_scene(&mut app);
    let frame = app.render().unwrap().clone();
    let texture = app
        .world()
        .resource::<Assets<Texture>>()
        .get(screen)
        .unwrap();
    let texels: Vec<u8> = texture.texels().iter().flatten().copied().collect();
    assert!(
        texels == reference.color(),
        "the texture holds the first camera's picture"
    );
    let differing = reference
        .color()
        .chunks(4)
        .zip(frame.color().chunks(4))
        .filter(|(a, b)| a != b)
        .count();
    assert_eq!(
        differing, 0,
        "pixels of the frame that differ from the first camera's"
    );
    // Both views were rendered, the texture's first: their counters add up.
    let views = app.view_stats();
    assert_eq!(views.len(), 2);
    assert_eq!(views[0].target, CameraTarget::Texture(screen));
    assert_eq!(views[1].target, CameraTarget::Frame);
    assert_eq!(views[0].stats.triangles_rasterized, 3);
    assert_eq!(views[1].stats.triangles_rasterized, 2);
    assert!(views.iter().all(|v| v.camera.is_some() && v.time_ns > 0));
    assert_eq!(app.stats().triangles_rasterized, 3 + 2);
}

#[test]
fn a_missing_target_texture_is_a_typed_error() {
    let mut app = limner::cpu_app(SIZE, SIZE).unwrap();
    let camera = inner_scene(&mut app);
    let dangling = Handle::<Texture>::from_index(99);
    app.spawn((
        camera.with_target(CameraTarget::Texture(dangling)),
        inner_camera_transform(),
    ));
    app.spawn((
        Camera::orthographic(2.0, 0.1, 20.0).unwrap(),
        Transform::from_xyz(0.0, 0.0, 5.0),
    ));
    let err = app.render().unwrap_err();
    assert!(
        matches!(
            err,
            LimnerError::MissingAsset {
                kind: "texture",
                ..
            }
        ),
        "{err}"
    );
}

#[cfg(feature = "gpu")]
#[test]
fn cpu_and_gpu_agree_on_a_texture_target() {
    let Some((cpu, gpu)) = common::gpu::both(SIZE, SIZE, |app| {
        monitor_scene(app);
    }) else {
        return;
    };
    common::gpu::assert_close("texture_target", &cpu, &gpu);
    // The GPU frame shows the inner scene, not the blank texture.
    let lit = gpu
        .color()
        .chunks(4)
        .filter(|p| p[0] > 100 || p[1] > 100 || p[2] > 100);
    assert!(lit.count() > 100, "the GPU frame shows the inner scene");
}

/// The monitor scene and a spot light casting shadows (a 128² map): one shadow view in
/// each camera's pass that sees it. Returns the target texture and the light.
fn shadowed_monitor_scene(app: &mut App) -> (Handle<Texture>, Entity) {
    let screen = monitor_scene(app);
    let shadows = ShadowSettings {
        map_size: 128,
        ..ShadowSettings::default()
    };
    let light = app.spawn((
        Light::spot(5.0, 20.0, 0.6, 0.7).with_shadows(shadows),
        Transform::from_xyz(0.0, 0.0, 4.0).looking_at(Vec3::ZERO, Vec3::Y),
    ));
    (screen, light)
}

#[test]
fn the_profiler_records_every_view_pass_and_every_shadow_view() {
    let mut app = limner::cpu_app(SIZE, SIZE).unwrap();
    let (screen, light) = shadowed_monitor_scene(&mut app);
    for _ in 0..3 {
        app.render().unwrap();
    }
    let profile = app.profile();
    let systems = profile.systems().to_vec();
    let last = profile.frames().last().unwrap().clone();
    let views = app.view_stats();
    assert_eq!(last.views.len(), 2);
    for (profiled, view) in last.views.iter().zip(views) {
        assert_eq!(profiled.camera, view.camera);
        assert_eq!(profiled.target, view.target);
        assert_eq!(profiled.counters, view.stats);
    }
    assert_eq!(last.views[0].target, CameraTarget::Texture(screen));
    // The view stages' systems ran once per pass, Modeling's and Transform's once.
    let runs = |name: &str, view: u32| {
        last.systems
            .iter()
            .filter(|s| systems[s.system as usize].short_name == name && s.view == view)
            .count()
    };
    for name in [
        "cull_to_frustum",
        "rasterize",
        "shade_pixels",
        "encode_frame",
    ] {
        assert_eq!((runs(name, 0), runs(name, 1)), (1, 1), "{name}");
    }
    assert_eq!(
        (
            runs("propagate_transforms", 0),
            runs("propagate_transforms", 1)
        ),
        (1, 0)
    );
    // A frame's stage rollup is the sum of its passes'.
    for stage in Stage::ALL {
        let sum: u64 = last
            .views
            .iter()
            .map(|v| v.stages[stage as usize].span_ns)
            .sum();
        assert_eq!(last.stages[stage as usize].span_ns, sum, "{stage:?}");
    }
    // Each pass's shadow view: the light, its map, what was drawn into it, and work timed.
    for (pass, view) in last.views.iter().enumerate() {
        let [shadow] = view.shadow_views.as_slice() else {
            panic!("pass {pass}: {:?}", view.shadow_views);
        };
        assert_eq!((shadow.light, shadow.size), (light, 128));
        assert_eq!(shadow.triangles, view.counters.shadow_triangles);
        assert_eq!(shadow.fragments, view.counters.shadow_fragments);
        assert_eq!(
            shadow.fragments_passed,
            view.counters.shadow_fragments_passed
        );
        assert!(shadow.triangles > 0 && shadow.fragments > 0);
        assert!(shadow.fragments_passed > 0 && shadow.fragments_passed <= shadow.fragments);
        assert_eq!(
            shadow.timing,
            limner::engine::pipeline::ShadowTiming::Workers
        );
        assert!(shadow.projection_ns > 0 && shadow.rasterization_ns > 0);
        assert!(
            last.tasks
                .iter()
                .any(|t| t.view == pass as u32 && t.shadow_view == Some(0))
        );
    }
    // The reports show the views.
    let table = profile.views_table();
    assert!(table.contains("view 0: camera") && table.contains("-> texture"));
    assert!(table.contains("view 1: camera") && table.contains("-> frame"));
    assert_eq!(table.matches("shadow 0: light").count(), 2, "{table}");
    let csv = profile.csv();
    assert_eq!(csv.lines().filter(|l| l.contains(",view,")).count(), 2 * 3);
}

/// The same on the GPU backend: each pass's shadow view reports the casters' triangles, the
/// texels its occlusion query counted (as many as the CPU pipeline writes for the same
/// scene: `tests/shadows.rs` holds the two to the rasterizers' rounding), and its times:
/// preparing the casters, and the depth pass on the device's timestamps where the adapter
/// has them (lavapipe does), else the CPU time recording it.
#[cfg(feature = "gpu")]
#[test]
fn the_gpu_backend_profiles_every_shadow_view() {
    use limner::engine::pipeline::ShadowTiming;
    let Some(mut gpu) = common::gpu::gpu_app(SIZE, SIZE) else {
        return;
    };
    let mut cpu = limner::cpu_app(SIZE, SIZE).unwrap();
    shadowed_monitor_scene(&mut cpu);
    let (screen, light) = shadowed_monitor_scene(&mut gpu);
    for _ in 0..3 {
        cpu.render().unwrap();
        gpu.render().unwrap();
    }
    let last = |app: &App| app.profile().frames().last().unwrap().clone();
    let (c, g) = (last(&cpu), last(&gpu));
    assert_eq!(g.views.len(), 2);
    assert_eq!(g.views[0].target, CameraTarget::Texture(screen));
    let mut frame_total = 0;
    for (pass, (c_view, view)) in c.views.iter().zip(&g.views).enumerate() {
        let [shadow] = view.shadow_views.as_slice() else {
            panic!("pass {pass}: {:?}", view.shadow_views);
        };
        let [c_shadow] = c_view.shadow_views.as_slice() else {
            panic!("CPU pass {pass}: {:?}", c_view.shadow_views);
        };
        assert_eq!((shadow.light, shadow.size), (light, 128));
        assert_eq!(shadow.triangles, view.counters.shadow_triangles);
        assert_eq!(
            shadow.fragments_passed,
            view.counters.shadow_fragments_passed
        );
        assert!(
            shadow.triangles > 0 && shadow.fragments_passed > 0,
            "{shadow:?}"
        );
        // The monitor quad in the spot light's cone, nothing in front of it: the same
        // texels on both backends.
        assert_eq!(
            shadow.fragments_passed, c_shadow.fragments_passed,
            "pass {pass}"
        );
        assert_eq!((shadow.fragments, view.counters.shadow_fragments), (0, 0));
        assert_ne!(shadow.timing, ShadowTiming::Workers);
        assert!(
            shadow.projection_ns > 0 && shadow.rasterization_ns > 0,
            "{shadow:?}"
        );
        frame_total += shadow.fragments_passed;
    }
    assert_eq!(g.counters.shadow_fragments_passed, frame_total);
    let table = gpu.profile().views_table();
    assert_eq!(table.matches("shadow 0: light").count(), 2, "{table}");
    assert!(table.contains("(GPU shadow views:"), "{table}");
}
