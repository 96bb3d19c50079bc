//! Visibility for the shadow views: for every shadow-casting light, the depth-only views
//! that Projection and Rasterization render into shadow maps, and the casters each view
//! sees (frustum culled like the camera's draws).
//!
//! - A **directional** light gets 1–4 orthographic cascades. The camera's depth range,
//!   clamped to the scene's bounds and the light's `max_distance`, is split by the
//!   practical split scheme (half logarithmic, half uniform); each slice of the camera
//!   frustum is enclosed in a sphere (its size does not change as the camera turns) and the
//!   map is centred on it, snapped to whole texels so shadows do not crawl as the camera
//!   moves. The map's near plane reaches back to the nearest caster, inside the view or not.
//! - A **spot** light gets one perspective map around its cone.
//! - A **point** light gets six perspective cube faces. Each face's field of view is a
//!   little wider than 90° so that the PCF kernel of a point near a face's border stays
//!   inside that face: the cube has no seams.

use bevy_ecs::prelude::*;
use glam::{Mat4, Vec3};
use limner_engine::pipeline::{
    ActiveView, Draw, LightShadow, LightShadowKind, RenderStats, ShadowView, ShadowViews, View,
};
use limner_engine::{GlobalTransform, Light, LightKind, ShadowSettings};

use super::{Frustum, MeshInstance};

/// Weight of the logarithmic split against the uniform one (the practical split scheme).
const SPLIT_LAMBDA: f32 = 0.5;

/// Widest half-angle a spot light's single map covers (a wider cone is clipped there).
const MAX_SPOT_HALF_ANGLE: f32 = 85.0 * std::f32::consts::PI / 180.0;

/// The cube faces' axes and up vectors, in the order the shadow lookup picks them
/// (+X, −X, +Y, −Y, +Z, −Z).
pub const CUBE_FACES: [(Vec3, Vec3); 6] = [
    (Vec3::X, Vec3::NEG_Y),
    (Vec3::NEG_X, Vec3::NEG_Y),
    (Vec3::Y, Vec3::Z),
    (Vec3::NEG_Y, Vec3::NEG_Z),
    (Vec3::Z, Vec3::NEG_Y),
    (Vec3::NEG_Z, Vec3::NEG_Y),
];

/// A caster candidate: its draw and world bounding sphere.
type Caster = (Draw, Vec3, f32);

/// The allocations of [`fit_shadow_views`]' per-frame lists, kept empty between frames.
#[derive(Default)]
pub struct ShadowLists {
    casting: Vec<(Entity, &'static Light, &'static GlobalTransform)>,
    casters: Vec<Caster>,
    /// The vector of views that held the frame before last's.
    views: Vec<ShadowView>,
}

