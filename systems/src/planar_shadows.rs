//! The book's planar projected shadows (Janke 9.5.2), a system of the Transform stage: an
//! object's shadow on a plane is the object itself flattened onto the plane by the
//! projective map `M = (n̂·L̂) I − L̂ n̂ᵀ`, with `n̂ = (n, d)` the plane `n·x + d = 0` and
//! `L̂` the light in homogeneous coordinates (`(position, 1)` for a point or spot light,
//! `(direction towards the light, 0)` for a directional one). `n̂·(M p̂) = 0` for every
//! point: each point lands where the ray from the light through it meets the plane.
//!
//! A [`PlanarShadow`] entity owns a mesh that this system rewrites every frame from its
//! caster's mesh and world matrix, drawn in its own (dark, unlit) material like any other
//! mesh, on either backend. Cheaper than shadow maps and exact, but only onto one plane.

use bevy_ecs::prelude::*;
use glam::{Mat4, Vec3, Vec4};
use limner_engine::pipeline::FrameErrors;
use limner_engine::{
    App, Assets, GlobalTransform, Light, LightKind, LimnerError, Material, Mesh, Mesh3d,
    MeshMaterial, Result, Transform,
};

/// Marks an entity whose mesh is the planar shadow of `caster` cast by `light` onto
/// `plane` (see the module docs); made by [`spawn_planar_shadow`].
#[derive(Component, Debug, Clone, Copy, PartialEq)]
pub struct PlanarShadow {
    /// The object casting the shadow (it needs a `Mesh3d`).
    pub caster: Entity,
    /// The light (it needs a `Light`).
    pub light: Entity,
    /// The plane `(n, d)`: points with `n·x + d = 0`; `n` is its side the shadow lies on.
    pub plane: Vec4,
    /// How far above the plane (along `n`, world units) the shadow is drawn, so that it does
    /// not fight the plane's own pixels in the depth test.
    pub lift: f32,
}

/// The 9.5.2 projection onto `plane = (n, d)` from `light = (x, y, z, w)` (`w = 1` a point,
/// `w = 0` a direction towards the light): `M = (plane·light) I − light planeᵀ`.
pub fn planar_shadow_matrix(plane: Vec4, light: Vec4) -> Mat4 {
    let d = plane.dot(light);
    Mat4::from_cols(
        Vec4::X * d - light * plane.x,
        Vec4::Y * d - light * plane.y,
        Vec4::Z * d - light * plane.z,
        Vec4::W * d - light * plane.w,
    )
}

/// A light in homogeneous coordinates, as [`planar_shadow_matrix`] takes it.
pub fn homogeneous_light(light: &Light, global: &GlobalTransform) -> Vec4 {
    match light.kind {
        LightKind::Directional => (-global.forward()).extend(0.0),
        LightKind::Point { .. } | LightKind::Spot { .. } => global.translation().extend(1.0),
    }
}

/// Spawns the planar shadow of `caster` from `light` onto `plane`, drawn unlit in `color`
/// (alpha below 1 blends it over the plane). Its mesh is rebuilt every frame.
pub fn spawn_planar_shadow(
    app: &mut App,
    caster: Entity,
    light: Entity,
    plane: Vec4,
    color: Vec4,
) -> Result<Entity> {
    let normal = plane.truncate();
    if !(plane.is_finite() && normal.length_squared() > 0.0) {
        return Err(LimnerError::InvalidParameter {
            name: "planar_shadow.plane",
            value: format!("{plane:?}"),
            expected: "finite, with a non-zero normal",
        });
    }
    let plane = plane / normal.length();
    let mut material = Material::unlit(color);
    if color.w < 1.0 {
        material.alpha_mode = limner_engine::AlphaMode::Blend;
    }
    let material = app.add_material(material);
    // A placeholder until the first frame flattens the caster.
    let mesh = app.add_mesh(Mesh::new(Vec::new(), Vec::new())?);
    Ok(app.spawn((
        Mesh3d(mesh),
        MeshMaterial(material),
        Transform::IDENTITY,
        PlanarShadow {
            caster,
            light,
            plane,
            lift: 1e-3,
        },
    )))
}

/// Rewrites every [`PlanarShadow`]'s mesh: its caster's world-space vertices flattened onto
/// the plane. Casters points at or beyond the light's plane of infinity (`w ≤ 0` after the
/// projection: above the light) have no shadow there; their triangles are dropped.
pub(crate) fn project_planar_shadows(
    shadows: Query<(Entity, &PlanarShadow, &Mesh3d)>,
    casters: Query<(&Mesh3d, &GlobalTransform)>,
    lights: Query<(&Light, &GlobalTransform)>,
    mut meshes: ResMut<Assets<Mesh>>,
    mut errors: ResMut<FrameErrors>,
) {
    for (entity, shadow, own) in &shadows {
        let (Ok((caster_mesh, caster)), Ok((light, light_global))) =
            (casters.get(shadow.caster), lights.get(shadow.light))
        else {
            errors.push(LimnerError::InvalidParameter {
                name: "planar_shadow",
                value: format!("{entity}"),
                expected: "a caster with a mesh and a light entity",
            });
            continue;
        };
        let Some(source) = meshes.get(caster_mesh.0) else {
            continue; // reported by update_world_bounds
        };
        if source.topology() != limner_engine::Topology::Triangles {
            continue; // lines and points cast no shadow
        }
        let m = planar_shadow_matrix(shadow.plane, homogeneous_light(light, light_global))
            * Mat4::from(caster.0);
        let lift = shadow.plane.truncate() * shadow.lift;
        let mut positions = Vec::with_capacity(source.positions().len());
        let mut keep = Vec::with_capacity(source.positions().len());
        for p in source.positions() {
            let q = m * p.extend(1.0);
            let ok = q.w > 0.0 && q.is_finite();
            keep.push(ok);
            positions.push(if ok {
                q.truncate() / q.w + lift
            } else {
                Vec3::ZERO
            });
        }
        let indices: Vec<u32> = source
            .indices()
            .chunks_exact(3)
            .filter(|t| t.iter().all(|&i| keep[i as usize]))
            .flatten()
            .copied()
            .collect();
        let normals = vec![shadow.plane.truncate(); positions.len()];
        let flattened = Mesh::new(positions, indices).and_then(|m| m.with_normals(normals));
        match (flattened, meshes.get_mut(own.0)) {
            (Ok(mesh), Some(slot)) => *slot = mesh,
            (Err(e), _) => errors.push(e),
            (_, None) => {}
        }
    }
}
