//! Keyframe animation authored in code, checked against analytic answers: slerp, cubic
//! tracks, easing curves, blending, repeat modes, orbits, paths; and GIF output.

use limner::prelude::*;
use std::f32::consts::{FRAC_PI_2, FRAC_PI_4, SQRT_2};

fn close(a: f32, b: f32) -> bool {
    (a - b).abs() <= 1e-5
}

fn close_quat(a: Quat, b: Quat) -> bool {
    a.dot(b).abs() > 1.0 - 1e-6
}

#[test]
fn slerp_halfway_between_two_rotations() {
    let track = Track::new([
        (0.0, Quat::IDENTITY),
        (2.0, Quat::from_rotation_y(FRAC_PI_2)),
    ]);
    let half = track.sample(1.0).unwrap();
    assert!(close_quat(half, Quat::from_rotation_y(FRAC_PI_4)), "{half}");
    // Slerp keeps constant angular speed: a quarter of the way is a quarter of the angle.
    let quarter = track.sample(0.5).unwrap();
    assert!(
        close_quat(quarter, Quat::from_rotation_y(FRAC_PI_2 / 4.0)),
        "{quarter}"
    );
}

#[test]
fn cubic_track_passes_its_keys_and_reproduces_a_parabola_at_midpoints() {
    // Keys of t² at t = 0..4: Catmull-Rom on uniform keys is exact for quadratics inside.
    let track = Track::new((0..5).map(|i| (i as f32, (i * i) as f32))).interp(Interp::Cubic);
    for i in 0..5 {
        assert_eq!(track.sample(i as f32), Some((i * i) as f32), "key {i}");
    }
    for t in [1.5f32, 2.5] {
        assert!(
            close(track.sample(t).unwrap(), t * t),
            "t = {t}: {:?}",
            track.sample(t)
        );
    }
    // Step holds the previous key; linear is the chord.
    let step = Track::new([(0.0, 1.0f32), (1.0, 5.0)]).interp(Interp::Step);
    assert_eq!(step.sample(0.99), Some(1.0));
    assert_eq!(
        Track::new([(0.0, 1.0f32), (1.0, 5.0)]).sample(0.25),
        Some(2.0)
    );
    // Cubic rotations hit their keys.
    let q = [0.0, 1.0, 2.5].map(Quat::from_rotation_z);
    let rot = Track::new([(0.0, q[0]), (1.0, q[1]), (2.0, q[2])]).interp(Interp::Cubic);
    assert!(close_quat(rot.sample(1.0).unwrap(), q[1]));
}

#[test]
fn easing_curves_at_zero_half_and_one() {
    for ease in Ease::ALL {
        assert_eq!(ease.apply(0.0), 0.0, "{ease:?}(0)");
        assert!(
            close(ease.apply(1.0), 1.0),
            "{ease:?}(1) = {}",
            ease.apply(1.0)
        );
    }
    let (c1, c3) = (1.70158f32, 2.70158f32);
    let half = [
        (Ease::Linear, 0.5),
        (Ease::InQuad, 0.25),
        (Ease::OutQuad, 0.75),
        (Ease::InOutQuad, 0.5),
        (Ease::InCubic, 0.125),
        (Ease::OutCubic, 0.875),
        (Ease::InOutCubic, 0.5),
        (Ease::InSine, 1.0 - SQRT_2 / 2.0),
        (Ease::OutSine, SQRT_2 / 2.0),
        (Ease::InOutSine, 0.5),
        (Ease::InExpo, 1.0 / 32.0),
        (Ease::OutExpo, 1.0 - 1.0 / 32.0),
        (Ease::InOutExpo, 0.5),
        (Ease::InBack, c3 / 8.0 - c1 / 4.0),
        (Ease::OutBack, 1.0 - c3 / 8.0 + c1 / 4.0),
        (Ease::InOutBack, 0.5),
    ];
    assert_eq!(half.len(), Ease::ALL.len());
    for (ease, want) in half {
        assert!(
            close(ease.apply(0.5), want),
            "{ease:?}(½) = {} ≠ {want}",
            ease.apply(0.5)
        );
    }
    // An eased track applies the curve inside each segment.
    let eased = Track::new([(0.0, 0.0f32), (2.0, 8.0)]).ease(Ease::InQuad);
    assert_eq!(eased.sample(1.0), Some(2.0));
}

/// An app with a camera, rendered after `update(t)`.
fn app_at(t: f32, spawn: impl FnOnce(&mut App) -> Entity) -> (App, Entity) {
    let mut app = limner::testing::test_app(16, 16).unwrap();
    app.spawn_camera_looking_at(Vec3::new(0.0, 0.0, 5.0), Vec3::ZERO, 45.0)
        .unwrap();
    let e = spawn(&mut app);
    app.update(t).unwrap();
    app.render().unwrap();
    (app, e)
}

