//! A room to copy: a checkered floor, striped walls and a brick-like back wall (textures
//! made in code), a textured crate and a glossy sphere, lit by a ceiling lamp that casts
//! shadows. Writes `textured_room.png` into the current directory (`--fast`: a small one,
//! what CI runs).
//!
//! `cargo run --release --example textured_room`

use limner::prelude::*;
use std::f32::consts::FRAC_PI_2;

/// An sRGB texture from a per-texel color function.
fn texture(side: u32, texel: impl Fn(u32, u32) -> [u8; 4]) -> limner::Result<Texture> {
    let mut data = Vec::with_capacity((side * side * 4) as usize);
    for y in 0..side {
        for x in 0..side {
            data.extend_from_slice(&texel(x, y));
        }
    }
    Texture::from_rgba8(side, side, &data, ColorSpace::Srgb)
}

/// A material showing `texture`, drawn from both sides.
fn textured(app: &mut App, texture: Texture) -> Material {
    let handle = app.add_texture(texture);
    Material {
        base_color_texture: Some(handle.into()),
        double_sided: true,
        specular: 0.1,
        ..Material::default()
    }
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let fast = std::env::args().any(|a| a == "--fast");
    let (width, height) = if fast { (200, 150) } else { (640, 480) };
    let mut app = limner::cpu_app(width, height)?;

    let floor = Texture::checker(10, 16, [200, 190, 170, 255], [90, 70, 60, 255])?;
    let stripes = texture(128, |x, _| {
        if (x / 16) % 2 == 0 {
            [170, 190, 210, 255]
        } else {
            [140, 160, 185, 255]
        }
    })?;
    let bricks = texture(128, |x, y| {
        let row = y / 16;
        let shifted = x + if row % 2 == 0 { 0 } else { 16 };
        if y % 16 < 2 || shifted % 32 < 2 {
            [210, 200, 190, 255]
        } else {
            [150, 70, 50, 255]
        }
    })?;
    let crate_texture = texture(64, |x, y| {
        let edge = x < 6 || y < 6 || x >= 58 || y >= 58 || (x as i32 - y as i32).abs() < 4;
        if edge {
            [110, 75, 40, 255]
        } else {
            [180, 135, 80, 255]
        }
    })?;

    let (half, wall_height) = (3.0, 3.0);
    let floor_material = textured(&mut app, floor);
    app.spawn_object(
        shapes::plane(2.0 * half, 2.0 * half)?,
        floor_material,
        Transform::IDENTITY,
    );
    let back = textured(&mut app, bricks);
    app.spawn_object(
        shapes::plane(2.0 * half, wall_height)?,
        back,
        Transform::from_xyz(0.0, wall_height / 2.0, -half)
            .with_rotation(Quat::from_rotation_x(FRAC_PI_2)),
    );
    for side in [-1.0f32, 1.0] {
        let wall = textured(&mut app, stripes.clone());
        app.spawn_object(
            shapes::plane(wall_height, 2.0 * half)?,
            wall,
            Transform::from_xyz(side * half, wall_height / 2.0, 0.0)
                .with_rotation(Quat::from_rotation_z(-side * FRAC_PI_2)),
        );
    }
    let crate_material = textured(&mut app, crate_texture);
    app.spawn_object(
        shapes::cube(1.0)?,
        crate_material,
        Transform::from_xyz(-1.0, 0.5, -0.8).with_rotation(Quat::from_rotation_y(0.5)),
    );
    app.spawn_object(
        shapes::uv_sphere(0.5, 32, 16)?,
        Material {
            base_color: Vec4::new(0.2, 0.5, 0.3, 1.0),
            specular: 0.8,
            shininess: 80.0,
            ..Material::default()
        },
        Transform::from_xyz(1.1, 0.5, 0.2),
    );
    app.spawn_light_at(
        Light::point(10.0, 20.0)
            .with_color(Vec3::new(1.0, 0.9, 0.75))
            .with_shadows(ShadowSettings::with_map_size(512)),
        Vec3::new(0.3, 2.7, 0.5),
    );
    app.world_mut().insert_resource(AmbientLight {
        color: Vec3::ONE,
        intensity: 0.12,
    });
    app.spawn_camera_looking_at(Vec3::new(0.4, 1.6, 4.5), Vec3::new(0.0, 0.9, -1.0), 60.0)?;

    app.render()?.save_png("textured_room.png")?;
    println!("wrote textured_room.png ({width}x{height})");
    Ok(())
}
