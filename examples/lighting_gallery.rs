//! A grid of spheres lit by an environment map (the committed sky,
//! `tests/assets/environment/sky.hdr`, also drawn as the background) and a key light:
//! the classic models in the top row (flat, Gouraud, Phong, Blinn-Phong, unlit), then the
//! metallic-roughness model at roughness 0, ¼, ½, ¾ and 1, a white dielectric in the middle
//! row and gold in the bottom one. Writes `lighting_gallery.png` and, with 4× MSAA,
//! `lighting_gallery_msaa4.png` into the current directory (each entry of [`VARIANTS`] is
//! one image).
//!
//! `cargo run --release --example lighting_gallery [-- --fast]`; `--fast` renders a small
//! frame (what CI runs).

use limner::prelude::*;

/// The images written: a file name and what it changes in the app (without anti-aliasing,
/// and with 4× multisampling).
const VARIANTS: &[(&str, Configure)] = &[
    ("lighting_gallery.png", |_| {}),
    ("lighting_gallery_msaa4.png", |app| {
        app.set_antialiasing(
            limner::engine::Antialiasing::msaa(4).expect("4 samples are supported"),
        );
    }),
];

/// What a variant changes in the app before it renders.
type Configure = fn(&mut App);

const ROUGHNESS: [f32; 5] = [0.0, 0.25, 0.5, 0.75, 1.0];

fn build(app: &mut App) -> limner::Result<()> {
    let sky = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/assets/environment/sky.hdr"
    );
    app.world_mut()
        .insert_resource(Environment::open(sky)?.with_background(true));
    app.world_mut().insert_resource(AmbientLight {
        color: Vec3::ONE,
        intensity: 0.0,
    });
    let sphere = shapes::uv_sphere(0.42, 64, 32)?;
    let at =
        |column: usize, row: usize| Transform::from_xyz(column as f32 - 2.0, 1.0 - row as f32, 0.0);
    let classic = [
        ShadingModel::Flat,
        ShadingModel::Gouraud,
        ShadingModel::Phong,
        ShadingModel::Phong,
        ShadingModel::Unlit,
    ];
    for (column, shading) in classic.into_iter().enumerate() {
        let material = Material {
            base_color: Vec4::new(0.8, 0.25, 0.2, 1.0),
            shading,
            specular_model: if column == 2 {
                SpecularModel::Phong
            } else {
                SpecularModel::BlinnPhong
            },
            specular: 0.5,
            shininess: 32.0,
            ..Material::default()
        };
        app.spawn_object(sphere.clone(), material, at(column, 0));
    }
    for (column, roughness) in ROUGHNESS.into_iter().enumerate() {
        let white = Material::metallic_roughness(Vec4::new(0.9, 0.9, 0.9, 1.0), 0.0, roughness);
        app.spawn_object(sphere.clone(), white, at(column, 1));
        let gold = Material::metallic_roughness(Vec4::new(1.0, 0.78, 0.34, 1.0), 1.0, roughness);
        app.spawn_object(sphere.clone(), gold, at(column, 2));
    }
    app.spawn_sun(
        Light::directional(1.5).with_color(Vec3::new(1.0, 0.96, 0.88)),
        Vec3::new(0.45, -0.57, -0.75),
    );
    app.spawn_camera_looking_at(Vec3::new(0.0, 0.0, 7.0), Vec3::ZERO, 32.0)?;
    Ok(())
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let fast = std::env::args().skip(1).any(|a| a == "--fast");
    let (width, height) = if fast { (320, 200) } else { (960, 600) };
    for (name, configure) in VARIANTS {
        let mut app = limner::cpu_app(width, height)?;
        build(&mut app)?;
        configure(&mut app);
        app.render()?.save_png(name)?;
        println!("wrote {name} ({width}x{height})");
    }
    Ok(())
}
