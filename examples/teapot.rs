//! The Utah teapot from Newell's 32 bicubic Bézier patches, tessellated by the Modeling
//! stage from a `Patches` component, with its control net drawn as a wireframe.
//! Writes `teapot.png` into the current directory; `--fast` (or `LIMNER_EXAMPLE_FAST=1`)
//! renders a small image (what CI runs). Run with `cargo run --release --example teapot`.

use limner::modeling::live::Resolution;
use limner::modeling::{Patches, SurfaceStyle};
use limner::prelude::*;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    // `--fast` (what CI passes every example) or LIMNER_EXAMPLE_FAST: a small, quick render.
    let fast = std::env::args().any(|a| a == "--fast")
        || std::env::var_os("LIMNER_EXAMPLE_FAST").is_some();
    let (w, h) = if fast { (160, 120) } else { (640, 480) };
    let mut app = limner::cpu_app(w, h)?;

    let patches = Patches::teapot()?;
    let net = app.add_mesh(patches.control_net_mesh()?);
    let porcelain = app.add_material(Material {
        base_color: Vec4::new(0.75, 0.78, 0.85, 1.0),
        specular: 0.7,
        shininess: 80.0,
        double_sided: true,
        ..Material::default()
    });
    let ink = app.add_material(Material::unlit(Vec4::new(0.9, 0.35, 0.1, 1.0)));
    // Newell's teapot is 3.15 units tall with its bottom at y = 0.
    let pose = Transform::from_xyz(0.0, -1.5, 0.0).with_rotation(Quat::from_rotation_y(-0.5));
    app.spawn((
        patches,
        SurfaceStyle {
            resolution: Resolution::Fixed(10, 10),
        },
        MeshMaterial(porcelain),
        pose,
    ));
    app.spawn((Mesh3d(net), MeshMaterial(ink), pose));
    app.spawn((
        Light::directional(1.0),
        Transform::IDENTITY.looking_to(Vec3::new(-1.0, -1.5, -1.0), Vec3::Y),
    ));
    app.spawn((
        Camera::perspective(40f32.to_radians(), 0.1, 100.0)?
            .with_clear_color(Vec4::new(0.08, 0.09, 0.12, 1.0)),
        Transform::from_xyz(0.0, 3.5, 9.5).looking_at(Vec3::new(0.0, 0.0, 0.0), Vec3::Y),
    ));
    let frame = app.render()?;
    let path = std::env::current_dir()?.join("teapot.png");
    frame.save_png(&path)?;
    println!(
        "wrote {} ({w}x{h}, {} triangles and lines drawn)",
        path.display(),
        app.stats().triangles_in
    );
    Ok(())
}
