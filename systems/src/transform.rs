//! Stage **Transform**: local `Transform`s to world `GlobalTransform`s through the
//! `ChildOf`/`Children` hierarchy, skinned meshes deformed by their joints, and each
//! mesh's world bounding sphere.

use bevy_ecs::prelude::*;
use glam::{Affine3A, Mat3, Mat4, Vec3};
use limner_engine::pipeline::FrameErrors;
use limner_engine::{
    Assets, BoundingSphere, GlobalTransform, LimnerError, Mesh, Mesh3d, Result, Skin, SkinnedMesh,
    Transform, WorldBounds,
};

/// Computes `GlobalTransform = parent's GlobalTransform · Transform` from every root down.
/// An entity whose parent has no `Transform` is treated as a root.
pub fn propagate_transforms(
    roots: Query<(Entity, Option<&ChildOf>), With<Transform>>,
    has_transform: Query<(), With<Transform>>,
    mut nodes: Query<(&Transform, &mut GlobalTransform, Option<&Children>)>,
    mut stack: Local<Vec<(Entity, Affine3A)>>,
) {
    stack.clear();
    for (entity, parent) in &roots {
        let is_root = parent.is_none_or(|p| !has_transform.contains(p.parent()));
        if is_root {
            stack.push((entity, Affine3A::IDENTITY));
        }
    }
    // Each entity has one parent, so every node is visited once (bevy keeps the hierarchy acyclic).
    while let Some((entity, parent_world)) = stack.pop() {
        let Ok((transform, mut global, children)) = nodes.get_mut(entity) else {
            continue;
        };
        let world = parent_world * transform.to_affine();
        global.0 = world;
        if let Some(children) = children {
            stack.extend(children.iter().map(|child| (child, world)));
        }
    }
}

/// Writes each mesh entity's world bounding sphere: the mesh's sphere moved by the world
/// matrix, its radius scaled by the matrix's largest axis scale. Reports meshes that are
/// missing from the store and non-finite world matrices.
pub fn update_world_bounds(
    meshes: Res<Assets<Mesh>>,
    mut errors: ResMut<FrameErrors>,
    mut query: Query<(Entity, &Mesh3d, &GlobalTransform, &mut WorldBounds)>,
) {
    for (entity, handle, global, mut bounds) in &mut query {
        if !global.is_finite() {
            errors.push(LimnerError::NonFiniteTransform {
                entity: format!("{entity}"),
            });
            bounds.0 = None;
            continue;
        }
        let mesh = match meshes.require(handle.0, "mesh", entity) {
            Ok(mesh) => mesh,
            Err(e) => {
                errors.push(e);
                bounds.0 = None;
                continue;
            }
        };
        bounds.0 = mesh.bounding_sphere().map(|s| {
            let m = global.0.matrix3;
            let scale = m
                .x_axis
                .length()
                .max(m.y_axis.length())
                .max(m.z_axis.length());
            BoundingSphere {
                center: global.transform_point3(s.center),
                radius: s.radius * scale,
            }
        });
    }
}

/// Linear-blend skinning: each vertex moved by the weighted sum of its joints' matrices
/// (`joint world · inverse bind`), normals by the same blend's inverse transpose, written
/// into `positions` and `normals` (cleared first, capacity reused). Fails if a vertex names
/// a joint the skin does not have.
pub fn skin_vertices(
    mesh: &Mesh,
    joint_matrices: &[Mat4],
    positions: &mut Vec<Vec3>,
    normals: &mut Vec<Vec3>,
) -> Result<()> {
    positions.clear();
    normals.clear();
    let Some(skin) = mesh.skin_weights() else {
        positions.extend_from_slice(mesh.positions());
        normals.extend_from_slice(mesh.normals());
        return Ok(());
    };
    for (i, (&p, &n)) in mesh.positions().iter().zip(mesh.normals()).enumerate() {
        let (joints, weights) = (skin.joints[i], skin.weights[i]);
        let mut m = Mat4::ZERO;
        for k in 0..4 {
            if weights[k] == 0.0 {
                continue;
            }
            let Some(joint) = joint_matrices.get(joints[k] as usize) else {
                return Err(LimnerError::InvalidParameter {
                    name: "mesh joints",
                    value: format!("vertex {i} uses joint {}", joints[k]),
                    expected: "a joint index below the skin's joint count",
                });
            };
            m += *joint * weights[k];
        }
        // Weights that sum to zero leave the vertex where it is.
        if m == Mat4::ZERO {
            m = Mat4::IDENTITY;
        }
        positions.push(m.transform_point3(p));
        let normal_matrix = Mat3::from_mat4(m).inverse().transpose();
        normals.push((normal_matrix * n).normalize_or_zero());
    }
    Ok(())
}

/// Scratch buffers of the skinning system, kept between frames.
#[derive(Default)]
pub struct SkinningScratch {
    joint_matrices: Vec<Mat4>,
    positions: Vec<Vec3>,
    normals: Vec<Vec3>,
}

/// Deforms every skinned mesh for this frame: joint matrices from the joints'
/// `GlobalTransform`s, the bind-pose mesh skinned into world space and written to the
/// entity's `skinned` mesh; the entity's own `GlobalTransform` becomes the identity (glTF:
/// a skinned mesh's node transform is not applied). Runs after propagation.
pub fn skin_meshes(
    mut meshes: ResMut<Assets<Mesh>>,
    mut errors: ResMut<FrameErrors>,
    mut skinned: Query<(Entity, &Skin, &SkinnedMesh), With<Mesh3d>>,
    mut globals: Query<&mut GlobalTransform>,
    mut scratch: Local<SkinningScratch>,
) {
    let scratch = &mut *scratch;
    for (entity, skin, handles) in &mut skinned {
        scratch.joint_matrices.clear();
        for (joint, ibm) in skin.joints.iter().zip(&skin.inverse_bind_matrices) {
            match globals.get(*joint) {
                Ok(global) => scratch.joint_matrices.push(global.to_matrix() * *ibm),
                Err(_) => scratch.joint_matrices.push(Mat4::IDENTITY),
            }
        }
        let Some(bind) = meshes.get(handles.bind_pose) else {
            errors.push(LimnerError::MissingAsset {
                kind: "mesh",
                index: handles.bind_pose.index(),
                entity: format!("{entity}"),
            });
            continue;
        };
        let skinned = skin_vertices(
            bind,
            &scratch.joint_matrices,
            &mut scratch.positions,
            &mut scratch.normals,
        );
        if let Err(e) = skinned {
            errors.push(e);
            continue;
        }
        // The deformed mesh starts as a copy of the bind pose (made once), then is
        // rewritten in place every frame.
        if !meshes.contains(handles.skinned) {
            let copy = bind.clone();
            meshes.replace(handles.skinned, copy);
        }
        let written = match meshes.get_mut(handles.skinned) {
            Some(mesh) => mesh.set_deformed(&scratch.positions, &scratch.normals),
            None => Err(LimnerError::MissingAsset {
                kind: "mesh",
                index: handles.skinned.index(),
                entity: format!("{entity}"),
            }),
        };
        if let Err(e) = written {
            errors.push(e);
        }
        if let Ok(mut global) = globals.get_mut(entity) {
            global.0 = Affine3A::IDENTITY;
        }
    }
}
