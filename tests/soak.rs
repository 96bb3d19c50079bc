//! Long runs on the CPU backend: heap allocations per frame counted by a counting global
//! allocator (this test binary's own), and 10 000 frames of a scene that changes every
//! frame with its live heap and resident memory flat.
//!
//! The tests share the allocator's counters, so they take [`ALONE`] and run one at a time.
//! `LIMNER_SOAK_FRAMES` changes the long run's frame count (default 10 000).

use limner::prelude::*;
use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicI64, AtomicU64, Ordering::Relaxed};

/// Counts allocations (and reallocations) and the bytes live, over all threads.
struct Counting;

static ALLOCATIONS: AtomicU64 = AtomicU64::new(0);
static LIVE_BYTES: AtomicI64 = AtomicI64::new(0);

// SAFETY: every method forwards to `System` with the caller's arguments unchanged; the
// counters are atomics and never allocate.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Relaxed);
        LIVE_BYTES.fetch_add(layout.size() as i64, Relaxed);
        // SAFETY: the caller's contract for `alloc` is `System.alloc`'s.
        unsafe { System.alloc(layout) }
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Relaxed);
        LIVE_BYTES.fetch_add(layout.size() as i64, Relaxed);
        // SAFETY: as for `alloc`.
        unsafe { System.alloc_zeroed(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        LIVE_BYTES.fetch_sub(layout.size() as i64, Relaxed);
        // SAFETY: `ptr` came from this allocator, that is from `System`, with `layout`.
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Relaxed);
        LIVE_BYTES.fetch_add(new_size as i64 - layout.size() as i64, Relaxed);
        // SAFETY: as for `dealloc`; `new_size` is the caller's, valid for `layout`'s align.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static ALLOCATOR: Counting = Counting;

static ALONE: std::sync::Mutex<()> = std::sync::Mutex::new(());

fn alone() -> std::sync::MutexGuard<'static, ()> {
    ALONE
        .lock()
        .unwrap_or_else(std::sync::PoisonError::into_inner)
}

/// Resident set size in bytes from /proc (Linux); `None` elsewhere.
fn resident_bytes() -> Option<u64> {
    let statm = std::fs::read_to_string("/proc/self/statm").ok()?;
    let pages: u64 = statm.split_whitespace().nth(1)?.parse().ok()?;
    Some(pages * 4096)
}

/// What the soak scenes hold.
struct Scene {
    camera: Entity,
    light: Entity,
    spinner: Entity,
    sphere_mesh: Handle<Mesh>,
}