/// Builds the frame's [`ShadowViews`]: the views of every valid shadow-casting light, in
/// entity order, and their casters. Lights without casters, or frames without a camera
/// view, have none. Invalid lights are skipped here and reported by Shading.
pub fn fit_shadow_views(
    active: Res<ActiveView>,
    lights: Query<(Entity, &Light, &GlobalTransform)>,
    meshes: Query<MeshInstance>,
    mut shadows: ResMut<ShadowViews>,
    mut stats: ResMut<RenderStats>,
    mut lists: Local<ShadowLists>,
) {
    let shadows = &mut *shadows;
    shadows.lights.clear();
    // Keep the views' caster vectors between frames, and the vector of views: this frame's
    // go into last frame's spare one.
    let lists = &mut *lists;
    let mut old_views = std::mem::replace(&mut shadows.views, std::mem::take(&mut lists.views));
    let Some(camera) = active.0 else {
        return;
    };
    // Last frame's allocations (crate::recycle), refilled.
    let mut casting: Vec<(Entity, &Light, &GlobalTransform)> =
        crate::recycle::recycle(std::mem::take(&mut lists.casting));
    casting.extend(lights.iter().filter(|(_, light, global)| {
        light.shadows.is_some() && light.validate().is_ok() && global.is_finite()
    }));
    if casting.is_empty() {
        lists.casting = crate::recycle::recycle(casting);
        return;
    }
    // Entities are unique: an unstable sort gives the same order, in place.
    casting.sort_unstable_by_key(|(entity, _, _)| *entity);
    let casters = &mut lists.casters;
    casters.clear();
    casters.extend(
        meshes
            .iter()
            .filter_map(|(entity, mesh, material, global, bounds)| {
                let sphere = bounds.0?;
                (global.is_finite() && sphere.center.is_finite() && sphere.radius.is_finite()).then(
                    || {
                        let draw = Draw {
                            entity,
                            mesh: mesh.0,
                            material: material.map(|m| m.0),
                            world: global.0,
                        };
                        (draw, sphere.center, sphere.radius)
                    },
                )
            }),
    );
    if casters.is_empty() {
        lists.casting = crate::recycle::recycle(casting);
        return;
    }
    casters.sort_unstable_by_key(|c| c.0.entity);
    old_views.reverse();
    for &(entity, light, global) in &casting {
        let settings = light.shadows.expect("filtered");
        let first_view = shadows.views.len() as u32;
        let mut add = |view_projection: Mat4, shape: ViewShape| {
            let mut casters_of_view = old_views.pop().map(|v| v.casters).unwrap_or_default();
            casters_of_view.clear();
            let frustum = Frustum::from_view_projection(&view_projection);
            casters_of_view.extend(
                casters
                    .iter()
                    .filter(|(_, c, r)| frustum.intersects_sphere(*c, *r))
                    .map(|c| c.0),
            );
            shadows.views.push(ShadowView {
                view_projection,
                size: settings.map_size,
                texel: shape.texel,
                orthographic: shape.orthographic,
                forward: shape.forward,
                origin: shape.origin,
                casters: casters_of_view,
            });
        };
        let kind = match light.kind {
            LightKind::Directional => {
                let Some(cascades) = fit_cascades(&camera, global.forward(), &settings, casters)
                else {
                    continue;
                };
                let mut splits = [0.0; 4];
                for (i, (vp, shape, far)) in cascades.used().enumerate() {
                    splits[i] = far;
                    add(vp, shape);
                }
                LightShadowKind::Cascades { splits }
            }
            LightKind::Spot {
                range, outer_angle, ..
            } => {
                let position = global.translation();
                let forward = global.forward();
                let Some((near, far)) = depth_range(position, range, casters) else {
                    continue;
                };
                let half = widened(outer_angle.tan(), &settings)
                    .atan()
                    .min(MAX_SPOT_HALF_ANGLE);
                let (vp, shape) = perspective_view(
                    position,
                    forward,
                    up_for(forward),
                    half,
                    near,
                    far,
                    &settings,
                );
                add(vp, shape);
                LightShadowKind::Spot
            }
            LightKind::Point { range } => {
                let position = global.translation();
                let Some((near, far)) = depth_range(position, range, casters) else {
                    continue;
                };
                let half = widened(1.0, &settings).atan();
                for (axis, up) in CUBE_FACES {
                    let (vp, shape) =
                        perspective_view(position, axis, up, half, near, far, &settings);
                    add(vp, shape);
                }
                LightShadowKind::Cube { position }
            }
        };
        let view_count = shadows.views.len() as u32 - first_view;
        shadows.lights.push(LightShadow {
            light: entity,
            settings,
            kind,
            first_view,
            view_count,
        });
    }
    lists.casting = crate::recycle::recycle(casting);
    old_views.clear();
    lists.views = old_views;
    stats.shadow_views += shadows.views.len() as u64;
}

/// The parts of a [`ShadowView`] besides its matrix and casters.
#[derive(Default)]
struct ViewShape {
    texel: f32,
    orthographic: bool,
    forward: Vec3,
    origin: Vec3,
}

/// `tan` of a half-angle widened so that `pcf_radius + 1` texels fit beyond it on each side.
fn widened(tan_half: f32, settings: &ShadowSettings) -> f32 {
    let size = settings.map_size as f32;
    let margin = 2.0 * (settings.pcf_radius as f32 + 1.0);
    tan_half * size / (size - margin)
}

/// An up vector not parallel to `forward`.
fn up_for(forward: Vec3) -> Vec3 {
    if forward.cross(Vec3::Y).length_squared() > 1e-6 {
        Vec3::Y
    } else {
        Vec3::Z
    }
}

/// A square perspective view from `position` along `forward`.
fn perspective_view(
    position: Vec3,
    forward: Vec3,
    up: Vec3,
    half_angle: f32,
    near: f32,
    far: f32,
    settings: &ShadowSettings,
) -> (Mat4, ViewShape) {
    let view = glam::camera::rh::view::look_to_mat4(position, forward, up);
    let projection = glam::camera::rh::proj::directx::perspective(2.0 * half_angle, 1.0, near, far);
    let shape = ViewShape {
        texel: 2.0 * half_angle.tan() / settings.map_size as f32,
        orthographic: false,
        forward,
        origin: position,
    };
    (projection * view, shape)
}

