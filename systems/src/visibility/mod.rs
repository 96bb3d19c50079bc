//! Stage **Visibility**: the active camera's [`View`] and frustum culling. Reads `Camera`,
//! `GlobalTransform`, `WorldBounds`; writes `View`, `VisibleSet` and the culling counters.

pub mod shadow_views;

use bevy_ecs::prelude::*;
use glam::{Mat4, Vec3, Vec4};
use limner_engine::camera::Projection;
use limner_engine::pipeline::{
    ActiveView, Draw, FrameErrors, RenderStats, View, ViewPass, VisibleSet,
};
use limner_engine::{
    Camera, CameraTarget, GlobalTransform, LimnerError, Mesh3d, MeshMaterial, RenderTarget,
    WorldBounds,
};

/// The six planes of the view frustum, `(a, b, c, d)` with unit normals pointing inwards:
/// a point `p` is inside a plane when `a·x + b·y + c·z + d >= 0`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Frustum {
    /// Left, right, bottom, top, near, far.
    pub planes: [Vec4; 6],
}

impl Frustum {
    /// Extracts the planes from a world-to-clip matrix with depth in `[0, 1]`
    /// (Gribb & Hartmann): each plane is a sum or difference of the matrix's rows.
    pub fn from_view_projection(m: &Mat4) -> Self {
        let row = |i: usize| m.row(i);
        let (r0, r1, r2, r3) = (row(0), row(1), row(2), row(3));
        let planes = [r3 + r0, r3 - r0, r3 + r1, r3 - r1, r2, r3 - r2].map(|p| {
            let len = p.truncate().length();
            if len > 0.0 { p / len } else { p }
        });
        Self { planes }
    }

    /// Whether a sphere is at least partly inside every plane.
    pub fn intersects_sphere(&self, center: Vec3, radius: f32) -> bool {
        self.planes
            .iter()
            .all(|p| p.truncate().dot(center) + p.w >= -radius)
    }
}

/// What Visibility reads of each mesh instance: its mesh, material, world matrix and
/// bounds.
pub type MeshInstance = (
    Entity,
    &'static Mesh3d,
    Option<&'static MeshMaterial>,
    &'static GlobalTransform,
    &'static WorldBounds,
);

/// Picks the camera, builds the [`View`] and collects the draws whose world bounding sphere
/// meets the frustum, in entity order.
#[allow(clippy::too_many_arguments)]
pub fn cull_to_frustum(
    mut active: ResMut<ActiveView>,
    pass: Res<ViewPass>,
    target: Res<RenderTarget>,
    aa: Res<limner_engine::Antialiasing>,
    cameras: Query<(Entity, &Camera, &GlobalTransform)>,
    meshes: Query<MeshInstance>,
    mut visible: ResMut<VisibleSet>,
    mut stats: ResMut<RenderStats>,
    mut errors: ResMut<FrameErrors>,
) {
    visible.draws.clear();
    // This pass's camera, or the frame's: the active frame camera of the lowest order.
    let chosen = match pass.camera {
        Some(entity) => cameras.get(entity).ok(),
        None => cameras
            .iter()
            .filter(|(_, camera, _)| camera.active && camera.target == CameraTarget::Frame)
            .min_by_key(|(entity, camera, _)| (camera.order, *entity)),
    };
    let Some((camera_entity, camera, camera_global)) = chosen else {
        errors.push(LimnerError::NoCamera);
        active.0 = None;
        return;
    };
    // Supersampling renders every pixel as N×N: the viewport in the larger image.
    let n = aa.supersampling();
    let viewport = camera.viewport_in(target.width(), target.height());
    let viewport = limner_engine::Viewport {
        x: viewport.x * n,
        y: viewport.y * n,
        width: viewport.width * n,
        height: viewport.height * n,
    };
    let aspect = viewport.width.max(1) as f32 / viewport.height.max(1) as f32;
    let projection = match camera.projection_matrix(aspect) {
        Ok(p) if camera_global.is_finite() && viewport.width > 0 && viewport.height > 0 => p,
        Ok(_) => {
            errors.push(LimnerError::InvalidCamera(format!(
                "camera {camera_entity} has a non-finite transform or an empty viewport"
            )));
            active.0 = None;
            return;
        }
        Err(e) => {
            errors.push(e);
            active.0 = None;
            return;
        }
    };
    let view = camera_global.to_matrix().inverse();
    let view_projection = projection * view;
    let frustum = Frustum::from_view_projection(&view_projection);
    for (entity, mesh, material, global, bounds) in &meshes {
        stats.entities_submitted += 1;
        let inside = match bounds.0 {
            Some(s) => frustum.intersects_sphere(s.center, s.radius),
            None => true, // a mesh without vertices draws nothing; nothing to cull
        };
        if inside {
            visible.draws.push(Draw {
                entity,
                mesh: mesh.0,
                material: material.map(|m| m.0),
                world: global.0,
            });
        } else {
            stats.entities_culled += 1;
        }
    }
    visible.draws.sort_by_key(|d| d.entity);
    active.0 = Some(View {
        camera: camera_entity,
        view,
        projection,
        view_projection,
        eye: camera_global.translation(),
        forward: camera_global.forward(),
        orthographic: matches!(camera.projection, Projection::Orthographic { .. }),
        viewport,
        clear_color: camera.clear_color,
    });
}
