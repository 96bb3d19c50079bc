//! Random worlds, changing between frames: entities spawned and despawned, mesh assets
//! replaced (degenerate ones too), hierarchies re-parented, cameras and lights (shadow
//! casters included) added and removed, extreme but finite transforms. Every frame renders
//! or fails with a `LimnerError`, never a panic, on both backends; the CPU backend gives
//! the same bytes (or the same error) at 1 and 2 worker threads.
//!
//! `PROPTEST_CASES` raises the case count (CI: [`CASES`]).

mod common;

use limner::prelude::*;
use proptest::prelude::*;

/// Cases in CI: each builds three apps (CPU at 1 and 2 threads, GPU) and renders up to a
/// dozen frames at 24 × 16.
const CASES: u32 = 24;

/// The meshes a case can use.
#[derive(Debug, Clone, Copy)]
enum Shape {
    Cube,
    Sphere,
    /// Every vertex on one line: only zero-area triangles.
    Collinear,
    /// Three identical vertices.
    Collapsed,
    /// No vertices at all.
    Empty,
    /// A triangle with coordinates of ±1e30.
    Huge,
    Lines,
    Points,
}

fn mesh(shape: Shape) -> Mesh {
    let v = |x, y, z| Vec3::new(x, y, z);
    match shape {
        Shape::Cube => shapes::cube(1.0).unwrap(),
        Shape::Sphere => shapes::uv_sphere(0.5, 8, 6).unwrap(),
        Shape::Collinear => Mesh::new(
            vec![v(0.0, 0.0, 0.0), v(1.0, 1.0, 1.0), v(2.0, 2.0, 2.0)],
            vec![0, 1, 2, 2, 1, 0],
        )
        .unwrap(),
        Shape::Collapsed => Mesh::new(vec![v(0.5, 0.5, 0.5); 3], vec![0, 1, 2]).unwrap(),
        Shape::Empty => Mesh::new(vec![], vec![]).unwrap(),
        Shape::Huge => Mesh::new(
            vec![v(-1e30, 0.0, 0.0), v(1e30, 0.0, 0.0), v(0.0, 1e30, -1e30)],
            vec![0, 1, 2],
        )
        .unwrap(),
        Shape::Lines => Mesh::lines(vec![v(-1.0, 0.0, 0.0), v(1.0, 0.5, 0.0)], &[0, 1]).unwrap(),
        Shape::Points => Mesh::points(vec![v(0.0, 0.0, 0.0), v(0.2, 0.3, 0.1)], &[0, 1]).unwrap(),
    }
}

fn shape() -> impl Strategy<Value = Shape> {
    prop_oneof![
        Just(Shape::Cube),
        Just(Shape::Sphere),
        Just(Shape::Collinear),
        Just(Shape::Collapsed),
        Just(Shape::Empty),
        Just(Shape::Huge),
        Just(Shape::Lines),
        Just(Shape::Points),
    ]
}

/// Coordinates from the ordinary to the extreme (all finite).
fn coordinate() -> impl Strategy<Value = f32> {
    prop_oneof![
        4 => -4.0f32..4.0,
        1 => prop_oneof![Just(1e-30f32), Just(-1e-30), Just(1e18), Just(-1e18), Just(3e38), Just(0.0)],
    ]
}

fn scale() -> impl Strategy<Value = f32> {
    prop_oneof![
        4 => 0.2f32..2.0,
        1 => prop_oneof![Just(0.0f32), Just(1e-30), Just(1e30), Just(-1.0)],
    ]
}

fn transform() -> impl Strategy<Value = Transform> {
    (
        [coordinate(), coordinate(), coordinate()],
        scale(),
        -3.2f32..3.2,
    )
        .prop_map(|([x, y, z], s, angle)| {
            Transform::from_xyz(x, y, z)
                .with_scale(Vec3::splat(s))
                .with_rotation(Quat::from_rotation_y(angle))
        })
}

/// One change to the world (indices pick among what exists, modulo its count).
#[derive(Debug, Clone)]
enum Op {
    Spawn(Shape, Transform, bool),
    Despawn(usize),
    ReplaceMesh(usize, Shape),
    Reparent(usize, Option<usize>),
    Move(usize, Transform),
    AddCamera(Transform, bool),
    RemoveCamera(usize),
    AddLight(u8, Transform, bool),
    RemoveLight(usize),
    Render,
}

fn op() -> impl Strategy<Value = Op> {
    prop_oneof![
        3 => (shape(), transform(), any::<bool>()).prop_map(|(s, t, m)| Op::Spawn(s, t, m)),
        1 => any::<usize>().prop_map(Op::Despawn),
        1 => (any::<usize>(), shape()).prop_map(|(i, s)| Op::ReplaceMesh(i, s)),
        1 => (any::<usize>(), proptest::option::of(any::<usize>())).prop_map(|(c, p)| Op::Reparent(c, p)),
        1 => (any::<usize>(), transform()).prop_map(|(i, t)| Op::Move(i, t)),
        1 => (transform(), any::<bool>()).prop_map(|(t, o)| Op::AddCamera(t, o)),
        1 => any::<usize>().prop_map(Op::RemoveCamera),
        1 => (0u8..3, transform(), any::<bool>()).prop_map(|(k, t, s)| Op::AddLight(k, t, s)),
        1 => any::<usize>().prop_map(Op::RemoveLight),
        2 => Just(Op::Render),
    ]
}

/// What a frame gave: its bytes, or the error's text.
type Outcome = Result<Vec<u8>, String>;

