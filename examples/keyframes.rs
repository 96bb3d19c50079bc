//! Keyframe animation from code: a cube hops along a cubic track with eased keys, turns
//! (slerp) and changes color; a second clip (a wobble) is blended in at weight 0.3; a lamp
//! pulses (light-intensity track, ping-pong); a sphere follows a path while a camera
//! looks at the cube. Writes `keyframes.gif` (48 frames at 24 fps; `--fast`: 24 small
//! frames, what CI runs) into the current directory.
//!
//! `cargo run --release --example keyframes`

use limner::prelude::*;
use std::f32::consts::PI;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let fast = std::env::args().any(|a| a == "--fast");
    let ((width, height), frames) = if fast {
        ((120, 90), 24)
    } else {
        ((360, 270), 48)
    };
    let fps = 24.0;
    let mut app = limner::cpu_app(width, height)?;
    app.set_fixed_timestep(Some(1.0 / f64::from(fps)))?;

    let gray = Material::from_color(Vec4::new(0.45, 0.45, 0.5, 1.0));
    app.spawn_object(shapes::plane(8.0, 8.0)?, gray, Transform::IDENTITY);

    // The cube: hop (cubic, eased), turn a half turn (slerp) and go from red to yellow.
    let cube = app.spawn_object(shapes::cube(0.8)?, Material::default(), Transform::IDENTITY);
    let hop = Track::new([
        (0.0, Vec3::new(-1.5, 0.4, 0.0)),
        (0.5, Vec3::new(-0.75, 1.4, 0.0)),
        (1.0, Vec3::new(0.0, 0.4, 0.0)),
        (1.5, Vec3::new(0.75, 1.4, 0.0)),
        (2.0, Vec3::new(1.5, 0.4, 0.0)),
    ])
    .interp(Interp::Cubic);
    let turn = Track::new([
        (0.0, Quat::IDENTITY),
        (2.0, Quat::from_rotation_y(PI * 0.999)),
    ])
    .ease(Ease::InOutCubic);
    let color = Track::new([
        (0.0, Vec4::new(0.9, 0.1, 0.1, 1.0)),
        (2.0, Vec4::new(0.95, 0.85, 0.1, 1.0)),
    ])
    .ease(Ease::InOutSine);
    let main_clip = Clip::new().translation(hop).rotation(turn).color(color);
    let wobble = Clip::new().rotation(
        Track::new([
            (0.0, Quat::from_rotation_z(-0.5)),
            (0.25, Quat::from_rotation_z(0.5)),
        ])
        .ease(Ease::InOutQuad),
    );
    app.world_mut().entity_mut(cube).insert(
        Animator::new(Layer::new(main_clip).repeat(Repeat::PingPong))
            .with(Layer::new(wobble).weight(0.3).repeat(Repeat::PingPong)),
    );

    // A sphere on a square path.
    let blue = Material::from_color(Vec4::new(0.2, 0.4, 0.9, 1.0));
    let sphere = app.spawn_object(shapes::uv_sphere(0.3, 24, 12)?, blue, Transform::IDENTITY);
    app.world_mut().entity_mut(sphere).insert(FollowPath {
        points: vec![
            Vec3::new(-2.0, 0.3, -2.0),
            Vec3::new(2.0, 0.3, -2.0),
            Vec3::new(2.0, 0.3, 2.0),
            Vec3::new(-2.0, 0.3, 2.0),
            Vec3::new(-2.0, 0.3, -2.0),
        ],
        duration: 4.0,
        repeat: Repeat::Loop,
    });

    // A pulsing lamp and a dim sun.
    let lamp = app.spawn_light_at(Light::point(6.0, 20.0), Vec3::new(0.0, 3.0, 2.0));
    let pulse =
        Clip::new().light_intensity(Track::new([(0.0, 2.0), (1.0, 9.0)]).ease(Ease::InOutSine));
    app.world_mut()
        .entity_mut(lamp)
        .insert(Animator::new(Layer::new(pulse).repeat(Repeat::PingPong)));
    app.spawn_sun(Light::directional(0.3), Vec3::new(-0.3, -1.0, -0.5));

    // The camera keeps the cube in view.
    let camera = app.spawn_camera_looking_at(Vec3::new(0.0, 3.0, 6.0), Vec3::ZERO, 45.0)?;
    app.world_mut()
        .entity_mut(camera)
        .insert(LookAt::Entity(cube));

    // Every frame as a PNG (with a progress line), then the GIF of those PNGs and a
    // contact sheet of every sixth.
    let mut recorder = limner::output::Recorder::new(frames, fps)?
        .on_progress(|p| eprint!("\rframe {}/{}", p.done, p.total));
    let pngs = recorder.png_sequence(&mut app, "keyframes_frames")?;
    eprintln!();
    let every_sixth: Vec<_> = pngs.iter().step_by(6).cloned().collect();
    limner::output::contact_sheet(&every_sixth, "keyframes_sheet.png", Some(4), width / 2)?;
    limner::output::gif_from_pngs(&pngs, "keyframes.gif", fps)?;
    println!("wrote keyframes.gif ({frames} frames, {width}x{height})");
    println!("wrote keyframes_frames/frame_*.png and keyframes_sheet.png");
    Ok(())
}
