//! The testing kit outside a test: render a scene and a deliberately changed one (the cube
//! moved a little), compare them as a golden test would, and write what a failing test
//! leaves behind. Writes `testing_demo.png`, `testing_demo_changed.png` and
//! `testing_demo_diff.png` (and the three side by side, `testing_demo_sheet.png`) into
//! the current directory and prints the measurements. See
//! `tests/testing_demo.rs` for the same scene as tests. `--fast` is accepted (it is
//! already fast).
//!
//! `cargo run --example testing_demo`

use limner::prelude::*;
use limner::testing::{self, Comparison, Tolerance};

/// The scene of `tests/testing_demo.rs`, with the cube at `x`.
fn render(x: f32) -> limner::Result<Frame> {
    let mut app = testing::test_app(160, 120)?;
    let red = Material::from_color(Vec4::new(0.8, 0.1, 0.1, 1.0));
    app.spawn_object(shapes::cube(1.0)?, red, Transform::from_xyz(x, 0.5, 0.0));
    let gray = Material::from_color(Vec4::new(0.5, 0.5, 0.5, 1.0));
    app.spawn_object(shapes::plane(6.0, 6.0)?, gray, Transform::IDENTITY);
    app.spawn_sun(Light::directional(1.0), Vec3::new(0.5, -1.0, -0.7));
    app.spawn_camera_looking_at(Vec3::new(0.0, 1.5, 4.0), Vec3::new(0.0, 0.5, 0.0), 45.0)?;
    Ok(app.render()?.clone())
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let (expected, actual) = (render(0.0)?, render(0.05)?);
    expected.save_png("testing_demo.png")?;
    actual.save_png("testing_demo_changed.png")?;
    let tolerance = Tolerance::pixels_over(2, 0.001);
    let mut comparison =
        Comparison::measure((&actual).into(), (&expected).into()).ok_or("sizes differ")?;
    println!("{}", comparison.summary());
    for verdict in comparison.check(&tolerance, (&actual).into(), (&expected).into()) {
        println!("{verdict}");
    }
    let diff = testing::difference_image((&actual).into(), (&expected).into(), |_| true);
    testing::write_png("testing_demo_diff.png".as_ref(), (&diff).into())?;
    let three = [
        "testing_demo.png",
        "testing_demo_changed.png",
        "testing_demo_diff.png",
    ]
    .map(std::path::PathBuf::from);
    limner::output::contact_sheet(&three, "testing_demo_sheet.png", Some(3), 160)?;
    println!(
        "wrote {}, {}, {} and testing_demo_sheet.png (the three side by side)",
        three[0].display(),
        three[1].display(),
        three[2].display()
    );
    Ok(())
}
