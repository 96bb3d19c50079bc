//! The profiler: per-system timings, stage rollups, counters with analytic answers, and the
//! reports (trace JSON, CSV, plot, table) and the `limner profile` command.

mod common;

use common::*;
use limner::prelude::*;
/// A user system with a fixed amount of work (no clock: the tests check where its time
/// is recorded, not how long it took).
fn user_work() {
    let mut sum = 0u64;
    for i in 0..200_000u64 {
        sum = sum.wrapping_add(std::hint::black_box(i * i));
    }
    std::hint::black_box(sum);
}

/// Taken by the tests that load the machine, so that they do not run at the same time.
static MACHINE: std::sync::Mutex<()> = std::sync::Mutex::new(());

fn exclusive() -> std::sync::MutexGuard<'static, ()> {
    MACHINE
        .lock()
        .unwrap_or_else(std::sync::PoisonError::into_inner)
}

/// The spinning cube at 64 × 48 without its shadows: its shadow maps (1024² and 2048²,
/// independent of the frame size) would make the tiny frame's stages cost more than the
/// user systems these tests measure against them.
fn small_scene() -> App {
    let mut app = limner::cpu_app(64, 48).unwrap();
    limner::scenes::spinning_cube(&mut app).unwrap();
    let world = app.world_mut();
    for mut light in world.query::<&mut Light>().iter_mut(world) {
        light.shadows = None;
    }
    app
}

#[test]
fn a_user_system_shows_in_its_own_row_inside_its_stage() {
    let _alone = exclusive();
    let mut app = small_scene();
    app.add_systems(Stage::Shading, user_work);
    for _ in 0..6 {
        app.update(1.0 / 30.0).unwrap();
        app.render().unwrap();
    }
    let profile = app.profile();
    let user = profile
        .system("user_work")
        .expect("the user system is profiled");
    assert_eq!(user.count, 6);
    // The built-in shading system ran in the same stage and has its own row.
    let shade = profile.system("shade_pixels").unwrap();
    assert_eq!(shade.count, 6);
    // "shading" names the shading module's system.
    assert_eq!(profile.system("shading").unwrap().count, 6);
    assert_eq!(profile.stage(Stage::Shading).count, 6);
    // Frame by frame: the user system's span lies inside the Shading stage, after
    // shade_pixels ended, and outside every other stage's span.
    let index = |name: &str| {
        profile
            .systems()
            .iter()
            .position(|s| s.short_name == name)
            .unwrap() as u32
    };
    let (user_i, shade_i) = (index("user_work"), index("shade_pixels"));
    for f in profile.frames() {
        let sample = |i: u32| f.systems.iter().find(|s| s.system == i).unwrap();
        let (b, sh) = (sample(user_i), sample(shade_i));
        assert!(
            sh.start_ns + sh.duration_ns <= b.start_ns,
            "user systems run after the stage's own"
        );
        for stage in Stage::ALL {
            let st = f.stages[stage as usize];
            let (s0, s1) = (st.start_ns, st.start_ns + st.span_ns);
            let (b0, b1) = (b.start_ns, b.start_ns + b.duration_ns);
            if stage == Stage::Shading {
                assert!(
                    s0 <= b0 && b1 <= s1,
                    "frame {}: the user system is part of the Shading span",
                    f.frame
                );
            } else if st.start_ns != 0 {
                assert!(
                    s1 <= b0 || b1 <= s0,
                    "frame {}: {stage:?} overlaps the user system",
                    f.frame
                );
            }
        }
        // The stages run one after the other, so per frame their spans add up to at most
        // the frame total.
        let stages: u64 = f.stages.iter().map(|s| s.span_ns).sum();
        assert!(
            stages <= f.total_ns,
            "frame {}: stages {stages} > total {}",
            f.frame,
            f.total_ns
        );
    }
    let share = profile.system("user_work").unwrap().share;
    assert!(share > 0.0 && share <= 1.0, "{share}");
    // Every engine system and the user's appear in the table.
    let table = profile.table();
    for name in [
        "spin",
        "propagate_transforms",
        "cull_to_frustum",
        "project_triangles",
        "rasterize",
        "shade_pixels",
        "blend_transparent",
        "encode_frame",
        "user_work",
        "frame",
    ] {
        assert!(table.contains(name), "{name} missing from\n{table}");
    }
}

