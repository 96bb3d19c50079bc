//! The testing kit's own tests: failures write the three images, blessing then passes,
//! each tolerance passes at its bound and fails just past it, missing references fail,
//! the probes see what the scene analytically covers, and fixed timesteps make frames
//! independent of the frame rate.

use limner::prelude::*;
use limner::testing::{self, Golden, GoldenError, Tolerance};
use std::path::PathBuf;

/// A fresh scratch folder for one test's references.
fn scratch(name: &str) -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR"))
        .join("testing_kit")
        .join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// An unlit square of side 2 (world units) at the origin seen from above by an
/// orthographic camera showing 4 units on a 64x64 frame: it covers columns and rows 16..=47.
fn square_scene(color: Vec4) -> (App, Entity) {
    square_scene_sized(color, 64)
}

fn square_scene_sized(color: Vec4, size: u32) -> (App, Entity) {
    let mut app = testing::test_app(size, size).unwrap();
    let mesh = app.add_mesh(shapes::plane(2.0, 2.0).unwrap());
    let material = app.add_material(Material::unlit(color));
    let square = app.spawn((Mesh3d(mesh), MeshMaterial(material), Transform::IDENTITY));
    app.spawn((
        Camera::orthographic(4.0, 0.1, 100.0).unwrap(),
        Transform::from_xyz(0.0, 10.0, 0.0).looking_at(Vec3::ZERO, Vec3::NEG_Z),
    ));
    (app, square)
}

fn render(color: Vec4) -> Frame {
    square_scene(color).0.render().unwrap().clone()
}

#[test]
fn a_changed_scene_fails_with_three_images_and_blessing_makes_it_pass() {
    let reference = scratch("changed").join("square.png");
    let golden = Golden::new(&reference).tolerance(Tolerance::max_channel(1));
    golden
        .clone()
        .bless(true)
        .check(&render(Vec4::new(1.0, 0.0, 0.0, 1.0)))
        .unwrap();
    // The same scene passes; a deliberately changed one (a green square) fails.
    golden
        .clone()
        .bless(false)
        .check(&render(Vec4::new(1.0, 0.0, 0.0, 1.0)))
        .unwrap();
    let changed = render(Vec4::new(0.0, 1.0, 0.0, 1.0));
    let error = golden.clone().bless(false).check(&changed).unwrap_err();
    let GoldenError::Mismatch { images, failed, .. } = &error else {
        panic!("expected a mismatch, got {error}");
    };
    assert_eq!(failed[0].measured, 255.0);
    let message = error.to_string();
    for needle in ["max_channel", "255", "bound 1"] {
        assert!(message.contains(needle), "{needle:?} not in {message}");
    }
    for path in [&images.actual, &images.expected, &images.diff] {
        assert!(message.contains(&path.display().to_string()), "{message}");
        let image = testing::read_png(path).unwrap();
        assert_eq!(image.dimensions(), (64, 64), "{}", path.display());
    }
    assert!(images.diff.starts_with(testing::output_dir()));
    let diff = testing::read_png(&images.diff).unwrap();
    assert_eq!(
        diff.get_pixel(0, 0).0,
        [0, 0, 0, 255],
        "equal background is black"
    );
    assert_ne!(
        diff.get_pixel(32, 32).0,
        [0, 0, 0, 255],
        "the square differs"
    );
    // Blessing the change makes it the reference.
    golden.clone().bless(true).check(&changed).unwrap();
    golden.bless(false).check(&changed).unwrap();
}

#[test]
fn a_missing_reference_fails_and_says_how_to_bless() {
    let reference = scratch("missing").join("never_blessed.png");
    let error = Golden::new(&reference)
        .bless(false)
        .check(&render(Vec4::ONE))
        .unwrap_err();
    assert!(
        matches!(error, GoldenError::MissingReference { .. }),
        "{error}"
    );
    assert!(error.to_string().contains("LIMNER_BLESS=1"), "{error}");
    assert!(!reference.exists());
    if !testing::blessing() {
        let frame = render(Vec4::ONE);
        let panic = std::panic::catch_unwind(|| {
            testing::assert_golden(&frame, &reference, Tolerance::exact())
        });
        assert!(panic.is_err(), "assert_golden passed without a reference");
    }
}

