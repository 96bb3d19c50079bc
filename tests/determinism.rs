//! The same scene renders byte-identical frames whatever the number of worker threads.

use limner::prelude::*;

fn render_frames(threads: usize) -> Vec<(Vec<u8>, Vec<f32>)> {
    render_frames_with(threads, SystemExecution::Sequential)
}

fn render_frames_with(threads: usize, execution: SystemExecution) -> Vec<(Vec<u8>, Vec<f32>)> {
    let mut app = limner::cpu_app(320, 240).unwrap();
    app.set_threads(threads).unwrap();
    app.set_system_execution(execution);
    limner::scenes::spinning_cube(&mut app).unwrap();
    let mut frames = Vec::new();
    for _ in 0..4 {
        app.update(0.25).unwrap();
        let frame = app.render().unwrap();
        frames.push((frame.color().to_vec(), frame.depth().to_vec()));
    }
    frames
}

#[test]
fn one_and_two_threads_give_identical_bytes() {
    let one = render_frames(1);
    let two = render_frames(2);
    let four = render_frames(4);
    for (i, ((a, b), c)) in one.iter().zip(&two).zip(&four).enumerate() {
        assert!(
            a.0 == b.0 && a.0 == c.0,
            "frame {i}: color differs between thread counts"
        );
        let bits = |d: &[f32]| d.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
        assert!(
            bits(&a.1) == bits(&b.1) && bits(&a.1) == bits(&c.1),
            "frame {i}: depth differs"
        );
    }
    // The animation moves: consecutive frames differ, and something was drawn.
    assert_ne!(one[0].0, one[1].0);
    assert!(one[0].1.iter().any(|&d| d < 1.0));
}

#[test]
fn sequential_and_parallel_systems_give_identical_frames() {
    let sequential = render_frames_with(2, SystemExecution::Sequential);
    let parallel = render_frames_with(2, SystemExecution::Parallel);
    assert!(sequential == parallel, "frames differ between executors");
}

#[test]
fn rendering_twice_without_time_passing_gives_the_same_frame() {
    let mut app = limner::cpu_app(160, 120).unwrap();
    limner::scenes::spinning_cube(&mut app).unwrap();
    app.update(0.5).unwrap();
    let first = app.render().unwrap().clone();
    let second = app.render().unwrap().clone();
    assert_eq!(first, second);
    assert_eq!(app.world().resource::<Time>().frame(), 2);
}

/// The entities of the history test.
struct HistoryScene {
    camera: Entity,
    sphere: Entity,
    glass: Entity,
}

/// A lit sphere, a translucent square away from it (drawn by the blend pass over the
/// background) and a perspective camera.
fn history_scene(app: &mut App) -> HistoryScene {
    let camera = app.spawn((
        Camera::perspective(0.8, 0.1, 50.0).unwrap(),
        Transform::from_xyz(0.0, 0.0, 8.0),
    ));
    app.spawn((
        Light::directional(1.0),
        Transform::IDENTITY.looking_to(Vec3::new(-0.3, -0.5, -1.0), Vec3::Y),
    ));
    let sphere_mesh = app.add_mesh(shapes::uv_sphere(1.0, 24, 12).unwrap());
    let lit = app.add_material(Material::default());
    let sphere = app.spawn((Mesh3d(sphere_mesh), MeshMaterial(lit), Transform::IDENTITY));
    let square = app.add_mesh(shapes::regular_polygon(4, 0.6).unwrap());
    let glass = app.add_material(Material {
        alpha_mode: AlphaMode::Blend,
        ..Material::unlit(Vec4::new(0.9, 0.3, 0.1, 0.5))
    });
    let glass = app.spawn((Mesh3d(square), MeshMaterial(glass), Transform::IDENTITY));
    HistoryScene {
        camera,
        sphere,
        glass,
    }
}

/// Step `k` of the history: the sphere grows, shrinks and moves, the square wanders (and in
/// the last step leaves the view: no blended draw at all), the clear color and the frame
/// size change.
fn pose(app: &mut App, scene: &HistoryScene, k: usize) {
    let (x, scale) = [
        (0.0, 2.5),
        (-2.0, 0.5),
        (2.5, 1.0),
        (0.5, 1.5),
        (-1.0, 0.8),
        (0.3, 1.0),
    ][k];
    let size = if k == 3 { (96, 160) } else { (160, 120) };
    app.resize(size.0, size.1).unwrap();
    let world = app.world_mut();
    *world.get_mut::<Transform>(scene.sphere).unwrap() =
        Transform::from_xyz(x, 0.2 * k as f32, 0.0).with_scale(Vec3::splat(scale));
    *world.get_mut::<Transform>(scene.glass).unwrap() = Transform::from_xyz(
        2.0 - k as f32 + 100.0 * (k / 5) as f32,
        1.5 - 0.4 * k as f32,
        1.0,
    );
    world.get_mut::<Camera>(scene.camera).unwrap().clear_color = if k >= 2 {
        Vec4::new(0.1, 0.2, 0.3, 1.0)
    } else {
        Vec4::new(0.0, 0.0, 0.0, 1.0)
    };
}

#[test]
fn a_frame_does_not_depend_on_what_earlier_frames_drew() {
    // Each frame only clears and encodes what the last one touched; the result must equal
    // rendering the same state in a fresh app.
    let mut app = limner::cpu_app(160, 120).unwrap();
    let scene = history_scene(&mut app);
    for k in 0..6 {
        pose(&mut app, &scene, k);
        let seen = app.render().unwrap().clone();
        let mut fresh = limner::cpu_app(160, 120).unwrap();
        let fresh_scene = history_scene(&mut fresh);
        pose(&mut fresh, &fresh_scene, k);
        let expected = fresh.render().unwrap();
        assert_eq!(
            (seen.width(), seen.height()),
            (expected.width(), expected.height())
        );
        assert!(seen.color() == expected.color(), "step {k}: color differs");
        let bits = |d: &[f32]| d.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
        assert!(
            bits(seen.depth()) == bits(expected.depth()),
            "step {k}: depth differs"
        );
        // Both shapes are on screen: the sphere's depth and the square's orange tint.
        assert!(seen.depth().iter().any(|&d| d < 1.0), "step {k}");
        let tinted = seen
            .color()
            .chunks(4)
            .filter(|p| i32::from(p[0]) > i32::from(p[2]) + 40)
            .count();
        if k < 5 {
            assert!(tinted > 20, "step {k}: square not drawn ({tinted} pixels)");
        } else {
            assert_eq!(tinted, 0, "step {k}: the square left the view");
        }
    }
}