#[test]
fn counters_of_a_cube_seen_face_on() {
    // Orthographic view 2 units high on 64×64 pixels; a unit cube face-on: its front face
    // covers x, z ∈ [−0.5, 0.5] → pixels 16..48 in both directions, 32 × 32 = 1024.
    let mut app = limner::cpu_app(64, 64).unwrap();
    app.spawn((
        Camera::orthographic(2.0, 0.1, 100.0).unwrap(),
        Transform::from_xyz(0.0, 0.0, 10.0),
    ));
    let cube = app.add_mesh(shapes::cube(1.0).unwrap());
    let white = unlit(&mut app, 1.0, 1.0, 1.0);
    app.spawn((Mesh3d(cube), MeshMaterial(white), Transform::IDENTITY));
    app.spawn((
        Mesh3d(cube),
        MeshMaterial(white),
        Transform::from_xyz(0.0, 0.0, 20.0),
    )); // behind the camera
    app.render().unwrap();
    let s = app.stats();
    assert_eq!((s.entities_submitted, s.entities_culled), (2, 1));
    assert_eq!(s.triangles_in, 12);
    assert_eq!(s.triangles_backface_culled, 2); // the face turned away
    assert_eq!(s.triangles_degenerate, 8); // the four side faces, edge-on
    assert_eq!(s.triangles_rasterized, 2);
    assert_eq!(s.triangles_clipped, 0);
    assert_eq!(
        (s.fragments_tested, s.fragments_passed, s.pixels_shaded),
        (1024, 1024, 1024)
    );
    assert_eq!(s.overdraw(), 1.0);
    assert_eq!(s.texture_samples, 0);
    let stats = app
        .world()
        .resource::<limner::engine::FrameStats>()
        .0
        .clone()
        .unwrap();
    assert_eq!(stats.counters, s);
}

#[test]
fn counters_of_a_cube_seen_corner_on() {
    // Seen along the diagonal (1, 1, 1) three faces show (6 triangles) and three face away.
    // The silhouette is a hexagon; count the pixel centers inside it independently.
    let (n, extent) = (96u32, 3.0f32);
    let mut app = limner::cpu_app(n, n).unwrap();
    let eye = Vec3::splat(10.0);
    let camera = Transform::from_translation(eye).looking_at(Vec3::ZERO, Vec3::Y);
    app.spawn((Camera::orthographic(extent, 0.1, 100.0).unwrap(), camera));
    let cube = app.add_mesh(shapes::cube(1.3).unwrap());
    let white = unlit(&mut app, 1.0, 1.0, 1.0);
    app.spawn((Mesh3d(cube), MeshMaterial(white), Transform::IDENTITY));
    app.render().unwrap();
    let s = app.stats();
    assert_eq!(s.triangles_in, 12);
    assert_eq!(s.triangles_backface_culled, 6);
    assert_eq!(s.triangles_rasterized, 6);

    // Screen axes of the camera: right = up × back, up = back × right.
    let back = eye.normalize();
    let right = Vec3::Y.cross(back).normalize();
    let up = back.cross(right);
    let to_pixel = |p: Vec3| {
        let scale = n as f32 / extent;
        Vec2::new(
            n as f32 / 2.0 + p.dot(right) * scale,
            n as f32 / 2.0 - p.dot(up) * scale,
        )
    };
    // The hexagon: the six corners that are not the nearest or farthest, in angular order.
    let h = 0.65;
    let mut hull: Vec<Vec2> = [
        (1, 1, -1),
        (1, -1, -1),
        (1, -1, 1),
        (-1, -1, 1),
        (-1, 1, 1),
        (-1, 1, -1),
    ]
    .iter()
    .map(|&(x, y, z)| to_pixel(Vec3::new(x as f32, y as f32, z as f32) * h))
    .collect();
    let c = Vec2::splat(n as f32 / 2.0);
    hull.sort_by(|a, b| (*a - c).to_angle().total_cmp(&(*b - c).to_angle()));
    let inside = |p: Vec2| {
        (0..6).all(|i| {
            let (a, b) = (hull[i], hull[(i + 1) % 6]);
            (b - a).perp_dot(p - a) > 0.0
        })
    };
    let expected = (0..n * n)
        .filter(|i| inside(Vec2::new((i % n) as f32 + 0.5, (i / n) as f32 + 0.5)))
        .count();
    assert_eq!(s.fragments_tested as usize, expected);
    assert_eq!(s.pixels_shaded as usize, expected);
}

