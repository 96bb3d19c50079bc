//! Morph targets: vertex positions at a weight, animated weights, errors, and the same
//! coverage on both backends.

mod common;

use limner::prelude::*;
use limner::testing;

/// A 2×2 unlit square seen from above (4 world units on 64×64 pixels) with one target
/// that moves each vertex outwards in x by its own x (at weight 1 the square is 4 wide).
fn morphing_square(app: &mut App, weight: f32) -> Entity {
    let base = shapes::plane(2.0, 2.0).unwrap();
    let widen = MorphTarget {
        positions: base
            .positions()
            .iter()
            .map(|p| Vec3::new(p.x, 0.0, 0.0))
            .collect(),
        normals: Vec::new(),
    };
    let square = app.spawn_object(base, Material::unlit(Vec4::ONE), Transform::IDENTITY);
    app.add_morph_targets(square, vec![widen], vec![weight])
        .unwrap();
    app.spawn((
        Camera::orthographic(4.0, 0.1, 100.0).unwrap(),
        Transform::from_xyz(0.0, 10.0, 0.0).looking_at(Vec3::ZERO, Vec3::NEG_Z),
    ));
    square
}

fn drawn_positions(app: &App, e: Entity) -> Vec<Vec3> {
    let handle = app.world().get::<Mesh3d>(e).unwrap().0;
    app.world()
        .resource::<Assets<Mesh>>()
        .get(handle)
        .unwrap()
        .positions()
        .to_vec()
}

#[test]
fn a_target_at_weight_half_moves_vertices_half_way() {
    let mut app = testing::test_app(64, 64).unwrap();
    let square = morphing_square(&mut app, 0.5);
    app.render().unwrap();
    let base = shapes::plane(2.0, 2.0).unwrap();
    for (got, p) in drawn_positions(&app, square).iter().zip(base.positions()) {
        assert_eq!(*got, Vec3::new(p.x * 1.5, p.y, p.z));
    }
    // 3 × 2 world units of the 4 × 4 view: 48 × 32 pixels.
    assert_eq!(testing::covered_pixels(app.frame()), 48 * 32);
}

#[test]
fn animated_weights_follow_their_track() {
    let mut app = testing::test_app(64, 64).unwrap();
    let square = morphing_square(&mut app, 0.0);
    let clip = Clip::new().morph_weight(0, Track::new([(0.0, 0.0), (2.0, 1.0)]));
    app.world_mut()
        .entity_mut(square)
        .insert(Animator::new(Layer::new(clip)));
    app.update(1.0).unwrap();
    app.render().unwrap();
    assert_eq!(
        app.world().get::<MorphWeights>(square).unwrap().0,
        vec![0.5]
    );
    let xs: Vec<f32> = drawn_positions(&app, square)
        .iter()
        .map(|p| p.x.abs())
        .collect();
    assert!(xs.iter().all(|&x| x == 1.5), "{xs:?}");
}

#[test]
fn targets_of_the_wrong_length_are_refused() {
    let mut app = testing::test_app(8, 8).unwrap();
    let e = app.spawn_object(
        shapes::plane(1.0, 1.0).unwrap(),
        Material::default(),
        Transform::IDENTITY,
    );
    let short = MorphTarget {
        positions: vec![Vec3::ZERO; 3],
        normals: Vec::new(),
    };
    assert!(app.add_morph_targets(e, vec![short], vec![1.0]).is_err());
    let nan = MorphTarget {
        positions: vec![Vec3::NAN; 4],
        normals: Vec::new(),
    };
    assert!(app.add_morph_targets(e, vec![nan], vec![1.0]).is_err());
    let no_mesh = app.spawn(Transform::IDENTITY);
    assert!(
        app.add_morph_targets(no_mesh, Vec::new(), Vec::new())
            .is_err()
    );
}

#[cfg(feature = "gpu")]
#[test]
fn both_backends_draw_the_morphed_mesh() {
    let Some((cpu, gpu)) = common::gpu::both(64, 64, |app| {
        morphing_square(app, 0.5);
    }) else {
        return;
    };
    assert_eq!(testing::covered_pixels(&gpu), 48 * 32);
    common::gpu::assert_close("morph_half", &cpu, &gpu);
}
