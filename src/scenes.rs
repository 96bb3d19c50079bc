//! Ready-made scenes, shared by the examples, the `limner` binary and the tests.

use crate::Result;
use crate::prelude::*;

/// The `spinning_cube` scene: a checker-textured cube spinning at the origin and a sphere
/// orbiting it, lit by a warm point light and a cool directional light, over a ground plane.
pub fn spinning_cube(app: &mut App) -> Result<()> {
    let checker =
        Texture::checker(8, 16, [235, 225, 200, 255], [40, 90, 160, 255])?.with_sampler(Sampler {
            filter: FilterMode::Nearest,
            ..Sampler::default()
        });
    let checker = app.add_texture(checker);

    let cube = app.add_mesh(shapes::cube(1.2)?);
    let cube_material = app.add_material(Material {
        base_color_texture: Some(checker.into()),
        shininess: 48.0,
        ..Material::default()
    });
    app.spawn((
        Mesh3d(cube),
        MeshMaterial(cube_material),
        Transform::from_xyz(0.0, 0.9, 0.0).with_rotation(Quat::from_euler(
            EulerRot::YXZ,
            0.6,
            0.4,
            0.0,
        )),
        Spin {
            axis: Vec3::new(0.3, 1.0, 0.1),
            speed: 1.2,
        },
    ));

    let sphere = app.add_mesh(shapes::uv_sphere(0.45, 32, 16)?);
    let sphere_material = app.add_material(Material {
        base_color: Vec4::new(0.85, 0.25, 0.2, 1.0),
        specular: 0.6,
        shininess: 64.0,
        ..Material::default()
    });
    app.spawn((
        Mesh3d(sphere),
        MeshMaterial(sphere_material),
        Transform::from_xyz(2.0, 0.6, 0.0),
        Orbit {
            center: Vec3::new(0.0, 0.6, 0.0),
            radius: 2.0,
            speed: 0.8,
            phase: 1.0,
        },
    ));

    let ground = app.add_mesh(shapes::plane(8.0, 8.0)?);
    let ground_material = app.add_material(Material {
        base_color: Vec4::new(0.35, 0.4, 0.35, 1.0),
        specular: 0.05,
        ..Material::default()
    });
    app.spawn((
        Mesh3d(ground),
        MeshMaterial(ground_material),
        Transform::IDENTITY,
    ));

    app.spawn((
        Light::point(9.0, 20.0)
            .with_color(Vec3::new(1.0, 0.85, 0.6))
            .with_shadows(ShadowSettings::with_map_size(1024)),
        Transform::from_xyz(-2.0, 3.5, 2.5),
    ));
    app.spawn((
        Light::directional(0.6)
            .with_color(Vec3::new(0.6, 0.7, 1.0))
            .with_shadows(ShadowSettings::default()),
        Transform::IDENTITY.looking_to(Vec3::new(0.5, -1.0, -0.4), Vec3::Y),
    ));
    app.world_mut().insert_resource(AmbientLight {
        color: Vec3::ONE,
        intensity: 0.08,
    });
    app.spawn((
        Camera::perspective(45f32.to_radians(), 0.1, 100.0)?
            .with_clear_color(Vec4::new(0.02, 0.02, 0.035, 1.0)),
        Transform::from_xyz(0.0, 3.0, 6.5).looking_at(Vec3::new(0.0, 0.6, 0.0), Vec3::Y),
    ));
    Ok(())
}

/// The standard benchmark scene of `BENCHMARK.md` ("spheres"): 10 × 10 UV spheres of
/// radius 0.42 on a grid, one mesh and material per sphere, one directional light, and a
/// camera that [`spheres_camera`] moves every frame. Output is linear UNORM, not sRGB. Output is linear UNORM, not sRGB.
pub struct Spheres {
    /// The camera entity (move it with [`spheres_camera`]).
    pub camera: Entity,
    /// Triangles in the scene.
    pub triangles: usize,
}

/// Sectors of each sphere for a requested total of `triangles`: the even number nearest
/// `sqrt(triangles / 100)`, at least 4 (10k → 10, 100k → 32, 1M → 100).
pub fn spheres_segments(triangles: usize) -> u32 {
    let s = (triangles as f64 / 100.0).sqrt();
    (((s / 2.0).round() * 2.0) as u32).max(4)
}