#[test]
fn overdraw_and_texture_samples() {
    let mut app = limner::cpu_app(32, 32).unwrap();
    top_down_ortho(&mut app, 2.0);
    let texture = app.add_texture(Texture::checker(2, 2, [255; 4], [0, 0, 0, 255]).unwrap());
    let textured = app.add_material(Material {
        base_color_texture: Some(texture.into()),
        ..Material::unlit(Vec4::ONE)
    });
    let plane = app.add_mesh(shapes::plane(2.0, 2.0).unwrap());
    let small = app.add_mesh(shapes::plane(1.0, 1.0).unwrap());
    // Drawn far to near, so both are depth-tested and pass where they overlap.
    app.spawn((Mesh3d(plane), MeshMaterial(textured), Transform::IDENTITY));
    app.spawn((
        Mesh3d(small),
        MeshMaterial(textured),
        Transform::from_xyz(0.0, 1.0, 0.0),
    ));
    app.render().unwrap();
    let s = app.stats();
    assert_eq!(s.fragments_tested, 32 * 32 + 16 * 16);
    assert_eq!(s.pixels_shaded, 32 * 32);
    assert!((s.overdraw() - 1.25).abs() < 1e-12);
    assert_eq!(s.texture_samples, 4 * 32 * 32); // bilinear: four texels per pixel
}

#[test]
fn trace_json_has_every_system_in_every_frame_and_worker_tracks() {
    let _alone = exclusive();
    // Big enough that both workers get rows to do.
    let mut app = limner::cpu_app(640, 480).unwrap();
    limner::scenes::spinning_cube(&mut app).unwrap();
    app.set_threads(2).unwrap();
    app.add_systems(Stage::Output, user_work);
    let frames = 3;
    for _ in 0..frames {
        app.update(0.1).unwrap();
        app.render().unwrap();
    }
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR"));
    let path = dir.join("profile_trace.json");
    app.profile().write_chrome_trace(&path).unwrap();
    let trace: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    let events = trace["traceEvents"].as_array().unwrap();
    let systems = app.profile().systems().to_vec();
    assert!(systems.len() >= 10);
    let recorded: Vec<u64> = app.profile().frames().map(|f| f.frame).collect();
    assert_eq!(recorded.len(), frames);
    for frame in &recorded {
        for info in &systems {
            let spans: Vec<_> = events
                .iter()
                .filter(|e| {
                    e["cat"] == "system"
                        && e["args"]["frame"] == *frame
                        && e["args"]["system"] == info.name.as_str()
                })
                .collect();
            assert_eq!(spans.len(), 1, "frame {frame}, system {}", info.name);
            let e = spans[0];
            assert_eq!(e["ph"], "X");
            assert!(e["ts"].as_f64().unwrap() > 0.0 && e["dur"].as_f64().unwrap() >= 0.0);
        }
    }
    // Thread-name metadata for every track used, and worker tasks on the limner worker threads.
    let name_of = |tid: &serde_json::Value| {
        events
            .iter()
            .find(|e| e["ph"] == "M" && e["name"] == "thread_name" && e["tid"] == *tid)
            .map(|e| e["args"]["name"].as_str().unwrap().to_string())
    };
    let mut workers = std::collections::BTreeSet::new();
    for e in events
        .iter()
        .filter(|e| e["ph"] == "X" && e["cat"] != "frame" && e["cat"] != "stage")
    {
        let name = name_of(&e["tid"]).expect("every track is named");
        if e["cat"] == "task" {
            assert!(name.starts_with("limner-worker-"), "{name}");
            workers.insert(name);
        }
    }
    assert_eq!(
        workers.len(),
        2,
        "both workers of the 2-thread pool have a track: {workers:?}"
    );
    let busy = app.profile().workers(Stage::Rasterization);
    assert!(
        !busy.is_empty()
            && busy
                .iter()
                .all(|(name, s)| name.starts_with("limner-worker-") && s.count > 0)
    );
}