/// Near and far distances for a light at `position` that cover every caster within
/// `range`; `None` if no caster is in range.
fn depth_range(position: Vec3, range: f32, casters: &[Caster]) -> Option<(f32, f32)> {
    let mut nearest = f32::INFINITY;
    let mut farthest = 0.0f32;
    for (_, center, radius) in casters {
        let d = center.distance(position);
        if d - radius > range {
            continue;
        }
        nearest = nearest.min(d - radius);
        farthest = farthest.max(d + radius);
    }
    if farthest <= 0.0 {
        return None;
    }
    let far = farthest.min(range) * 1.01;
    // Casters closer than `near` are clipped away; the ratio bounds the depth precision lost.
    let near = (nearest * 0.5).max(far * 1e-4);
    Some((near, far))
}

/// The cascades of a directional light shining along `direction`: per cascade its
/// world-to-clip matrix, shape and the far camera depth it covers.
fn fit_cascades(
    camera: &View,
    direction: Vec3,
    settings: &ShadowSettings,
    casters: &[Caster],
) -> Option<Cascades> {
    let direction = direction.try_normalize()?;
    let inverse = camera.view_projection.inverse();
    let rays = [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)].map(|(x, y)| {
        (
            inverse.project_point3(Vec3::new(x, y, 0.0)),
            inverse.project_point3(Vec3::new(x, y, 1.0)),
        )
    });
    let depth = |p: Vec3| (p - camera.eye).dot(camera.forward);
    let (camera_near, camera_far) = (depth(rays[0].0), depth(rays[0].1));
    if !(camera_far > camera_near && camera_near.is_finite() && camera_far.is_finite()) {
        return None;
    }
    // Receivers exist only where the scene is.
    let (mut scene_near, mut scene_far) = (f32::INFINITY, f32::NEG_INFINITY);
    for (_, center, radius) in casters {
        let d = depth(*center);
        scene_near = scene_near.min(d - radius);
        scene_far = scene_far.max(d + radius);
    }
    let start = camera_near.max(scene_near);
    let end = camera_far.min(scene_far).min(settings.max_distance);
    if end.is_nan() || start.is_nan() || end <= start {
        return None;
    }
    let n = settings.cascades.clamp(1, 4) as usize;
    let split = |i: usize| -> f32 {
        let t = i as f32 / n as f32;
        let uniform = start + (end - start) * t;
        if start > 0.0 {
            SPLIT_LAMBDA * start * (end / start).powf(t) + (1.0 - SPLIT_LAMBDA) * uniform
        } else {
            uniform
        }
    };
    let at_depth = |(near, far): (Vec3, Vec3), d: f32| {
        near + (far - near) * ((d - camera_near) / (camera_far - camera_near))
    };
    let rotation = glam::camera::rh::view::look_to_mat4(Vec3::ZERO, direction, up_for(direction));
    let nearest_caster = casters
        .iter()
        .map(|(_, c, r)| c.dot(direction) - r)
        .fold(f32::INFINITY, f32::min);
    let size = settings.map_size as f32;
    let mut cascades = Cascades::default();
    for i in 0..n {
        let (d0, d1) = (split(i), if i + 1 == n { end } else { split(i + 1) });
        let corners: [Vec3; 8] = std::array::from_fn(|k| {
            let ray = rays[k / 2];
            at_depth(ray, if k % 2 == 0 { d0 } else { d1 })
        });
        let center = corners.iter().copied().sum::<Vec3>() / corners.len() as f32;
        let radius = corners
            .iter()
            .map(|c| c.distance(center))
            .fold(0.0f32, f32::max)
            .max(1e-3);
        let texel = 2.0 * radius / size;
        // The centre in light space, snapped to whole texels.
        let c = rotation.transform_point3(center);
        let (cx, cy) = ((c.x / texel).floor() * texel, (c.y / texel).floor() * texel);
        let reach = center.dot(direction);
        let pad = radius * 0.01 + texel;
        let near = nearest_caster.min(reach - radius) - pad;
        let far = reach + radius + pad;
        let projection = glam::camera::rh::proj::directx::orthographic(
            cx - radius,
            cx + radius,
            cy - radius,
            cy + radius,
            near,
            far,
        );
        let shape = ViewShape {
            texel,
            orthographic: true,
            forward: direction,
            origin: Vec3::ZERO,
        };
        cascades.views[i] = (projection * rotation, shape, d1);
        cascades.count = i + 1;
    }
    Some(cascades)
}

/// Up to four cascades, in a fixed array (fitted every frame: no allocation).
#[derive(Default)]
struct Cascades {
    /// Each cascade's matrix, shape and far depth; the first `count` are used.
    views: [(Mat4, ViewShape, f32); 4],
    count: usize,
}

impl Cascades {
    fn used(self) -> impl Iterator<Item = (Mat4, ViewShape, f32)> {
        self.views.into_iter().take(self.count)
    }
}
