//! How a user tests a scene with limner's testing kit: written with nothing but the public
//! API (`limner::prelude` and `limner::testing`), each test under 30 lines. Copy this file.

use limner::prelude::*;
use limner::testing::{self, Tolerance, assert_golden};

/// A red cube on a gray floor, lit from the upper left, seen from the front.
fn scene() -> limner::Result<(App, Entity)> {
    let mut app = testing::test_app(160, 120)?;
    let red = Material::from_color(Vec4::new(0.8, 0.1, 0.1, 1.0));
    let cube = app.spawn_object(shapes::cube(1.0)?, red, Transform::from_xyz(0.0, 0.5, 0.0));
    let gray = Material::from_color(Vec4::new(0.5, 0.5, 0.5, 1.0));
    app.spawn_object(shapes::plane(6.0, 6.0)?, gray, Transform::IDENTITY);
    app.spawn_sun(Light::directional(1.0), Vec3::new(0.5, -1.0, -0.7));
    app.spawn_camera_looking_at(Vec3::new(0.0, 1.5, 4.0), Vec3::new(0.0, 0.5, 0.0), 45.0)?;
    Ok((app, cube))
}

#[test]
fn the_scene_matches_its_golden_image() -> limner::Result<()> {
    let (mut app, _) = scene()?;
    let frame = app.render()?;
    // Bless (write) the reference once with LIMNER_BLESS=1 and commit it.
    assert_golden(
        frame,
        "tests/golden/testing_demo.png",
        Tolerance::pixels_over(2, 0.001),
    );
    Ok(())
}

#[test]
fn the_cube_is_centered_and_red() -> limner::Result<()> {
    let (mut app, cube) = scene()?;
    let bounds = testing::entity_bounds(&mut app, cube)?.expect("the cube is on screen");
    let (x, _) = bounds.center();
    assert!(
        (x - 80.0).abs() <= 2.0,
        "cube centered horizontally: {bounds:?}"
    );
    assert!(bounds.width() > 20 && bounds.width() < 80, "{bounds:?}");
    let [r, g, b, _] = testing::color_at(app.frame(), x as u32, bounds.min_y + 4)?;
    assert!(r > 2 * g && r > 2 * b, "red on top: {r} {g} {b}");
    Ok(())
}

#[test]
fn back_faces_are_culled_and_nothing_is_clipped() -> limner::Result<()> {
    let (mut app, _) = scene()?;
    app.render()?;
    let stats = app.stats();
    assert_eq!(stats.entities_culled, 0);
    assert_eq!(stats.triangles_clipped, 0);
    assert!(stats.triangles_backface_culled >= 4, "{stats:?}");
    Ok(())
}
