//! A fly-over of a Perlin-noise heightfield (`Terrain`, fBm of improved noise, colored by
//! altitude) with a marble sphere and a wood block textured procedurally. Writes
//! `noise_terrain.gif` (and its first frame as `noise_terrain.png`) into the current
//! directory (`--fast` or `LIMNER_EXAMPLE_FAST=1`: 4 small frames). Run with
//! `cargo run --release --example noise_terrain`.

use limner::engine::GifWriter;
use limner::modeling::{Procedural, Terrain, procedural_texture};
use limner::prelude::*;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    // `--fast` (what CI passes every example) or LIMNER_EXAMPLE_FAST: a small, quick render.
    let fast = std::env::args().any(|a| a == "--fast")
        || std::env::var_os("LIMNER_EXAMPLE_FAST").is_some();
    let (w, h, frames, resolution) = if fast {
        (160, 90, 4, 32)
    } else {
        (320, 180, 16, 128)
    };
    let mut app = limner::cpu_app(w, h)?;
    let ground = app.add_material(Material {
        specular: 0.05,
        ..Material::default()
    });
    app.spawn((
        Terrain {
            size: 24.0,
            resolution,
            height: 2.5,
            frequency: 0.18,
            ..Terrain::default()
        },
        MeshMaterial(ground),
        Transform::IDENTITY,
    ));
    let textured = |app: &mut limner::engine::App, kind| -> limner::Result<Handle<Material>> {
        let texture = app.add_texture(procedural_texture(kind, 128, 128, 7)?);
        Ok(app.add_material(Material {
            base_color_texture: Some(texture.into()),
            specular: 0.5,
            shininess: 60.0,
            ..Material::default()
        }))
    };
    let marble = textured(&mut app, Procedural::Marble)?;
    let wood = textured(&mut app, Procedural::Wood)?;
    let sphere = app.add_mesh(shapes::uv_sphere(0.8, 32, 16)?);
    let cube = app.add_mesh(shapes::cube(1.2)?);
    app.spawn((
        Mesh3d(sphere),
        MeshMaterial(marble),
        Transform::from_xyz(-1.5, 3.3, 0.0),
    ));
    app.spawn((
        Mesh3d(cube),
        MeshMaterial(wood),
        Transform::from_xyz(1.6, 3.3, 0.5),
    ));
    app.spawn((
        Light::directional(1.0),
        Transform::IDENTITY.looking_to(Vec3::new(-1.0, -0.8, -0.4), Vec3::Y),
    ));
    let camera = app.spawn((
        Camera::perspective(55f32.to_radians(), 0.1, 100.0)?
            .with_clear_color(Vec4::new(0.45, 0.62, 0.9, 1.0)),
        Transform::IDENTITY,
    ));
    let dir = std::env::current_dir()?;
    let gif_path = dir.join("noise_terrain.gif");
    let mut gif = GifWriter::create(&gif_path, 8.0)?;
    for i in 0..frames {
        // Circle the objects at a height that keeps the camera above the hills.
        let a = i as f32 / frames as f32 * std::f32::consts::TAU;
        let eye = Vec3::new(8.0 * a.sin(), 6.0, 8.0 * a.cos());
        *app.world_mut().get_mut::<Transform>(camera).unwrap() =
            Transform::from_translation(eye).looking_at(Vec3::new(0.0, 2.0, 0.0), Vec3::Y);
        app.update(1.0 / 8.0)?;
        let frame = app.render()?;
        if i == 0 {
            frame.save_png(dir.join("noise_terrain.png"))?;
        }
        gif.add(frame)?;
    }
    println!(
        "wrote {} ({frames} frames, {w}x{h}) and noise_terrain.png",
        gif_path.display()
    );
    Ok(())
}
