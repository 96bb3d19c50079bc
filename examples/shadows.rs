//! Shadows from one light of each kind: a cube, a sphere, a torus and a cone on a ground
//! plane, lit by a directional light (two cascades), a spot light and a point light (a cube
//! map), each with percentage-closer filtering. Writes `shadows.png` (and, with `--gpu`,
//! `shadows_gpu.png` from the wgpu backend) into the current directory.
//!
//! `cargo run --release --example shadows [-- --fast] [-- --gpu]`; `--fast` renders a
//! small frame with small maps (what CI runs).

use limner::prelude::*;

fn build(app: &mut App, map_size: u32) -> limner::Result<()> {
    let matte = |c: [f32; 3]| Material {
        base_color: Vec4::new(c[0], c[1], c[2], 1.0),
        specular: 0.25,
        shininess: 32.0,
        ..Material::default()
    };
    let ground = app.add_mesh(shapes::plane(14.0, 14.0)?);
    let ground_material = app.add_material(matte([0.72, 0.72, 0.68]));
    app.spawn((
        Mesh3d(ground),
        MeshMaterial(ground_material),
        Transform::IDENTITY,
    ));
    let objects = [
        (
            shapes::cube(1.2)?,
            [0.85, 0.3, 0.2],
            Vec3::new(-2.2, 0.6, 0.4),
        ),
        (
            shapes::uv_sphere(0.7, 48, 24)?,
            [0.2, 0.5, 0.85],
            Vec3::new(0.0, 0.7, -1.2),
        ),
        (
            shapes::torus(0.6, 0.22, 48, 24)?,
            [0.9, 0.75, 0.2],
            Vec3::new(2.0, 0.9, 0.6),
        ),
        (
            shapes::cone(0.6, 1.5, 40)?,
            [0.3, 0.75, 0.35],
            Vec3::new(0.3, 0.75, 1.6),
        ),
    ];
    for (mesh, color, at) in objects {
        let mesh = app.add_mesh(mesh);
        let material = app.add_material(matte(color));
        let rotation = Quat::from_euler(EulerRot::YXZ, 0.5, 0.6, 0.0);
        app.spawn((
            Mesh3d(mesh),
            MeshMaterial(material),
            Transform::from_translation(at).with_rotation(rotation),
        ));
    }
    let shadows = ShadowSettings {
        pcf_radius: 2,
        ..ShadowSettings::with_map_size(map_size)
    };
    app.spawn((
        Light::directional(0.7)
            .with_color(Vec3::new(1.0, 0.97, 0.9))
            .with_shadows(ShadowSettings {
                cascades: 2,
                ..shadows
            }),
        Transform::IDENTITY.looking_to(Vec3::new(-0.6, -1.0, -0.45), Vec3::Y),
    ));
    app.spawn((
        Light::spot(40.0, 30.0, 0.35, 0.55)
            .with_color(Vec3::new(0.5, 0.7, 1.0))
            .with_shadows(shadows),
        Transform::from_xyz(3.5, 5.0, 3.0).looking_at(Vec3::new(0.5, 0.0, 0.2), Vec3::Y),
    ));
    app.spawn((
        Light::point(6.0, 12.0)
            .with_color(Vec3::new(1.0, 0.6, 0.35))
            .with_shadows(shadows),
        Transform::from_xyz(-0.6, 2.4, 0.2),
    ));
    app.world_mut().insert_resource(AmbientLight {
        color: Vec3::ONE,
        intensity: 0.12,
    });
    app.spawn((
        Camera::perspective(40f32.to_radians(), 0.1, 100.0)?
            .with_clear_color(Vec4::new(0.03, 0.03, 0.05, 1.0)),
        Transform::from_xyz(1.5, 6.0, 9.0).looking_at(Vec3::new(0.0, 0.3, 0.0), Vec3::Y),
    ));
    Ok(())
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let fast = args.iter().any(|a| a == "--fast");
    let (size, map) = if fast {
        ((320, 180), 512)
    } else {
        ((1280, 720), 2048)
    };
    let mut backends = vec![(limner::Backend::Cpu, "shadows.png")];
    if args.iter().any(|a| a == "--gpu") {
        backends.push((limner::Backend::Gpu, "shadows_gpu.png"));
    }
    for (backend, name) in backends {
        let mut app = limner::app(size.0, size.1, backend)?;
        build(&mut app, map)?;
        app.render()?.save_png(name)?;
        let stats = app.stats();
        println!(
            "wrote {name} ({}x{}, {backend}: {} shadow views, {} shadow triangles)",
            size.0, size.1, stats.shadow_views, stats.shadow_triangles
        );
    }
    Ok(())
}