fn transform(app: &App, e: Entity) -> Transform {
    *app.world().get::<Transform>(e).unwrap()
}

#[test]
fn an_orbit_is_where_its_formula_says_at_t() {
    let orbit = Orbit {
        center: Vec3::new(1.0, 2.0, 3.0),
        radius: 2.0,
        speed: 0.5,
        phase: 0.25,
    };
    let (app, e) = app_at(1.5, |app| app.spawn((Transform::IDENTITY, orbit)));
    let angle = 0.25f32 + 0.5 * 1.5;
    let want = Vec3::new(1.0 + 2.0 * angle.sin(), 2.0, 3.0 + 2.0 * angle.cos());
    assert!(transform(&app, e).translation.distance(want) < 1e-5);
}

#[test]
fn two_clips_blended_at_weight_half() {
    let a = Clip::new()
        .translation(Track::new([(0.0, Vec3::new(2.0, 0.0, 0.0))]))
        .rotation(Track::new([(0.0, Quat::IDENTITY)]));
    let b = Clip::new()
        .translation(Track::new([(0.0, Vec3::new(0.0, 4.0, 0.0))]))
        .rotation(Track::new([(0.0, Quat::from_rotation_x(FRAC_PI_2))]));
    let animator = Animator::new(Layer::new(a).weight(0.5)).with(Layer::new(b).weight(0.5));
    let (app, e) = app_at(0.5, |app| app.spawn((Transform::IDENTITY, animator)));
    let t = transform(&app, e);
    assert!(
        t.translation.distance(Vec3::new(1.0, 2.0, 0.0)) < 1e-6,
        "{}",
        t.translation
    );
    assert!(
        close_quat(t.rotation, Quat::from_rotation_x(FRAC_PI_4)),
        "{}",
        t.rotation
    );
}

#[test]
fn repeat_modes_and_speed_map_scene_time_to_clip_time() {
    let clip = || Clip::new().translation(Track::new([(0.0, Vec3::ZERO), (2.0, Vec3::X * 2.0)]));
    assert_eq!(Layer::new(clip()).local_time(3.0), 2.0);
    assert_eq!(Layer::new(clip()).repeat(Repeat::Loop).local_time(3.0), 1.0);
    assert_eq!(
        Layer::new(clip()).repeat(Repeat::PingPong).local_time(3.0),
        1.0
    );
    assert_eq!(
        Layer::new(clip()).repeat(Repeat::PingPong).local_time(4.5),
        0.5
    );
    assert_eq!(
        Layer::new(clip()).start(1.0).speed(2.0).local_time(1.5),
        1.0
    );
    let animator = Animator::new(Layer::new(clip()).repeat(Repeat::PingPong));
    let (app, e) = app_at(3.5, |app| app.spawn((Transform::IDENTITY, animator)));
    assert!(transform(&app, e).translation.distance(Vec3::X * 0.5) < 1e-5);
}

/// A user component animated through a custom track.
#[derive(Component, Debug, PartialEq)]
struct Glow(f32);

#[test]
fn color_light_and_custom_tracks_reach_their_components() {
    let (app, (cube, lamp)) = {
        let mut app = limner::testing::test_app(16, 16).unwrap();
        app.spawn_camera_looking_at(Vec3::new(0.0, 0.0, 5.0), Vec3::ZERO, 45.0)
            .unwrap();
        let cube = app.spawn_object(
            shapes::cube(1.0).unwrap(),
            Material::default(),
            Transform::IDENTITY,
        );
        let color = Track::new([
            (0.0, Vec4::new(0.0, 0.0, 0.0, 1.0)),
            (1.0, Vec4::new(1.0, 0.5, 0.0, 1.0)),
        ]);
        let glow = Track::new([(0.0, 0.0f32), (1.0, 10.0)]);
        let clip = Clip::new().color(color).custom("glow", glow, |e, v| {
            e.insert(Glow(v));
        });
        app.world_mut()
            .entity_mut(cube)
            .insert(Animator::new(Layer::new(clip)));
        let lamp = app.spawn_light_at(Light::point(1.0, 10.0), Vec3::Y);
        let dim = Clip::new().light_intensity(Track::new([(0.0, 4.0f32), (2.0, 0.0)]));
        app.world_mut()
            .entity_mut(lamp)
            .insert(Animator::new(Layer::new(dim)));
        app.update(0.5).unwrap();
        app.render().unwrap();
        (app, (cube, lamp))
    };
    let handle = app.world().get::<MeshMaterial>(cube).unwrap().0;
    let material = app
        .world()
        .resource::<Assets<Material>>()
        .get(handle)
        .unwrap();
    assert!(material.base_color.distance(Vec4::new(0.5, 0.25, 0.0, 1.0)) < 1e-6);
    assert_eq!(app.world().get::<Glow>(cube), Some(&Glow(5.0)));
    assert!(close(
        app.world().get::<Light>(lamp).unwrap().intensity,
        3.0
    ));
}