/// Plays `ops` on `app` (a camera is there from the start); one outcome per render.
fn play(app: &mut App, ops: &[Op]) -> Vec<Outcome> {
    let blend = app.add_material(Material {
        base_color: Vec4::new(0.2, 0.7, 0.3, 0.5),
        alpha_mode: AlphaMode::Blend,
        ..Material::default()
    });
    app.spawn((
        Camera::perspective(0.9, 0.1, 100.0).unwrap(),
        Transform::from_xyz(0.0, 1.0, 6.0).looking_at(Vec3::ZERO, Vec3::Y),
    ));
    let (mut entities, mut meshes, mut cameras, mut lights) =
        (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    let mut outcomes = Vec::new();
    let pick = |v: &Vec<Entity>, i: usize| (!v.is_empty()).then(|| v[i % v.len()]);
    for op in ops.iter().chain([&Op::Render]) {
        // Despawning a parent despawns its children too.
        let world = app.world();
        entities.retain(|&e| world.get_entity(e).is_ok());
        match op {
            Op::Spawn(s, t, blended) => {
                let handle = app.add_mesh(mesh(*s));
                meshes.push(handle);
                let e = app.spawn((Mesh3d(handle), *t));
                if *blended {
                    app.world_mut().entity_mut(e).insert(MeshMaterial(blend));
                }
                entities.push(e);
            }
            Op::Despawn(i) => {
                if let Some(e) = pick(&entities, *i) {
                    entities.retain(|&x| x != e);
                    app.world_mut().despawn(e);
                }
            }
            Op::ReplaceMesh(i, s) => {
                if !meshes.is_empty() {
                    let handle = meshes[i % meshes.len()];
                    app.world_mut()
                        .resource_mut::<Assets<Mesh>>()
                        .replace(handle, mesh(*s));
                }
            }
            Op::Reparent(c, p) => {
                if let Some(child) = pick(&entities, *c) {
                    let parent = p.and_then(|p| pick(&entities, p)).filter(|&p| p != child);
                    let world = app.world_mut();
                    match parent {
                        // A parent that is the child's own descendant would make a cycle,
                        // which bevy's hierarchy cannot hold: only re-parent to others.
                        Some(parent) if !is_descendant(world, parent, child) => {
                            world.entity_mut(child).insert(ChildOf(parent));
                        }
                        _ => {
                            world.entity_mut(child).remove::<ChildOf>();
                        }
                    }
                }
            }
            Op::Move(i, t) => {
                if let Some(e) = pick(&entities, *i)
                    && let Some(mut at) = app.world_mut().get_mut::<Transform>(e)
                {
                    *at = *t;
                }
            }
            Op::AddCamera(t, orthographic) => {
                let camera = if *orthographic {
                    Camera::orthographic(3.0, 0.1, 50.0).unwrap()
                } else {
                    Camera::perspective(1.1, 0.05, 80.0).unwrap()
                };
                cameras.push(app.spawn((camera, *t)));
            }
            Op::RemoveCamera(i) => {
                if let Some(e) = pick(&cameras, *i) {
                    cameras.retain(|&x| x != e);
                    app.world_mut().despawn(e);
                }
            }
            Op::AddLight(kind, t, shadows) => {
                let mut light = match kind {
                    0 => Light::directional(0.8),
                    1 => Light::point(5.0, 20.0),
                    _ => Light::spot(5.0, 20.0, 0.4, 0.7),
                };
                if *shadows {
                    light = light.with_shadows(ShadowSettings::with_map_size(16));
                }
                lights.push(app.spawn((light, *t)));
            }
            Op::RemoveLight(i) => {
                if let Some(e) = pick(&lights, *i) {
                    lights.retain(|&x| x != e);
                    app.world_mut().despawn(e);
                }
            }
            Op::Render => {
                app.update(0.05).unwrap();
                outcomes.push(
                    app.render()
                        .map(|f| f.color().to_vec())
                        .map_err(|e| e.to_string()),
                );
            }
        }
    }
    outcomes
}

fn describe(o: &Outcome) -> String {
    match o {
        Ok(bytes) => format!("a frame of {} bytes", bytes.len()),
        Err(e) => e.clone(),
    }
}

fn is_descendant(world: &bevy_ecs::world::World, node: Entity, ancestor: Entity) -> bool {
    let mut at = node;
    for _ in 0..64 {
        match world.get::<ChildOf>(at) {
            Some(parent) if parent.parent() == ancestor => return true,
            Some(parent) => at = parent.parent(),
            None => return false,
        }
    }
    true
}

proptest! {
    #![proptest_config(ProptestConfig {
        cases: std::env::var("PROPTEST_CASES").ok().and_then(|v| v.parse().ok()).unwrap_or(CASES),
        ..ProptestConfig::default()
    })]

    #[test]
    fn random_changing_worlds_render_or_fail_cleanly(ops in proptest::collection::vec(op(), 1..40)) {
        let cpu = |threads| {
            let mut app = limner::cpu_app(24, 16).unwrap();
            app.set_threads(threads).unwrap();
            play(&mut app, &ops)
        };
        let (one, two) = (cpu(1), cpu(2));
        for (frame, (a, b)) in one.iter().zip(&two).enumerate() {
            prop_assert!(a == b, "frame {} differs between 1 and 2 threads: {} vs {}",
                frame, describe(a), describe(b));
        }
        if let Some(mut gpu) = common::gpu::gpu_app(24, 16) {
            let frames = play(&mut gpu, &ops);
            prop_assert_eq!(frames.len(), one.len());
        }
    }
}
