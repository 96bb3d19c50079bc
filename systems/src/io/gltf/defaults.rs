//! What a scene gets when its file brings no camera or no light.
//!
//! - **Camera**: perspective, 45° vertical field of view, looking at the center of the
//!   scene's bounds from the front (+Z, glTF's "front") and a little above (15°), far
//!   enough back that the bounding sphere fills the view.
//! - **Lights**: a key directional light from the camera's upper left (intensity 3), a
//!   fill light from the right (intensity 1) and ambient light 0.2, all white. With the
//!   metallic-roughness BRDF's `1/π` diffuse term this lights a white surface facing the
//!   key light to about 1.

use bevy_ecs::prelude::*;
use glam::{Quat, Vec3};
use limner_engine::{Aabb, AmbientLight, App, Camera, Light, Result, ShadowSettings, Transform};

/// Vertical field of view of the default camera.
pub const DEFAULT_FOV_Y: f32 = std::f32::consts::FRAC_PI_4;

/// A camera framing `bounds` (or the unit cube around the origin when there are none).
pub fn default_camera(bounds: Option<Aabb>) -> Result<(Camera, Transform)> {
    let bounds = bounds.unwrap_or(Aabb {
        min: Vec3::splat(-1.0),
        max: Vec3::splat(1.0),
    });
    let center = bounds.center();
    let radius = bounds.half_extents().length().max(1e-4);
    let distance = radius / (DEFAULT_FOV_Y * 0.5).sin() * 1.05;
    let direction = Quat::from_rotation_x(-15f32.to_radians()) * Vec3::Z;
    let eye = center + direction * distance;
    let near = (distance - radius * 1.5).max(distance * 1e-3);
    let far = distance + radius * 1.5;
    let camera = Camera::perspective(DEFAULT_FOV_Y, near, far)?;
    Ok((
        camera,
        Transform::from_translation(eye).looking_at(center, Vec3::Y),
    ))
}

/// Adds the default light rig, aimed relative to the camera at `camera` (a transform
/// looking at the scene); returns the light entities.
pub fn add_default_lights(app: &mut App, camera: &Transform) -> Vec<Entity> {
    let forward = camera.forward();
    let right = forward.cross(Vec3::Y).normalize_or(Vec3::X);
    let up = right.cross(forward).normalize_or(Vec3::Y);
    let key = (forward - right * 0.6 - up * 0.8).normalize();
    let fill = (forward + right * 0.9 - up * 0.2).normalize();
    app.world_mut().insert_resource(AmbientLight {
        color: Vec3::ONE,
        intensity: 0.2,
    });
    let key = app.spawn((
        Light::directional(3.0),
        Transform::default().looking_to(key, Vec3::Y),
    ));
    let fill = app.spawn((
        Light::directional(1.0),
        Transform::default().looking_to(fill, Vec3::Y),
        FillLight,
    ));
    vec![key, fill]
}

/// Marks the default rig's fill light: it only softens the key light's shading, so
/// [`cast_shadows`] leaves it without shadows (two shadows of every object would look wrong
/// and cost twice as much).
#[derive(Component, Debug, Clone, Copy, Default)]
pub struct FillLight;

/// Turns shadows on, with `settings`, for every light of the scene except default fill
/// lights ([`FillLight`]); returns how many lights now cast shadows.
pub fn cast_shadows(app: &mut App, settings: ShadowSettings) -> Result<usize> {
    settings.validate()?;
    let world = app.world_mut();
    let mut query = world.query_filtered::<&mut Light, Without<FillLight>>();
    let mut count = 0;
    for mut light in query.iter_mut(world) {
        light.shadows = Some(settings);
        count += 1;
    }
    Ok(count)
}

/// Which camera renders a spawned glTF scene.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum CameraChoice {
    /// The file's first camera if it has one, else [`CameraChoice::Auto`].
    #[default]
    FileOrAuto,
    /// The default camera framing the scene (see the module docs).
    Auto,
    /// The file's camera `n`, in node order (`SpawnedScene::cameras`).
    Index(usize),
}

impl std::str::FromStr for CameraChoice {
    type Err = limner_engine::LimnerError;
    fn from_str(s: &str) -> Result<Self> {
        match s {
            "auto" => Ok(Self::Auto),
            "file" => Ok(Self::FileOrAuto),
            n => n.parse().map(Self::Index).map_err(|_| {
                limner_engine::LimnerError::InvalidParameter {
                    name: "camera",
                    value: s.to_owned(),
                    expected: "a camera index (0, 1, ...), auto or file",
                }
            }),
        }
    }
}

/// Makes a spawned scene ready to render: activates the chosen camera (or adds the default
/// one) and adds the default light rig when the file has no lights. Returns the camera.
pub fn set_up_view(
    app: &mut App,
    scene: &super::SpawnedScene,
    choice: CameraChoice,
) -> Result<Entity> {
    let file_camera = match choice {
        CameraChoice::Auto => None,
        CameraChoice::FileOrAuto => scene.cameras.first().copied(),
        CameraChoice::Index(n) => Some(*scene.cameras.get(n).ok_or_else(|| {
            limner_engine::LimnerError::InvalidParameter {
                name: "camera",
                value: n.to_string(),
                expected: if scene.cameras.is_empty() {
                    "auto: the file has no cameras"
                } else {
                    "an index below the file's camera count"
                },
            }
        })?),
    };
    let (camera, view) = match file_camera {
        Some(entity) => {
            if let Some(mut camera) = app.world_mut().get_mut::<Camera>(entity) {
                camera.active = true;
            }
            // The rig is aimed from the camera's world placement at time 0.
            let world = camera_world(app, entity);
            (entity, world)
        }
        None => {
            let (camera, transform) = default_camera(scene.bounds)?;
            (app.spawn((camera, transform)), transform)
        }
    };
    if scene.lights.is_empty() {
        add_default_lights(app, &view);
    }
    Ok(camera)
}

/// The world placement of `entity` from its parents' local transforms (before any frame ran).
fn camera_world(app: &App, entity: Entity) -> Transform {
    let mut matrix = glam::Mat4::IDENTITY;
    let mut at = Some(entity);
    while let Some(e) = at {
        let local = app.world().get::<Transform>(e).copied().unwrap_or_default();
        matrix = local.to_matrix() * matrix;
        at = app
            .world()
            .get::<bevy_ecs::prelude::ChildOf>(e)
            .map(|p| p.parent());
    }
    let (scale, rotation, translation) = matrix.to_scale_rotation_translation();
    Transform {
        translation,
        rotation,
        scale,
    }
}