/// Runs `a_blessing_helper` of this test binary in a child process with `LIMNER_BLESS`.
fn run_helper(reference: &std::path::Path, bless: bool) -> bool {
    std::process::Command::new(std::env::current_exe().unwrap())
        .args(["--exact", "a_blessing_helper", "--ignored", "--quiet"])
        .env("LIMNER_BLESS", if bless { "1" } else { "0" })
        .env("LIMNER_KIT_REFERENCE", reference)
        .output()
        .unwrap()
        .status
        .success()
}

#[test]
#[ignore = "run by limner_bless_writes_references_from_the_environment"]
fn a_blessing_helper() {
    let reference = std::env::var("LIMNER_KIT_REFERENCE").unwrap();
    testing::assert_golden(
        &render(Vec4::new(0.2, 0.4, 0.6, 1.0)),
        reference,
        Tolerance::exact(),
    );
}

#[test]
fn limner_bless_writes_references_from_the_environment() {
    let reference = scratch("bless_env").join("helper.png");
    assert!(!run_helper(&reference, false), "passed without a reference");
    assert!(run_helper(&reference, true), "blessing failed");
    assert!(reference.exists());
    assert!(run_helper(&reference, false), "failed after blessing");
}

/// A 10x10 image of gray 100 and a copy with `n` pixels raised by `by`.
fn pair(n: usize, by: u8) -> (image::RgbaImage, image::RgbaImage) {
    let a = image::RgbaImage::from_pixel(10, 10, image::Rgba([100, 100, 100, 255]));
    let mut b = a.clone();
    for p in b.pixels_mut().take(n) {
        p.0[1] += by;
    }
    (a, b)
}

/// Checks `actual` against `expected` (written as the reference) within `tolerance`.
fn within(
    name: &str,
    actual: &image::RgbaImage,
    expected: &image::RgbaImage,
    t: Tolerance,
) -> bool {
    let reference = scratch(name).join("reference.png");
    testing::write_png(&reference, expected.into()).unwrap();
    match Golden::new(&reference)
        .tolerance(t)
        .bless(false)
        .check_pixels(actual.into())
    {
        Ok(_) => true,
        Err(GoldenError::Mismatch { .. }) => false,
        Err(e) => panic!("{e}"),
    }
}

#[test]
fn each_tolerance_passes_at_its_bound_and_fails_just_past_it() {
    let (a, b) = pair(3, 5); // 3 of 100 pixels differ, by 5 in one channel
    assert!(within("exact_same", &a, &a, Tolerance::exact()));
    assert!(!within("exact_1", &pair(1, 1).1, &a, Tolerance::exact()));
    assert!(within("max_5", &b, &a, Tolerance::max_channel(5)));
    assert!(!within("max_4", &b, &a, Tolerance::max_channel(4)));
    assert!(within(
        "over_share",
        &b,
        &a,
        Tolerance::pixels_over(4, 0.03)
    ));
    assert!(!within(
        "over_share_past",
        &b,
        &a,
        Tolerance::pixels_over(4, 0.0299)
    ));
    assert!(within(
        "over_threshold",
        &b,
        &a,
        Tolerance::pixels_over(5, 0.0)
    ));
    assert!(!within(
        "over_threshold_past",
        &b,
        &a,
        Tolerance::pixels_over(4, 0.0)
    ));
    // ꟻLIP: the measured mean passes, the next smaller float fails.
    let (c, d) = pair(40, 60);
    let mean = testing::Comparison::measure((&d).into(), (&c).into())
        .unwrap()
        .with_flip((&d).into(), (&c).into())
        .flip_mean
        .unwrap();
    assert!(mean > 0.0 && mean < 1.0, "{mean}");
    assert!(within("flip", &d, &c, Tolerance::flip_mean(mean)));
    assert!(!within(
        "flip_past",
        &d,
        &c,
        Tolerance::flip_mean(mean.next_down())
    ));
    // `and` needs every bound.
    assert!(within(
        "and",
        &b,
        &a,
        Tolerance::max_channel(5).and(Tolerance::pixels_over(4, 0.03))
    ));
    assert!(!within(
        "and_past",
        &b,
        &a,
        Tolerance::max_channel(5).and(Tolerance::pixels_over(4, 0.02))
    ));
}

#[test]
fn several_goldens_in_one_test_keep_their_own_images() {
    let dir = scratch("several");
    let frames = [render(Vec4::ONE), render(Vec4::new(0.0, 0.0, 1.0, 1.0))];
    let mut paths = Vec::new();
    for (i, frame) in frames.iter().enumerate() {
        let golden = Golden::new(dir.join(format!("g{i}.png")));
        golden.clone().bless(true).check(frame).unwrap();
        golden.clone().bless(false).check(frame).unwrap();
        let other = &frames[1 - i];
        let Err(GoldenError::Mismatch { images, .. }) = golden.bless(false).check(other) else {
            panic!("golden {i} accepted the other frame");
        };
        paths.push(images.actual.clone());
    }
    assert_ne!(paths[0].parent(), paths[1].parent());
    assert!(paths.iter().all(|p| p.exists()));
}

