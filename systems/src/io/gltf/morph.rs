//! glTF morph targets: each primitive's `targets` (POSITION and NORMAL offsets) with the
//! node's or mesh's default `weights`, and animation channels of `weights`, played through
//! the engine's morph targets ([`limner_engine::MorphTargets`]) and keyframe clips
//! ([`limner_engine::Animator`]). CUBICSPLINE weights are played as a Catmull-Rom curve
//! through their key values (the file's tangents are not used).

use super::{GltfFile, scene_error};
use bevy_ecs::prelude::Entity;
use glam::Vec3;
use gltf::animation::util::ReadOutputs;
use limner_engine::{Animator, App, Clip, Interp, Layer, MorphTarget, Repeat, Result, Track};
use std::collections::HashMap;

/// The morph targets of one primitive (empty when it has none).
pub(crate) fn targets_of(file: &GltfFile, primitive: &gltf::Primitive) -> Vec<MorphTarget> {
    let reader = primitive.reader(|b| file.buffers.get(b.index()).map(|d| &d.0[..]));
    reader
        .read_morph_targets()
        .map(|(positions, normals, _tangents)| MorphTarget {
            positions: positions
                .map(|p| p.map(Vec3::from).collect())
                .unwrap_or_default(),
            normals: normals
                .map(|n| n.map(Vec3::from).collect())
                .unwrap_or_default(),
        })
        .collect()
}

/// Makes a primitive entity morph: its targets, starting at the node's (else the mesh's)
/// weights. A target without POSITION offsets gets zero ones.
pub(crate) fn attach(
    app: &mut App,
    file: &GltfFile,
    node: &gltf::Node,
    mesh: &gltf::Mesh,
    primitive: &gltf::Primitive,
    entity: Entity,
    vertices: usize,
) -> Result<bool> {
    let mut targets = targets_of(file, primitive);
    if targets.is_empty() {
        return Ok(false);
    }
    for t in &mut targets {
        if t.positions.is_empty() {
            t.positions = vec![Vec3::ZERO; vertices];
        }
    }
    let weights: Vec<f32> = node
        .weights()
        .or_else(|| mesh.weights())
        .map(<[f32]>::to_vec)
        .unwrap_or_else(|| vec![0.0; targets.len()]);
    let location = format!(
        "meshes[{}].primitives[{}].targets",
        mesh.index(),
        primitive.index()
    );
    app.add_morph_targets(entity, targets, weights)
        .map_err(|e| scene_error(&file.path, location, e.to_string()))?;
    Ok(true)
}

/// Plays animation `index`'s `weights` channels on the morphing primitives of their nodes
/// (`morphing`: node index → primitive entities), as [`Animator`] clips looping over the
/// whole animation's length (as its `AnimationPlayer` does).
pub(crate) fn play_weights(
    app: &mut App,
    file: &GltfFile,
    animation: &gltf::Animation,
    duration: f32,
    morphing: &HashMap<usize, Vec<Entity>>,
) -> Result<()> {
    for channel in animation.channels() {
        let node = channel.target().node().index();
        let Some(entities) = morphing.get(&node) else {
            continue;
        };
        let reader = channel.reader(|b| file.buffers.get(b.index()).map(|d| &d.0[..]));
        let Some(ReadOutputs::MorphTargetWeights(values)) = reader.read_outputs() else {
            continue;
        };
        let location = format!(
            "animations[{}].samplers[{}]",
            animation.index(),
            channel.sampler().index()
        );
        let values: Vec<f32> = values.into_f32().collect();
        let times: Vec<f32> = reader
            .read_inputs()
            .ok_or_else(|| scene_error(&file.path, &location, "missing input (keyframe times)"))?
            .collect();
        let (interp, per_key) = match channel.sampler().interpolation() {
            gltf::animation::Interpolation::Step => (Interp::Step, 1),
            gltf::animation::Interpolation::Linear => (Interp::Linear, 1),
            gltf::animation::Interpolation::CubicSpline => (Interp::Cubic, 3),
        };
        let keys = times.len() * per_key;
        if times.is_empty() || !values.len().is_multiple_of(keys) {
            return Err(scene_error(
                &file.path,
                &location,
                format!("{} weights for {} keyframes", values.len(), times.len()),
            ));
        }
        let targets = values.len() / keys;
        let mut clip = Clip::new();
        for target in 0..targets {
            // Key k's value of target `target` (the middle of a cubic triplet).
            let value = |k: usize| values[(k * per_key + per_key / 2) * targets + target];
            let mut track: Vec<(f32, f32)> = times
                .iter()
                .enumerate()
                .map(|(k, &t)| (t, value(k)))
                .collect();
            if let Some(&(last_t, last_v)) = track.last()
                && last_t < duration
            {
                track.push((duration, last_v));
            }
            clip = clip.morph_weight(target, Track::new(track).interp(interp));
        }
        for &e in entities {
            app.world_mut()
                .entity_mut(e)
                .insert(Animator::new(Layer::new(clip.clone()).repeat(Repeat::Loop)));
        }
    }
    Ok(())
}
