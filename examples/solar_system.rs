//! A hierarchy of orbits: a sun, three planets circling it and a moon circling the second
//! planet (the moon is the planet's child, so its orbit rides along the planet's). Writes
//! `solar_system.gif` (48 frames at 24 fps) and `solar_system_sheet.png` (a contact sheet
//! of every fourth frame) into the current directory. `--fast`: 12 small frames (what CI
//! runs).
//!
//! `cargo run --release --example solar_system`

use limner::prelude::*;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let fast = std::env::args().any(|a| a == "--fast");
    let ((width, height), frames) = if fast {
        ((160, 100), 12)
    } else {
        ((480, 300), 48)
    };
    let mut app = limner::cpu_app(width, height)?;
    app.set_fixed_timestep(Some(1.0 / 24.0))?;

    // The sun glows (unlit) and lights the planets from the center.
    app.spawn_object(
        shapes::uv_sphere(0.8, 32, 16)?,
        Material::unlit(Vec4::new(1.0, 0.8, 0.3, 1.0)),
        Transform::IDENTITY,
    );
    app.spawn_light_at(Light::point(12.0, 50.0), Vec3::ZERO);
    app.world_mut().insert_resource(AmbientLight {
        color: Vec3::ONE,
        intensity: 0.06,
    });

    // (radius, orbit radius, angular speed, phase, color)
    let planets = [
        (0.18, 1.6, 1.6, 0.0, Vec4::new(0.7, 0.6, 0.5, 1.0)),
        (0.32, 2.7, 0.9, 2.0, Vec4::new(0.2, 0.45, 0.9, 1.0)),
        (0.26, 3.9, 0.55, 4.0, Vec4::new(0.85, 0.35, 0.2, 1.0)),
    ];
    let mut bodies = Vec::new();
    for (radius, orbit, speed, phase, color) in planets {
        let planet = app.spawn_object(
            shapes::uv_sphere(radius, 24, 12)?,
            Material::from_color(color),
            Transform::IDENTITY,
        );
        app.world_mut().entity_mut(planet).insert(Orbit {
            center: Vec3::ZERO,
            radius: orbit,
            speed,
            phase,
        });
        bodies.push(planet);
    }
    // The moon: a child of the second planet, orbiting it in the planet's space.
    let moon = app.spawn_object(
        shapes::uv_sphere(0.09, 16, 8)?,
        Material::from_color(Vec4::new(0.8, 0.8, 0.8, 1.0)),
        Transform::IDENTITY,
    );
    app.world_mut().entity_mut(moon).insert((
        ChildOf(bodies[1]),
        Orbit {
            center: Vec3::ZERO,
            radius: 0.6,
            speed: 4.0,
            phase: 0.0,
        },
    ));
    let camera = app.spawn_camera_looking_at(Vec3::new(0.0, 4.5, 6.5), Vec3::ZERO, 50.0)?;
    app.world_mut()
        .get_mut::<Camera>(camera)
        .expect("just spawned")
        .clear_color = Vec4::new(0.0, 0.0, 0.02, 1.0);

    // Frames as PNGs (for the contact sheet) and as the GIF.
    let dir = std::path::PathBuf::from("solar_system_frames");
    std::fs::create_dir_all(&dir)?;
    let mut gif = limner::engine::GifWriter::create("solar_system.gif", 24.0)?;
    let mut sheet_frames = Vec::new();
    for i in 0..frames {
        if i > 0 {
            app.update(1.0 / 24.0)?;
        }
        let frame = app.render()?;
        gif.add(frame)?;
        if i % 4 == 0 {
            let path = dir.join(format!("frame_{i:03}.png"));
            frame.save_png(&path)?;
            sheet_frames.push(path);
        }
    }
    drop(gif); // flushes the file
    limner::farm::sheet::write_contact_sheet(
        std::path::Path::new("solar_system_sheet.png"),
        &sheet_frames,
        Some(4),
        width / 2,
    )?;
    println!("wrote solar_system.gif ({frames} frames)");
    println!("wrote solar_system_sheet.png");
    Ok(())
}