#[test]
fn a_size_change_fails() {
    let reference = scratch("size").join("square.png");
    Golden::new(&reference)
        .bless(true)
        .check(&render(Vec4::ONE))
        .unwrap();
    let (mut app, _) = square_scene_sized(Vec4::ONE, 32);
    let small = app.render().unwrap();
    let error = Golden::new(&reference)
        .bless(false)
        .check(small)
        .unwrap_err();
    assert!(matches!(error, GoldenError::SizeMismatch { .. }), "{error}");
}

#[test]
fn probes_see_the_analytic_square() {
    let (mut app, square) = square_scene(Vec4::new(1.0, 0.0, 0.0, 1.0));
    let frame = app.render().unwrap().clone();
    assert_eq!(testing::color_at(&frame, 32, 32).unwrap(), [255, 0, 0, 255]);
    assert_eq!(testing::depth_at(&frame, 0, 0).unwrap(), 1.0);
    assert!(testing::depth_at(&frame, 32, 32).unwrap() < 1.0);
    assert!(testing::color_at(&frame, 64, 0).is_err());
    assert_eq!(testing::covered_pixels(&frame), 32 * 32);
    let mask = testing::entity_mask(&mut app, square).unwrap();
    assert_eq!(mask.count(), 32 * 32);
    assert!(mask.contains(16, 16) && mask.contains(47, 47) && !mask.contains(15, 16));
    let bounds = testing::entity_bounds(&mut app, square).unwrap().unwrap();
    assert_eq!(
        (bounds.min_x, bounds.min_y, bounds.max_x, bounds.max_y),
        (16, 16, 47, 47)
    );
    assert_eq!(bounds.center(), (32.0, 32.0));
    assert_eq!(app.stats().pixels_shaded, 32 * 32);
    assert_eq!(
        app.frame().color(),
        frame.color(),
        "the probe restored the scene"
    );
    let camera_only = app.spawn(Transform::IDENTITY);
    assert!(testing::entity_mask(&mut app, camera_only).is_err());
}

/// The spinning cube at t = 1 s, reached in steps of `dt`.
fn cube_at_one_second(fixed: bool, fps: u32) -> Frame {
    let mut app = limner::cpu_app(96, 72).unwrap();
    if fixed {
        app.set_fixed_timestep(Some(1.0 / 60.0)).unwrap();
    }
    limner::scenes::spinning_cube(&mut app).unwrap();
    for _ in 0..fps {
        app.update(1.0 / fps as f32).unwrap();
        app.render().unwrap();
    }
    app.frame().clone()
}

#[test]
fn fixed_timestep_frames_at_one_second_do_not_depend_on_the_frame_rate() {
    let (at30, at60) = (cube_at_one_second(true, 30), cube_at_one_second(true, 60));
    let c = testing::Comparison::measure((&at30).into(), (&at60).into()).unwrap();
    assert_eq!(c.pixels_over(0), 0, "{}", c.summary());
    // Without it, the spin integrated in 30 or 60 steps differs (so the check can fail).
    let (v30, v60) = (cube_at_one_second(false, 30), cube_at_one_second(false, 60));
    assert_ne!(v30.color(), v60.color());
}

#[test]
fn fixed_time_moves_in_whole_steps() {
    let (mut app, _) = square_scene_sized(Vec4::ONE, 8);
    app.set_fixed_timestep(Some(0.1)).unwrap();
    let elapsed = |app: &App| app.world().resource::<Time>().elapsed();
    app.update(0.25).unwrap();
    assert!((elapsed(&app) - 0.2).abs() < 1e-12, "{}", elapsed(&app));
    app.update(0.05).unwrap(); // the banked 0.05 and this one make a third step
    assert!((elapsed(&app) - 0.3).abs() < 1e-12, "{}", elapsed(&app));
    app.render().unwrap();
    let steps: Vec<f32> = app.world().resource::<Time>().substeps().collect();
    assert_eq!(steps, vec![0.1f32; 3]);
    assert!(app.set_fixed_timestep(Some(0.0)).is_err());
    assert!(app.set_fixed_timestep(Some(f64::NAN)).is_err());
}