/// A small scene that touches every stage: a textured spinning cube, an orbiting sphere, a
/// blended quad, a line mesh, a ground; a spot light with a (small) shadow map, a
/// directional light with three cascades and a shadowed point light; a 32 × 24 target.
fn build(app: &mut App) -> Scene {
    let checker = app.add_texture(Texture::checker(4, 4, [220; 4], [30, 60, 120, 255]).unwrap());
    let cube = app.add_mesh(shapes::cube(1.0).unwrap());
    let cube_material = app.add_material(Material {
        base_color_texture: Some(checker.into()),
        ..Material::default()
    });
    let spinner = app.spawn((
        Mesh3d(cube),
        MeshMaterial(cube_material),
        Transform::from_xyz(0.0, 0.8, 0.0),
        Spin {
            axis: Vec3::Y,
            speed: 1.3,
        },
    ));
    let sphere_mesh = app.add_mesh(shapes::uv_sphere(0.4, 12, 8).unwrap());
    app.spawn((
        Mesh3d(sphere_mesh),
        Transform::from_xyz(1.5, 0.5, 0.0),
        Orbit {
            center: Vec3::new(0.0, 0.5, 0.0),
            radius: 1.5,
            speed: 0.9,
            phase: 0.0,
        },
    ));
    let glass = app.add_material(Material {
        base_color: Vec4::new(0.3, 0.6, 0.9, 0.5),
        alpha_mode: AlphaMode::Blend,
        double_sided: true,
        ..Material::default()
    });
    let quad = app.add_mesh(shapes::plane(1.0, 1.0).unwrap());
    app.spawn((
        Mesh3d(quad),
        MeshMaterial(glass),
        Transform::from_xyz(0.0, 1.0, 1.2).with_rotation(Quat::from_rotation_x(1.2)),
    ));
    let line = app.add_mesh(
        Mesh::lines(
            vec![Vec3::new(-1.0, 0.1, 1.0), Vec3::new(1.0, 1.5, -1.0)],
            &[0, 1],
        )
        .unwrap(),
    );
    app.spawn((Mesh3d(line), Transform::IDENTITY));
    let ground = app.add_mesh(shapes::plane(6.0, 6.0).unwrap());
    app.spawn((Mesh3d(ground), Transform::IDENTITY));
    let light = app.spawn((
        Light::spot(6.0, 12.0, 0.6, 0.8).with_shadows(ShadowSettings::with_map_size(32)),
        Transform::from_xyz(0.0, 4.0, 0.5).looking_at(Vec3::ZERO, Vec3::Y),
    ));
    // Every kind of shadow: the spot's map, the directional light's cascades (fitted to
    // the camera every frame) and a point light's six faces.
    let cascaded = ShadowSettings {
        cascades: 3,
        ..ShadowSettings::with_map_size(32)
    };
    app.spawn((
        Light::directional(0.4).with_shadows(cascaded),
        Transform::IDENTITY.looking_to(Vec3::new(0.3, -1.0, -0.2), Vec3::Y),
    ));
    app.spawn((
        Light::point(3.0, 8.0).with_shadows(ShadowSettings::with_map_size(16)),
        Transform::from_xyz(-1.5, 2.0, 1.0),
    ));
    let camera = app.spawn((
        Camera::perspective(0.9, 0.1, 50.0).unwrap(),
        Transform::from_xyz(0.0, 2.5, 5.0).looking_at(Vec3::new(0.0, 0.5, 0.0), Vec3::Y),
    ));
    Scene {
        camera,
        light,
        spinner,
        sphere_mesh,
    }
}

