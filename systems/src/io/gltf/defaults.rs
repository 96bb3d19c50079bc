//! What a scene gets when its file brings no camera or no light.
//!
//! - **Camera**: perspective, 45° vertical field of view, looking at the scene's bounds
//!   from the front (+Z, glTF's "front") and a little above (15°), at the distance where
//!   the projected corners of the bounds span [`FRAME_FILL`] (90 %) of the frame in its
//!   limiting dimension, aimed so that they are centered.
//! - **Lights**: a key directional light from the camera's upper left (intensity 3) and
//!   the neutral environment ([`Environment::neutral`], generated: a soft grey gradient
//!   brighter overhead), no other ambient light. With the metallic-roughness BRDF's `1/π`
//!   diffuse term the key light lights a white surface facing it to about 1; the
//!   environment gives every side about 0.3 more, and metals something to reflect.

use bevy_ecs::prelude::*;
use glam::{Quat, Vec3};
use limner_engine::{
    Aabb, AmbientLight, App, Camera, Environment, Light, RenderTarget, Result, ShadowSettings,
    Transform,
};

/// Vertical field of view of the default camera.
pub const DEFAULT_FOV_Y: f32 = std::f32::consts::FRAC_PI_4;

/// The share of the frame the default camera fills with the scene's bounds, in the
/// limiting dimension (width or height).
pub const FRAME_FILL: f32 = 0.9;

/// A camera framing `bounds` (or the unit cube around the origin when there are none) in
/// a frame of `aspect` = width / height (see the module docs).
pub fn default_camera(bounds: Option<Aabb>, aspect: f32) -> Result<(Camera, Transform)> {
    let bounds = bounds.unwrap_or(Aabb {
        min: Vec3::splat(-1.0),
        max: Vec3::splat(1.0),
    });
    let aspect = if aspect.is_finite() && aspect > 0.0 {
        aspect
    } else {
        1.0
    };
    let center = bounds.center();
    let half = bounds.half_extents().max(Vec3::splat(1e-4));
    let radius = half.length();
    // From the target towards the eye, and the view's basis.
    let back = Quat::from_rotation_x(-15f32.to_radians()) * Vec3::Z;
    let forward = -back;
    let right = forward.cross(Vec3::Y).normalize();
    let up = right.cross(forward);
    let tan = (DEFAULT_FOV_Y * 0.5).tan();
    let corners: [Vec3; 8] = std::array::from_fn(|i| {
        Vec3::new(
            if i & 1 == 0 { -half.x } else { half.x },
            if i & 2 == 0 { -half.y } else { half.y },
            if i & 4 == 0 { -half.z } else { half.z },
        )
    });
    // The corners' extent in normalized device coordinates, seen from `distance` along
    // `back` from `target`: (min x, max x, min y, max y).
    let extent = |target: Vec3, distance: f32| {
        let eye = target + back * distance;
        let mut e = [f32::MAX, f32::MIN, f32::MAX, f32::MIN];
        for c in corners {
            let d = center + c - eye;
            let depth = d.dot(forward).max(1e-6);
            let x = d.dot(right) / (depth * tan * aspect);
            let y = d.dot(up) / (depth * tan);
            e = [e[0].min(x), e[1].max(x), e[2].min(y), e[3].max(y)];
        }
        e
    };
    let fill = |e: [f32; 4]| ((e[1] - e[0]) * 0.5).max((e[3] - e[2]) * 0.5);
    // The nearest distance that keeps every corner in front of the eye.
    let closest = corners.iter().map(|c| c.dot(back)).fold(f32::MIN, f32::max) + radius * 1e-3;
    // The distance where the fill is FRAME_FILL (it shrinks as the distance grows), by
    // bisection.
    let fit = |target: Vec3| {
        let (mut lo, mut hi) = (closest - (target - center).dot(back), radius / tan);
        while fill(extent(target, hi)) > FRAME_FILL {
            hi *= 2.0;
        }
        for _ in 0..50 {
            let mid = 0.5 * (lo + hi);
            if fill(extent(target, mid)) > FRAME_FILL {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        hi
    };
    // The aim moved sideways so that the projected bounds are centered.
    let recenter = |target: Vec3, distance: f32| {
        let e = extent(target, distance);
        let depth = (center - (target + back * distance)).dot(forward);
        target
            + right * (0.5 * (e[0] + e[1]) * depth * tan * aspect)
            + up * (0.5 * (e[2] + e[3]) * depth * tan)
    };
    let mut target = center;
    let mut distance = fit(target);
    // Centering changes the fill a little, and the fill the centering: a few rounds.
    for _ in 0..8 {
        target = recenter(target, distance);
        distance = fit(target);
    }
    let eye = target + back * distance;
    let depths = corners.map(|c| (center + c - eye).dot(forward));
    let nearest = depths.iter().copied().fold(f32::MAX, f32::min);
    let farthest = depths.iter().copied().fold(f32::MIN, f32::max);
    let near = (nearest * 0.5).max(distance * 1e-3);
    let far = farthest * 1.5 + radius;
    let camera = Camera::perspective(DEFAULT_FOV_Y, near, far)?;
    Ok((
        camera,
        Transform::from_translation(eye).looking_to(forward, Vec3::Y),
    ))
}

/// Adds the default light rig, aimed relative to the camera at `camera` (a transform
/// looking at the scene): the key light, and the neutral environment unless the scene
/// has an [`Environment`] already. Returns the key light's entity.
pub fn add_default_lights(app: &mut App, camera: &Transform) -> Entity {
    let forward = camera.forward();
    let right = forward.cross(Vec3::Y).normalize_or(Vec3::X);
    let up = right.cross(forward).normalize_or(Vec3::Y);
    let key = (forward - right * 0.6 - up * 0.8).normalize();
    app.world_mut().insert_resource(AmbientLight {
        color: Vec3::ONE,
        intensity: 0.0,
    });
    if !app.world().contains_resource::<Environment>() {
        app.world_mut().insert_resource(Environment::neutral());
    }
    app.spawn((
        Light::directional(3.0),
        Transform::default().looking_to(key, Vec3::Y),
    ))
}

/// Turns shadows on, with `settings`, for every light of the scene; returns how many
/// lights now cast shadows.
pub fn cast_shadows(app: &mut App, settings: ShadowSettings) -> Result<usize> {
    settings.validate()?;
    let world = app.world_mut();
    let mut query = world.query::<&mut Light>();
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
            let target = app.world().resource::<RenderTarget>();
            let aspect = target.width() as f32 / target.height() as f32;
            let (camera, transform) = default_camera(scene.bounds, aspect)?;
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