/// Builds the "spheres" scene with about `triangles` triangles in total.
pub fn spheres(app: &mut App, triangles: usize) -> Result<Spheres> {
    let seg = spheres_segments(triangles);
    let sphere = shapes::uv_sphere(0.42, seg, seg / 2 + 1)?;
    let per_sphere = sphere.triangle_count();
    for i in 0..10u32 {
        for j in 0..10u32 {
            let (fi, fj) = (i as f32, j as f32);
            let albedo = Vec3::new(
                0.25 + 0.7 * fi / 9.0,
                0.35 + 0.3 * ((i + j) % 3) as f32 / 2.0,
                0.25 + 0.7 * fj / 9.0,
            );
            let mesh = app.add_mesh(sphere.clone());
            let material = app.add_material(Material {
                base_color: albedo.extend(1.0),
                shading: ShadingModel::Phong,
                specular_model: SpecularModel::BlinnPhong,
                ambient: 0.08,
                diffuse: 0.92,
                specular: 0.5,
                shininess: 32.0,
                ..Material::default()
            });
            app.spawn((
                Mesh3d(mesh),
                MeshMaterial(material),
                Transform::from_xyz((fi - 4.5) * 1.0, 0.42, (fj - 4.5) * 1.0),
            ));
        }
    }
    app.world_mut().insert_resource(AmbientLight {
        color: Vec3::ONE,
        intensity: 1.0,
    });
    // As BENCHMARK.md says (and the peers do): linear values straight to RGBA8 UNORM.
    app.world_mut().insert_resource(OutputEncoding::Linear);
    let to_light = Vec3::new(0.4, 1.0, 0.3).normalize();
    app.spawn((
        Light::directional(1.0),
        Transform::IDENTITY.looking_to(-to_light, Vec3::Y),
    ));
    let camera = app.spawn((
        Camera::perspective(45f32.to_radians(), 0.1, 100.0)?
            .with_clear_color(Vec4::new(0.05, 0.05, 0.08, 1.0)),
        spheres_camera(0),
    ));
    Ok(Spheres {
        camera,
        triangles: per_sphere * 100,
    })
}

/// The benchmark camera at frame `frame`: eye `(11 cos a, 6.5, 11 sin a)` with
/// `a = 0.35 + 0.01 · frame`, looking at the origin.
pub fn spheres_camera(frame: u64) -> Transform {
    let a = 0.35 + 0.01 * frame as f32;
    Transform::from_xyz(11.0 * a.cos(), 6.5, 11.0 * a.sin()).looking_at(Vec3::ZERO, Vec3::Y)
}

/// What shadows cost on the [`spheres`] scene: a ground plane under the spheres (which
/// touch it) and a 2048² shadow map with the default settings for its directional light.
pub fn spheres_shadows(app: &mut App) -> Result<()> {
    let ground = app.add_mesh(shapes::plane(14.0, 14.0)?);
    let gray = app.add_material(Material::from_color(Vec4::new(0.5, 0.5, 0.5, 1.0)));
    app.spawn((Mesh3d(ground), MeshMaterial(gray), Transform::IDENTITY));
    let world = app.world_mut();
    for mut light in world.query::<&mut Light>().iter_mut(world) {
        light.shadows = Some(ShadowSettings::default());
    }
    Ok(())
}

/// The names [`by_name`] knows.
pub const NAMES: [&str; 2] = ["spinning_cube", "spheres"];

/// A built scene and how it moves from frame to frame.
#[derive(Debug, Clone, Copy)]
pub enum Animated {
    /// Time advanced by `1/fps` s per frame (the spinning cube, glTF animations).
    Clock {
        /// Frames per second.
        fps: f32,
    },
    /// [`spheres`], its camera set for each frame number.
    Spheres {
        /// The camera entity.
        camera: Entity,
    },
}

impl Animated {
    /// Gets the scene ready to render frame number `frame` (0 is the first).
    pub fn advance(&self, app: &mut App, frame: u64) -> Result<()> {
        match *self {
            Animated::Clock { fps } => {
                if frame > 0 {
                    app.update(1.0 / fps)?;
                }
            }
            Animated::Spheres { camera } => {
                if let Some(mut t) = app.world_mut().get_mut::<Transform>(camera) {
                    *t = spheres_camera(frame);
                }
            }
        }
        Ok(())
    }
}

/// Builds the scene called `name` (one of [`NAMES`]); `triangles` sizes the spheres scene.
pub fn by_name(name: &str, app: &mut App, triangles: usize) -> Result<Animated> {
    match name {
        "spinning_cube" => spinning_cube(app).map(|()| Animated::Clock { fps: 30.0 }),
        "spheres" => spheres(app, triangles).map(|s| Animated::Spheres { camera: s.camera }),
        _ => Err(crate::LimnerError::InvalidParameter {
            name: "scene",
            value: name.to_string(),
            expected: "one of: spinning_cube, spheres",
        }),
    }
}