fn frames() -> u64 {
    std::env::var("LIMNER_SOAK_FRAMES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(10_000)
}

/// Allocations during each of `frames` frames of `app` (the clock advancing, so the spin
/// and orbit move: the same scene, in motion).
fn allocations_per_frame(app: &mut App, frames: usize) -> Vec<u64> {
    (0..frames)
        .map(|_| {
            let before = ALLOCATIONS.load(Relaxed);
            app.update(1.0 / 60.0).unwrap();
            app.render().unwrap();
            ALLOCATIONS.load(Relaxed) - before
        })
        .collect()
}

/// Frames after which rayon's injector (crossbeam-deque) allocates its next 63-slot block:
/// each frame hands its work to the pool once (`WorkerPool::run_on_worker`), from outside it.
const INJECTOR_BLOCK: u64 = 63;

#[test]
fn an_unchanging_scene_allocates_nothing_per_frame_after_warm_up() {
    let _alone = alone();
    for threads in [1, 2] {
        for profiling in [false, true] {
            let mut app = limner::cpu_app(32, 24).unwrap();
            app.set_threads(threads).unwrap();
            app.set_profiling(profiling);
            build(&mut app);
            // Warm-up: buffers reach their sizes, the profiler's ring fills.
            let capacity = 8;
            app.set_profile_capacity(capacity);
            allocations_per_frame(&mut app, 2 * capacity + 8);
            let frames = 4 * INJECTOR_BLOCK as usize;
            let counts = allocations_per_frame(&mut app, frames);
            let total: u64 = counts.iter().sum();
            let context = format!("{threads} threads, profiling {profiling}: {counts:?}");
            // Nothing of limner's, profiled or not (the profiler builds each frame's profile
            // in the vectors of the one its history drops): only the injector's block, once
            // per 63 frames.
            assert!(
                total <= (frames as u64).div_ceil(INJECTOR_BLOCK),
                "{context}"
            );
            assert!(counts.iter().all(|&n| n <= 1), "{context}");
        }
    }
}

#[test]
fn ten_thousand_changing_frames_keep_memory_flat() {
    let _alone = alone();
    let frames = frames();
    let mut app = limner::cpu_app(32, 24).unwrap();
    app.set_threads(2).unwrap();
    app.set_profile_capacity(16);
    let scene = build(&mut app);
    let cube = app.add_mesh(shapes::cube(0.3).unwrap());
    let red = app.add_material(Material::from_color(Vec4::new(0.9, 0.1, 0.1, 1.0)));
    let mut spawned: std::collections::VecDeque<Entity> = Default::default();
    let mut measured = None;
    // Warm-up: one whole turn of the camera (2π / 0.01 ≈ 629 frames), which the directional
    // light's cascades follow, so every buffer has met its largest size.
    let warm_up = 700.min(frames / 2);
    for frame in 0..frames {
        let t = frame as f32 * 0.01;
        let world = app.world_mut();
        // Every frame: the camera moves, the light's intensity changes.
        *world.get_mut::<Transform>(scene.camera).unwrap() =
            Transform::from_xyz(5.0 * t.sin(), 2.5, 5.0 * t.cos())
                .looking_at(Vec3::new(0.0, 0.5, 0.0), Vec3::Y);
        world.get_mut::<Light>(scene.light).unwrap().intensity = 4.0 + 2.0 * t.sin();
        // Every 3rd frame an entity is spawned, parented to the spinner every other time;
        // once eight are alive the oldest goes.
        if frame % 3 == 0 {
            let mut e = world.spawn((
                Mesh3d(cube),
                MeshMaterial(red),
                Transform::from_xyz((frame % 7) as f32 * 0.3 - 1.0, 0.2, 0.8),
            ));
            if frame % 6 == 0 {
                e.insert(ChildOf(scene.spinner));
            }
            spawned.push_back(e.id());
            if spawned.len() > 8 {
                let old = spawned.pop_front().unwrap();
                world.despawn(old);
            }
        }
        // Every 50th frame the sphere's mesh is replaced (another resolution).
        if frame % 50 == 0 {
            let segments = 8 + (frame / 50 % 4) as u32 * 2;
            let mesh = shapes::uv_sphere(0.4, segments, segments / 2 + 2).unwrap();
            world
                .resource_mut::<Assets<Mesh>>()
                .replace(scene.sphere_mesh, mesh);
        }
        // Every 100th frame the light's shadows go off or come back.
        if frame % 100 == 0 {
            let mut light = world.get_mut::<Light>(scene.light).unwrap();
            light.shadows = match light.shadows {
                Some(_) => None,
                None => Some(ShadowSettings::with_map_size(32)),
            };
        }
        app.update(1.0 / 60.0).unwrap();
        app.render()
            .unwrap_or_else(|e| panic!("frame {frame}: {e}"));
        if frame == warm_up {
            measured = Some((LIVE_BYTES.load(Relaxed), resident_bytes()));
        }
    }
    let (live_before, rss_before) = measured.expect("warm-up inside the run");
    let (live_after, rss_after) = (LIVE_BYTES.load(Relaxed), resident_bytes());
    println!(
        "soak: {frames} frames; live heap {live_before} -> {live_after} bytes, resident {rss_before:?} -> {rss_after:?}"
    );
    // The live heap after warm-up holds the same scene: only the spawned entities' churn
    // (at most eight alive) and the mesh sizes differ. 64 KiB is far below what one
    // leaked buffer per frame would add over the run.
    assert!(
        (live_after - live_before).abs() <= 64 << 10,
        "live heap went from {live_before} to {live_after} bytes"
    );
    if let (Some(b), Some(a)) = (rss_before, rss_after) {
        assert!(
            a <= b + (2 << 20),
            "resident memory grew from {b} to {a} bytes"
        );
    }
}
