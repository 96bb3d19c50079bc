//! Memory per frame is constant after warm-up: 1000 frames of the benchmark scene (camera
//! moving every frame) must not grow the process's resident memory or the stages' buffers.
//! Alone in its own test binary so that no other test allocates meanwhile.

use limner::engine::pipeline::{ProjectedGeometry, VisibilityBuffer};

/// Resident set size in bytes from /proc (Linux); `None` elsewhere.
fn resident_bytes() -> Option<u64> {
    let statm = std::fs::read_to_string("/proc/self/statm").ok()?;
    let pages: u64 = statm.split_whitespace().nth(1)?.parse().ok()?;
    Some(pages * 4096)
}

#[test]
fn a_thousand_frames_allocate_nothing_new_after_warm_up() {
    let mut app = limner::cpu_app(192, 108).unwrap();
    let built = limner::scenes::spheres(&mut app, 10_000).unwrap();
    let animated = limner::scenes::Animated::Spheres {
        camera: built.camera,
    };
    let capacities = |app: &limner::engine::App| {
        let g = app.world().resource::<ProjectedGeometry>();
        let v = app.world().resource::<VisibilityBuffer>();
        [
            g.triangles.capacity(),
            g.sources.capacity(),
            g.world_positions.capacity(),
            v.depth_capacity(),
        ]
    };
    // Warm-up: the camera path's largest triangle counts come early; buffers settle, and
    // the profiler's ring of profiles fills (after that each new profile reuses the
    // vectors of the one it replaces).
    app.set_profile_capacity(60);
    for frame in 0..100 {
        animated.advance(&mut app, frame).unwrap();
        app.render().unwrap();
    }
    let (before, caps) = (resident_bytes(), capacities(&app));
    for frame in 100..1100 {
        animated.advance(&mut app, frame).unwrap();
        app.render().unwrap();
    }
    let after = resident_bytes();
    assert_eq!(capacities(&app), caps, "stage buffers grew");
    if let (Some(b), Some(a)) = (before, after) {
        // Allow allocator noise of 1 MiB.
        assert!(
            a <= b + (1 << 20),
            "resident memory grew from {b} to {a} bytes"
        );
    }
}