#[test]
fn csv_and_plot() {
    let mut app = small_scene();
    for _ in 0..4 {
        app.update(0.1).unwrap();
        app.render().unwrap();
    }
    let profile = app.profile();
    let csv = profile.csv();
    let mut lines = csv.lines();
    assert_eq!(
        lines.next(),
        Some("frame,kind,stage,name,thread,start_ms,duration_ms")
    );
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    assert!(rows.iter().all(|r| r.len() == 7));
    let count = |kind: &str| rows.iter().filter(|r| r[1] == kind).count();
    assert_eq!(count("frame"), 4);
    assert_eq!(count("system"), 4 * profile.systems().len());
    assert_eq!(count("stage"), 4 * 8);
    let expected_tasks: usize = profile.frames().map(|f| f.tasks.len()).sum();
    assert_eq!(count("task"), expected_tasks);

    let plot = profile.plot();
    assert_eq!(plot.dimensions(), (1200, 600));
    // The stages that took time show in their legend colors.
    let has = |rgb: [u8; 3]| plot.pixels().any(|p| p.0[..3] == rgb);
    assert!(has([221, 132, 82]) && has([129, 114, 179]) && has([147, 120, 96]));
    let path = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("profile_plot.png");
    profile.write_plot(&path).unwrap();
    assert_eq!(image::open(&path).unwrap().width(), 1200);
}

#[test]
fn profiling_can_be_turned_off_and_the_ring_is_bounded() {
    let mut app = small_scene();
    app.set_profile_capacity(3);
    for _ in 0..5 {
        app.render().unwrap();
    }
    assert_eq!(app.profile().frames().len(), 3);
    assert_eq!(app.profile().frames().next().unwrap().frame, 2);
    app.set_profiling(false);
    app.render().unwrap();
    assert_eq!(app.profile().frames().last().unwrap().frame, 4);
}

#[test]
fn the_profile_command_prints_the_table_and_writes_reports() {
    let _alone = exclusive();
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("profile_cli");
    std::fs::create_dir_all(&dir).unwrap();
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_limner"))
        .args([
            "profile",
            "--scene",
            "spheres",
            "--triangles",
            "10000",
            "--frames",
            "4",
            "--size",
            "160x90",
        ])
        .arg("--trace")
        .arg(dir.join("t.json"))
        .arg("--csv")
        .arg(dir.join("t.csv"))
        .arg("--plot")
        .arg(dir.join("p.png"))
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{stdout}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(
        stdout.contains("shade_pixels") && stdout.contains("(4 frames)"),
        "{stdout}"
    );
    assert!(stdout.contains("10000 triangles in"), "{stdout}");
    for f in ["t.json", "t.csv", "p.png"] {
        assert!(dir.join(f).metadata().unwrap().len() > 100, "{f}");
    }
    let bad = std::process::Command::new(env!("CARGO_BIN_EXE_limner"))
        .args(["profile", "--scene", "nope", "--frames", "1"])
        .output()
        .unwrap();
    assert!(!bad.status.success());
    assert!(String::from_utf8_lossy(&bad.stderr).contains("scene"));
}
