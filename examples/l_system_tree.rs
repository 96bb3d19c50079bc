//! A fractal plant grown by an L-system (`X → F+[[X]-X]-F[-X]+X`, `F → FF`, 25°) and drawn
//! by the 3D turtle as tubes, next to a seeded stochastic bush as lines. Both are
//! `LSystemModel` components the Modeling stage turns into meshes. Writes
//! `l_system_tree.png` into the current directory (`--fast` or `LIMNER_EXAMPLE_FAST=1`: fewer
//! iterations, a small image). Run with `cargo run --release --example l_system_tree`.

use limner::modeling::{LSystem, LSystemModel, Turtle};
use limner::prelude::*;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    // `--fast` (what CI passes every example) or LIMNER_EXAMPLE_FAST: a small, quick render.
    let fast = std::env::args().any(|a| a == "--fast")
        || std::env::var_os("LIMNER_EXAMPLE_FAST").is_some();
    let (w, h, plant_steps, bush_steps) = if fast {
        (160, 120, 3, 2)
    } else {
        (640, 480, 5, 4)
    };
    let mut app = limner::cpu_app(w, h)?;
    let bark = app.add_material(Material {
        base_color: Vec4::new(0.9, 1.0, 0.8, 1.0),
        specular: 0.05,
        ..Material::default()
    });
    let unlit = app.add_material(Material::unlit(Vec4::ONE));
    let step = 1.3 / 2f32.powi(plant_steps as i32 - 1);
    app.spawn((
        LSystemModel {
            system: LSystem::fractal_plant(),
            iterations: plant_steps,
            turtle: Turtle {
                width: step * 0.4,
                width_factor: 0.8,
                ..Turtle::growing_up(step, 25.0)
            },
            tube_sides: Some(5),
        },
        MeshMaterial(bark),
        Transform::from_xyz(-1.2, -2.6, 0.0),
    ));
    app.spawn((
        LSystemModel {
            system: LSystem::stochastic_bush(2024),
            iterations: bush_steps,
            turtle: Turtle::growing_up(6.0 / 3f32.powi(bush_steps as i32), 25.7),
            tube_sides: None,
        },
        MeshMaterial(unlit),
        Transform::from_xyz(2.4, -2.6, 0.0),
    ));
    app.spawn((
        Light::directional(1.0),
        Transform::IDENTITY.looking_to(Vec3::new(-0.5, -1.0, -1.0), Vec3::Y),
    ));
    app.spawn((
        Camera::perspective(45f32.to_radians(), 0.1, 100.0)?
            .with_clear_color(Vec4::new(0.55, 0.7, 0.9, 1.0)),
        Transform::from_xyz(0.5, 0.3, 7.5).looking_at(Vec3::new(0.5, 0.0, 0.0), Vec3::Y),
    ));
    let frame = app.render()?;
    let path = std::env::current_dir()?.join("l_system_tree.png");
    frame.save_png(&path)?;
    println!("wrote {} ({w}x{h})", path.display());
    Ok(())
}
