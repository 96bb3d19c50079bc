//! Morph targets (blend shapes): per-vertex offsets of a mesh's positions (and normals),
//! mixed by weights — `position = base + Σ wᵢ · Δᵢ`, as glTF's `targets` and `weights`
//! define them. The Transform stage writes the mixed mesh every frame into a copy of the
//! base mesh (`morph_meshes`), so both backends draw it as an ordinary mesh; animate the
//! weights with a clip's `morph_weight` track or by writing [`MorphWeights`].

use crate::app::App;
use crate::assets::Handle;
use crate::error::{LimnerError, Result};
use crate::mesh::{Mesh, Mesh3d};
use bevy_ecs::prelude::*;
use glam::Vec3;

/// One target: an offset per vertex of the base mesh.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct MorphTarget {
    /// Position offsets, one per vertex.
    pub positions: Vec<Vec3>,
    /// Normal offsets, one per vertex, or empty (normals unchanged by this target).
    pub normals: Vec<Vec3>,
}

/// The targets of a morphing mesh entity, its undeformed mesh and the mesh it draws.
#[derive(Component, Debug, Clone, PartialEq)]
pub struct MorphTargets {
    /// The undeformed mesh.
    pub base: Handle<Mesh>,
    /// The targets, in weight order.
    pub targets: Vec<MorphTarget>,
    /// The mixed mesh (the entity's `Mesh3d`), rewritten every frame.
    pub morphed: Handle<Mesh>,
}

/// The weight of each target (missing weights count as 0).
#[derive(Component, Debug, Clone, PartialEq, Default)]
pub struct MorphWeights(pub Vec<f32>);

/// `base + Σ wᵢ · Δᵢ` for positions, and normals likewise (renormalized), into the buffers.
pub fn mix(
    base: &Mesh,
    targets: &[MorphTarget],
    weights: &[f32],
    positions: &mut Vec<Vec3>,
    normals: &mut Vec<Vec3>,
) {
    positions.clear();
    positions.extend_from_slice(base.positions());
    normals.clear();
    normals.extend_from_slice(base.normals());
    let mut normals_moved = false;
    for (target, &w) in targets.iter().zip(weights) {
        if w == 0.0 {
            continue;
        }
        for (p, d) in positions.iter_mut().zip(&target.positions) {
            *p += w * *d;
        }
        for (n, d) in normals.iter_mut().zip(&target.normals) {
            *n += w * *d;
            normals_moved = true;
        }
    }
    if normals_moved {
        for n in normals.iter_mut() {
            *n = n.normalize_or_zero();
        }
    }
}

impl App {
    /// Makes `entity`'s mesh morphable by `targets` (each with one offset per vertex of
    /// its mesh), starting at `weights`: the entity then draws a copy of its mesh that
    /// the Transform stage mixes every frame. Fails when the entity has no `Mesh3d`, or
    /// a target has the wrong number of offsets or non-finite ones.
    pub fn add_morph_targets(
        &mut self,
        entity: Entity,
        targets: Vec<MorphTarget>,
        weights: Vec<f32>,
    ) -> Result<()> {
        let invalid = |expected: &'static str, value: String| LimnerError::InvalidParameter {
            name: "morph targets",
            value,
            expected,
        };
        let base = self
            .world()
            .get_entity(entity)
            .ok()
            .and_then(|e| e.get::<Mesh3d>())
            .map(|m| m.0)
            .ok_or_else(|| invalid("an entity with a Mesh3d", format!("{entity}")))?;
        let mesh = self
            .world()
            .resource::<crate::Assets<Mesh>>()
            .get(base)
            .ok_or_else(|| invalid("an entity whose mesh exists", format!("{entity}")))?
            .clone();
        let n = mesh.positions().len();
        for (i, t) in targets.iter().enumerate() {
            let ok_len = t.positions.len() == n && (t.normals.is_empty() || t.normals.len() == n);
            if !ok_len {
                return Err(invalid(
                    "one offset per vertex (normals: none or one per vertex)",
                    format!(
                        "target {i}: {} positions, {} normals for {n} vertices",
                        t.positions.len(),
                        t.normals.len()
                    ),
                ));
            }
            if !t.positions.iter().chain(&t.normals).all(|v| v.is_finite()) {
                return Err(invalid("finite offsets", format!("target {i}")));
            }
        }
        if !weights.iter().all(|w| w.is_finite()) {
            return Err(invalid("finite weights", format!("{weights:?}")));
        }
        let morphed = self.add_mesh(mesh);
        self.world_mut().entity_mut(entity).insert((
            Mesh3d(morphed),
            MorphTargets {
                base,
                targets,
                morphed,
            },
            MorphWeights(weights),
        ));
        Ok(())
    }
}
