//! Scene authoring in a few lines: the common spawns (an object, a light, a camera looking
//! at a point) as one call each, so that a small scene reads like its description. Each
//! returns the entity; add more components to it with `app.world_mut().entity_mut(e)`.

use crate::app::App;
use crate::camera::Camera;
use crate::error::Result;
use crate::light::Light;
use crate::material::{Material, MeshMaterial};
use crate::mesh::{Mesh, Mesh3d};
use crate::transform::Transform;
use bevy_ecs::prelude::*;
use glam::Vec3;

impl App {
    /// Adds `mesh` and `material` as assets and spawns an entity drawing them at
    /// `transform`.
    pub fn spawn_object(&mut self, mesh: Mesh, material: Material, transform: Transform) -> Entity {
        let mesh = self.add_mesh(mesh);
        let material = self.add_material(material);
        self.spawn((Mesh3d(mesh), MeshMaterial(material), transform))
    }

    /// Spawns a directional light shining along `direction` (it need not be normalized;
    /// any non-zero vector).
    pub fn spawn_sun(&mut self, light: Light, direction: Vec3) -> Entity {
        let up = if direction.cross(Vec3::Y).length_squared() < 1e-12 {
            Vec3::Z
        } else {
            Vec3::Y
        };
        self.spawn((light, Transform::IDENTITY.looking_to(direction, up)))
    }

    /// Spawns a point (or any) light at `position`.
    pub fn spawn_light_at(&mut self, light: Light, position: Vec3) -> Entity {
        self.spawn((light, Transform::from_translation(position)))
    }

    /// Spawns a perspective camera (`fov_y_degrees` vertical field of view, near 0.1, far
    /// 1000) at `eye` looking at `target`, +Y up. Fails on a field of view outside
    /// 0..180° or `eye == target`.
    pub fn spawn_camera_looking_at(
        &mut self,
        eye: Vec3,
        target: Vec3,
        fov_y_degrees: f32,
    ) -> Result<Entity> {
        let camera = Camera::perspective(fov_y_degrees.to_radians(), 0.1, 1000.0)?;
        let forward = target - eye;
        if !(forward.length_squared() > 0.0 && forward.is_finite()) {
            return Err(crate::LimnerError::InvalidCamera(format!(
                "the eye {eye} and the target {target} must be distinct finite points"
            )));
        }
        let up = if forward.cross(Vec3::Y).length_squared() < 1e-12 * forward.length_squared() {
            Vec3::NEG_Z
        } else {
            Vec3::Y
        };
        Ok(self.spawn((
            camera,
            Transform::from_translation(eye).looking_at(target, up),
        )))
    }
}
