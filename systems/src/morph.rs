//! Stage **Transform** (first): mixing morph targets. Every entity with [`MorphTargets`]
//! gets its drawn mesh rewritten as `base + Σ wᵢ · Δᵢ` for its [`MorphWeights`], in the
//! mesh's local space, before skinning and bounds; both backends then draw it as any mesh
//! (the GPU backend re-uploads it when its version changes).

use bevy_ecs::prelude::*;
use glam::Vec3;
use limner_engine::morph::mix;
use limner_engine::pipeline::FrameErrors;
use limner_engine::{Assets, LimnerError, Mesh, MorphTargets, MorphWeights};

/// Buffers reused from frame to frame.
#[derive(Default)]
pub struct MorphScratch {
    positions: Vec<Vec3>,
    normals: Vec<Vec3>,
}

/// Writes every morphing entity's mixed mesh.
pub fn morph_meshes(
    mut meshes: ResMut<Assets<Mesh>>,
    mut errors: ResMut<FrameErrors>,
    morphing: Query<(Entity, &MorphTargets, Option<&MorphWeights>)>,
    mut scratch: Local<MorphScratch>,
) {
    let scratch = &mut *scratch;
    for (entity, morph, weights) in &morphing {
        let weights = weights.map_or(&[][..], |w| &w.0[..]);
        let Some(base) = meshes.get(morph.base) else {
            errors.push(LimnerError::MissingAsset {
                kind: "mesh",
                index: morph.base.index(),
                entity: format!("{entity}"),
            });
            continue;
        };
        mix(
            base,
            &morph.targets,
            weights,
            &mut scratch.positions,
            &mut scratch.normals,
        );
        let written = match meshes.get_mut(morph.morphed) {
            Some(mesh) => mesh.set_deformed(&scratch.positions, &scratch.normals),
            None => Err(LimnerError::MissingAsset {
                kind: "mesh",
                index: morph.morphed.index(),
                entity: format!("{entity}"),
            }),
        };
        if let Err(e) = written {
            errors.push(e);
        }
    }
}