#[test]
fn follow_path_and_look_at() {
    let path = FollowPath {
        points: vec![
            Vec3::ZERO,
            Vec3::new(3.0, 0.0, 0.0),
            Vec3::new(3.0, 0.0, 1.0),
        ],
        duration: 4.0,
        repeat: Repeat::Once,
    };
    // 4 units in 4 s: at t = 3.5 it is 0.5 along the second segment.
    assert_eq!(path.position(3.5), Some(Vec3::new(3.0, 0.0, 0.5)));
    let (app, e) = app_at(1.5, |app| {
        app.spawn((
            Transform::IDENTITY,
            path.clone(),
            LookAt::Point(Vec3::new(0.0, 0.0, -10.0)),
        ))
    });
    let t = transform(&app, e);
    assert!(t.translation.distance(Vec3::new(1.5, 0.0, 0.0)) < 1e-6);
    let forward = t.rotation * Vec3::NEG_Z;
    assert!(forward.distance((Vec3::new(-1.5, 0.0, -10.0)).normalize()) < 1e-5);
}

#[test]
fn a_gif_has_the_frames_and_delays_asked_for() {
    use image::AnimationDecoder;
    let path = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("animation_24.gif");
    let mut app = limner::testing::test_app(32, 24).unwrap();
    limner::scenes::spinning_cube(&mut app).unwrap();
    let mut gif = limner::engine::GifWriter::create(&path, 25.0).unwrap();
    for _ in 0..24 {
        app.update(1.0 / 25.0).unwrap();
        gif.add(app.render().unwrap()).unwrap();
    }
    drop(gif);
    let file = std::io::BufReader::new(std::fs::File::open(&path).unwrap());
    let frames = image::codecs::gif::GifDecoder::new(file)
        .unwrap()
        .into_frames()
        .collect_frames()
        .unwrap();
    assert_eq!(frames.len(), 24);
    for f in &frames {
        assert_eq!(f.delay().numer_denom_ms(), (40, 1));
    }
}

#[test]
fn a_recorder_writes_a_png_sequence_and_reports_progress() {
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("recorder");
    let _ = std::fs::remove_dir_all(&dir);
    let mut app = limner::testing::test_app(32, 24).unwrap();
    limner::scenes::spinning_cube(&mut app).unwrap();
    let mut seen = Vec::new();
    let paths = limner::output::Recorder::new(5, 10.0)
        .unwrap()
        .on_progress(|p| seen.push((p.done, p.total)))
        .png_sequence(&mut app, &dir)
        .unwrap();
    assert_eq!(seen, (1..=5).map(|d| (d, 5)).collect::<Vec<_>>());
    assert_eq!(paths.len(), 5);
    assert!(paths[4].ends_with("frame_000004.png") && paths.iter().all(|p| p.exists()));
    // Frame k is at t = k/fps: the last one is 0.4 s in.
    let t = app.world().resource::<Time>().elapsed();
    assert!((t - 0.4).abs() < 1e-9, "{t}");
    let sheet = dir.join("sheet.png");
    let (w, _) = limner::output::contact_sheet(&paths, &sheet, Some(5), 16).unwrap();
    assert_eq!(w, 5 * (16 + 2) + 2);
    assert!(limner::output::Recorder::new(5, 0.0).is_err());
}

/// A path along one of the Modeling stage's curves: the NURBS circle of radius 2, sampled
/// into 256 segments, travelled in 4 s at constant speed: every point on the circle (within
/// the polyline's sagitta), the start again after a full turn, the antipode halfway.
#[test]
fn follow_path_along_a_curve() {
    use limner::modeling::{NurbsCurve, follow_curve};
    let circle = NurbsCurve::circle(2.0).unwrap();
    let path = follow_curve(&circle, 256, 4.0, Repeat::Loop).unwrap();
    let sagitta = 2.0 * (1.0 - (std::f32::consts::PI / 256.0).cos());
    let start = path.position(0.0).unwrap();
    for k in 0..=40 {
        let p = path.position(k as f32 * 0.1).unwrap();
        assert!(
            (p.length() - 2.0).abs() <= sagitta + 1e-5,
            "t = {}: {p}",
            k as f32 * 0.1
        );
        assert!(p.z.abs() < 1e-6);
    }
    let half = path.position(2.0).unwrap();
    assert!(
        (half.distance(start) - 4.0).abs() < 1e-3,
        "{half} vs {start}"
    );
    assert!(path.position(4.0).unwrap().distance(start) < 1e-4);
    assert!(follow_curve(&circle, 16, 0.0, Repeat::Once).is_err());
}
