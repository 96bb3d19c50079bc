//! Spawning a glTF scene: one entity per node (TRS or matrix → [`Transform`], parent links
//! as `ChildOf`), one child entity per mesh primitive, cameras, lights, skins and
//! animation clips.

use super::materials::{TextureCache, default_material, material};
use super::meshes::primitive_mesh;
use super::{GltfFile, scene_error};
use crate::transform::skin_vertices;
use bevy_ecs::prelude::*;
use glam::{Mat4, Quat, Vec3};
use gltf::animation::util::ReadOutputs;
use limner_engine::{
    Aabb, AnimationClip, AnimationPlayer, App, Camera, Channel, Handle, Interpolation, Keyframes,
    Light, Material, Mesh, Mesh3d, MeshMaterial, Result, Skin, SkinnedMesh, Transform,
};
use std::collections::HashMap;

/// Which of the file's scenes to build.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub enum SceneChoice {
    /// The file's `scene`, or its first scene.
    #[default]
    Default,
    /// By index in `scenes`.
    Index(usize),
    /// By name.
    Name(String),
}

impl SceneChoice {
    /// A command line's scene argument: none is the default scene, a number an index,
    /// anything else a name.
    pub fn from_arg(arg: Option<&str>) -> Self {
        match arg {
            None => SceneChoice::Default,
            Some(s) => s
                .parse()
                .map_or_else(|_| SceneChoice::Name(s.to_owned()), SceneChoice::Index),
        }
    }
}

/// What [`GltfFile::spawn`] builds.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SpawnOptions {
    /// The scene.
    pub scene: SceneChoice,
    /// The animation to play (index in `animations`), `None` for none.
    pub animation: Option<usize>,
    /// Play every animation of the file at once instead (`animation` is then ignored):
    /// one player each, the first on the root; where several animate the same property
    /// of a node they blend by `AnimationPlayer::weight` (equal by default).
    pub all_animations: bool,
}

impl Default for SpawnOptions {
    fn default() -> Self {
        Self {
            scene: SceneChoice::Default,
            animation: Some(0),
            all_animations: false,
        }
    }
}

/// What was built.
#[derive(Debug, Clone, PartialEq)]
pub struct SpawnedScene {
    /// Entity all the scene's root nodes hang from.
    pub root: Entity,
    /// The file's cameras placed in the scene, in node order; all spawned inactive.
    pub cameras: Vec<Entity>,
    /// Lights from `KHR_lights_punctual`.
    pub lights: Vec<Entity>,
    /// Every animation of the file, as clips (index = glTF animation index).
    pub animations: Vec<Handle<AnimationClip>>,
    /// The entity playing the chosen animation (with `all_animations`, the first), if any.
    pub player: Option<Entity>,
    /// Every entity playing an animation (the root first; with `all_animations` one
    /// more per further animation).
    pub players: Vec<Entity>,
    /// World-space bounds of the meshes at time 0 (`None`: nothing to draw).
    pub bounds: Option<Aabb>,
    /// The entity of each spawned node, by glTF node index.
    pub nodes: HashMap<usize, Entity>,
}

struct Builder<'a> {
    file: &'a GltfFile,
    textures: TextureCache<'a>,
    materials: HashMap<Option<usize>, Handle<Material>>,
    meshes: HashMap<(usize, usize), Handle<Mesh>>,
    nodes: HashMap<usize, Entity>,
    worlds: HashMap<usize, Mat4>,
    /// Primitive entities with a skin: (entity, skin index, bind-pose mesh).
    skinned: Vec<(Entity, usize, Handle<Mesh>)>,
    /// Static primitives: (bind mesh, world matrix) for the bounds.
    placed: Vec<(Handle<Mesh>, Mat4)>,
    cameras: Vec<(Entity, usize)>,
    lights: Vec<Entity>,
    /// Primitive entities with morph targets, by node index.
    morphing: HashMap<usize, Vec<Entity>>,
}

impl Builder<'_> {
    fn material(&mut self, app: &mut App, m: &gltf::Material) -> Result<Handle<Material>> {
        if let Some(&h) = self.materials.get(&m.index()) {
            return Ok(h);
        }
        let made = match m.index() {
            Some(_) => material(app, &mut self.textures, m)?,
            None => default_material(),
        };
        let h = app.add_material(made);
        self.materials.insert(m.index(), h);
        Ok(h)
    }

    fn mesh(
        &mut self,
        app: &mut App,
        mesh: &gltf::Mesh,
        p: &gltf::Primitive,
    ) -> Result<Handle<Mesh>> {
        let key = (mesh.index(), p.index());
        if let Some(&h) = self.meshes.get(&key) {
            return Ok(h);
        }
        let normal_map_uvs = p.material().normal_texture().map(|t| t.tex_coord());
        let made = primitive_mesh(
            &self.file.path,
            mesh.index(),
            p,
            &self.file.buffers,
            normal_map_uvs,
        )?;
        let h = app.add_mesh(made);
        self.meshes.insert(key, h);
        Ok(h)
    }

    /// Spawns `node` and its subtree under `parent` (iteratively; a node met twice is an
    /// error, so a cyclic file cannot hang the loader).
    fn spawn_tree(
        &mut self,
        app: &mut App,
        node: gltf::Node,
        parent: Entity,
        parent_world: Mat4,
    ) -> Result<()> {
        let mut stack = vec![(node, parent, parent_world)];
        while let Some((node, parent, parent_world)) = stack.pop() {
            let index = node.index();
            if self.nodes.contains_key(&index) {
                return Err(scene_error(
                    &self.file.path,
                    format!("nodes[{index}]"),
                    "node appears twice in the hierarchy (a cycle or a shared child)",
                ));
            }
            let (t, r, s) = node.transform().decomposed();
            let transform = Transform {
                translation: Vec3::from(t),
                rotation: Quat::from_array(r).normalize(),
                scale: Vec3::from(s),
            };
            if !(transform.translation.is_finite()
                && transform.rotation.is_finite()
                && transform.scale.is_finite())
            {
                return Err(scene_error(
                    &self.file.path,
                    format!("nodes[{index}]"),
                    "transform is not finite",
                ));
            }
            let world = parent_world * transform.to_matrix();
            let entity = app.spawn((transform, ChildOf(parent)));
            self.nodes.insert(index, entity);
            self.worlds.insert(index, world);
            if let Some(mesh) = node.mesh() {
                for p in mesh.primitives() {
                    let mesh_handle = self.mesh(app, &mesh, &p)?;
                    let material = self.material(app, &p.material())?;
                    let child = app.spawn((
                        Transform::default(),
                        Mesh3d(mesh_handle),
                        MeshMaterial(material),
                        ChildOf(entity),
                    ));
                    let vertices = app
                        .world()
                        .resource::<limner_engine::Assets<Mesh>>()
                        .get(mesh_handle)
                        .map_or(0, |m| m.positions().len());
                    // A morphing primitive draws (and skins) its mixed copy.
                    let mut drawn = mesh_handle;
                    if super::morph::attach(app, self.file, &node, &mesh, &p, child, vertices)? {
                        self.morphing.entry(index).or_default().push(child);
                        drawn = app.world().get::<Mesh3d>(child).map_or(drawn, |m| m.0);
                    }
                    match node.skin() {
                        Some(skin) => self.skinned.push((child, skin.index(), drawn)),
                        None => self.placed.push((mesh_handle, world)),
                    }
                }
            }
            if let Some(camera) = node.camera() {
                let child = app.spawn((Transform::default(), ChildOf(entity)));
                self.cameras.push((child, camera.index()));
            }
            if let Some(light) = node.light() {
                let made = light_of(&light);
                let child = app.spawn((Transform::default(), made, ChildOf(entity)));
                self.lights.push(child);
            }
            for child in node.children() {
                stack.push((child, entity, world));
            }
        }
        Ok(())
    }
}

/// A `KHR_lights_punctual` light (undefined range: unlimited).
fn light_of(light: &gltf::khr_lights_punctual::Light) -> Light {
    use gltf::khr_lights_punctual::Kind;
    let range = light.range().filter(|r| *r > 0.0).unwrap_or(f32::MAX);
    let made = match light.kind() {
        Kind::Directional => Light::directional(light.intensity()),
        Kind::Point => Light::point(light.intensity(), range),
        Kind::Spot {
            inner_cone_angle,
            outer_cone_angle,
        } => {
            let outer = outer_cone_angle.clamp(1e-4, std::f32::consts::FRAC_PI_2);
            let inner = inner_cone_angle.clamp(0.0, outer * 0.9999);
            Light::spot(light.intensity(), range, inner, outer)
        }
    };
    made.with_color(Vec3::from(light.color()))
}

/// A glTF camera as a limner camera; `far` used when the file gives none (infinite).
fn camera_of(camera: &gltf::Camera, far_fallback: f32) -> std::result::Result<Camera, String> {
    match camera.projection() {
        gltf::camera::Projection::Perspective(p) => {
            let far = p.zfar().unwrap_or(far_fallback.max(p.znear() * 10.0));
            let made = Camera::perspective(p.yfov(), p.znear(), far).map_err(|e| e.to_string())?;
            Ok(match p.aspect_ratio() {
                Some(aspect) => made.with_aspect_ratio(aspect),
                None => made,
            })
        }
        gltf::camera::Projection::Orthographic(o) => {
            let made = Camera::orthographic(2.0 * o.ymag().abs(), o.znear(), o.zfar())
                .map_err(|e| e.to_string())?;
            Ok(made.with_aspect_ratio((o.xmag() / o.ymag()).abs()))
        }
    }
}

fn extend(bounds: &mut Option<Aabb>, p: Vec3) {
    *bounds = Some(match *bounds {
        None => Aabb { min: p, max: p },
        Some(b) => Aabb {
            min: b.min.min(p),
            max: b.max.max(p),
        },
    });
}

pub(super) fn spawn(
    file: &GltfFile,
    app: &mut App,
    options: &SpawnOptions,
) -> Result<SpawnedScene> {
    let path = &file.path;
    let doc = &file.document;
    let scene = match &options.scene {
        SceneChoice::Default => doc.default_scene().or_else(|| doc.scenes().next()),
        SceneChoice::Index(i) => doc.scenes().nth(*i),
        SceneChoice::Name(name) => doc.scenes().find(|s| s.name() == Some(name.as_str())),
    };
    let Some(scene) = scene else {
        let names: Vec<String> = doc
            .scenes()
            .map(|s| format!("{} {:?}", s.index(), s.name().unwrap_or("")))
            .collect();
        return Err(scene_error(
            path,
            "scenes",
            format!(
                "no scene {:?} in the file (it has: [{}])",
                options.scene,
                names.join(", ")
            ),
        ));
    };
    let root = app.spawn(Transform::default());
    let mut b = Builder {
        file,
        textures: TextureCache::new(&file.path, &file.images),
        materials: HashMap::new(),
        meshes: HashMap::new(),
        nodes: HashMap::new(),
        worlds: HashMap::new(),
        skinned: Vec::new(),
        placed: Vec::new(),
        cameras: Vec::new(),
        lights: Vec::new(),
        morphing: HashMap::new(),
    };
    for node in scene.nodes() {
        b.spawn_tree(app, node, root, Mat4::IDENTITY)?;
    }
    // Joints outside the scene's trees are spawned as extra roots so skins stay whole.
    for skin in doc.skins() {
        for joint in skin.joints() {
            if !b.nodes.contains_key(&joint.index())
                && b.skinned.iter().any(|s| s.1 == skin.index())
            {
                b.spawn_tree(app, joint, root, Mat4::IDENTITY)?;
            }
        }
    }

    // Bounds at rest: static meshes by their node matrices, skinned ones skinned.
    let mut bounds = None;
    for (mesh, world) in &b.placed {
        if let Some(aabb) = app
            .world()
            .resource::<limner_engine::Assets<Mesh>>()
            .get(*mesh)
            .and_then(Mesh::aabb)
        {
            for i in 0..8 {
                let corner = Vec3::new(
                    if i & 1 == 0 { aabb.min.x } else { aabb.max.x },
                    if i & 2 == 0 { aabb.min.y } else { aabb.max.y },
                    if i & 4 == 0 { aabb.min.z } else { aabb.max.z },
                );
                extend(&mut bounds, world.transform_point3(corner));
            }
        }
    }
    let skinned = std::mem::take(&mut b.skinned);
    for (entity, skin_index, bind_pose) in skinned {
        let skin = doc
            .skins()
            .nth(skin_index)
            .expect("skin index from the document");
        let location = format!("skins[{skin_index}]");
        let joints: Vec<Entity> = skin.joints().map(|j| b.nodes[&j.index()]).collect();
        let reader = skin.reader(|buf| file.buffers.get(buf.index()).map(|d| &d.0[..]));
        let inverse_bind_matrices: Vec<Mat4> = match reader.read_inverse_bind_matrices() {
            Some(m) => m.map(|m| Mat4::from_cols_array_2d(&m)).collect(),
            None => vec![Mat4::IDENTITY; joints.len()],
        };
        if inverse_bind_matrices.len() < joints.len() {
            return Err(scene_error(
                path,
                format!("{location}.inverseBindMatrices"),
                format!(
                    "{} matrices for {} joints",
                    inverse_bind_matrices.len(),
                    joints.len()
                ),
            ));
        }
        let joint_matrices: Vec<Mat4> = skin
            .joints()
            .zip(&inverse_bind_matrices)
            .map(|(j, ibm)| b.worlds[&j.index()] * *ibm)
            .collect();
        let meshes = app.world().resource::<limner_engine::Assets<Mesh>>();
        let mesh = meshes.get(bind_pose).expect("mesh just added").clone();
        let (mut positions, mut normals) = (Vec::new(), Vec::new());
        skin_vertices(&mesh, &joint_matrices, &mut positions, &mut normals)
            .map_err(|e| scene_error(path, format!("{location}.joints"), e.to_string()))?;
        for p in &positions {
            extend(&mut bounds, *p);
        }
        let skinned = app.add_mesh(mesh);
        app.world_mut().entity_mut(entity).insert((
            Skin {
                joints,
                inverse_bind_matrices,
            },
            SkinnedMesh { bind_pose, skinned },
            Mesh3d(skinned),
        ));
    }

    // Cameras need the scene's extent for an infinite far plane.
    let extent = bounds.map_or(100.0, |a: Aabb| (a.max - a.min).length().max(1e-3));
    let mut cameras = Vec::new();
    for (entity, index) in std::mem::take(&mut b.cameras) {
        let gltf_camera = doc
            .cameras()
            .nth(index)
            .expect("camera index from the document");
        let mut camera = camera_of(&gltf_camera, extent * 20.0)
            .map_err(|m| scene_error(path, format!("cameras[{index}]"), m))?;
        camera.active = false;
        app.world_mut().entity_mut(entity).insert(camera);
        cameras.push(entity);
    }

    let animations = doc
        .animations()
        .map(|a| {
            animation_clip(file, &a, &b.nodes).map(|clip| {
                app.world_mut()
                    .resource_mut::<limner_engine::Assets<AnimationClip>>()
                    .add(clip)
            })
        })
        .collect::<Result<Vec<_>>>()?;
    let mut players = Vec::new();
    let player = match options.animation {
        _ if options.all_animations => {
            for (i, clip) in animations.iter().enumerate() {
                let player = AnimationPlayer::new(*clip);
                players.push(if i == 0 {
                    app.world_mut().entity_mut(root).insert(player);
                    root
                } else {
                    app.spawn(player)
                });
            }
            players.first().copied()
        }
        Some(i) if i < animations.len() => {
            let player = AnimationPlayer::new(animations[i]);
            app.world_mut().entity_mut(root).insert(player);
            players.push(root);
            Some(root)
        }
        Some(i) if i > 0 || !animations.is_empty() => {
            return Err(scene_error(
                path,
                "animations",
                format!("no animation {i}: the file has {}", animations.len()),
            ));
        }
        _ => None,
    };
    // Morph-target weights of the animations played, as clips on the primitives.
    let played: Vec<usize> = if options.all_animations {
        (0..animations.len()).collect()
    } else {
        options
            .animation
            .into_iter()
            .filter(|&i| i < animations.len())
            .collect()
    };
    for i in played {
        let gltf_animation = doc
            .animations()
            .nth(i)
            .expect("animation index from the document");
        let duration = app
            .world()
            .resource::<limner_engine::Assets<AnimationClip>>()
            .get(animations[i])
            .map_or(0.0, AnimationClip::duration);
        let duration = gltf_animation
            .channels()
            .filter_map(|c| {
                let r = c.reader(|b| file.buffers.get(b.index()).map(|d| &d.0[..]));
                r.read_inputs().and_then(|t| t.last())
            })
            .fold(duration, f32::max);
        super::morph::play_weights(app, file, &gltf_animation, duration, &b.morphing)?;
    }
    Ok(SpawnedScene {
        root,
        cameras,
        lights: b.lights,
        animations,
        player,
        players,
        bounds,
        nodes: b.nodes,
    })
}

/// One glTF animation as a clip; channels aimed at nodes outside the scene are left out,
/// and morph-target weights are played by `morph::play_weights` instead.
fn animation_clip(
    file: &GltfFile,
    animation: &gltf::Animation,
    nodes: &HashMap<usize, Entity>,
) -> Result<AnimationClip> {
    let mut clip = AnimationClip {
        name: animation.name().unwrap_or_default().to_owned(),
        channels: Vec::new(),
    };
    for channel in animation.channels() {
        let Some(&target) = nodes.get(&channel.target().node().index()) else {
            continue;
        };
        let location = format!(
            "animations[{}].samplers[{}]",
            animation.index(),
            channel.sampler().index()
        );
        let fail = |m: String| scene_error(&file.path, &location, m);
        let reader = channel.reader(|buf| file.buffers.get(buf.index()).map(|d| &d.0[..]));
        let times: Vec<f32> = reader
            .read_inputs()
            .ok_or_else(|| fail("missing input (keyframe times)".into()))?
            .collect();
        if times.iter().any(|t| !t.is_finite()) || times.windows(2).any(|w| w[1] <= w[0]) {
            return Err(fail(
                "keyframe times must be finite and strictly increasing".into(),
            ));
        }
        let values = match reader.read_outputs() {
            Some(ReadOutputs::Translations(v)) => {
                Keyframes::Translation(v.map(Vec3::from).collect())
            }
            Some(ReadOutputs::Scales(v)) => Keyframes::Scale(v.map(Vec3::from).collect()),
            Some(ReadOutputs::Rotations(v)) => {
                Keyframes::Rotation(v.into_f32().map(Quat::from_array).collect())
            }
            Some(ReadOutputs::MorphTargetWeights(_)) => continue,
            None => return Err(fail("missing output (keyframe values)".into())),
        };
        let interpolation = match channel.sampler().interpolation() {
            gltf::animation::Interpolation::Step => Interpolation::Step,
            gltf::animation::Interpolation::Linear => Interpolation::Linear,
            gltf::animation::Interpolation::CubicSpline => Interpolation::CubicSpline,
        };
        let per_key = if interpolation == Interpolation::CubicSpline {
            3
        } else {
            1
        };
        let n = match &values {
            Keyframes::Translation(v) | Keyframes::Scale(v) => v.len(),
            Keyframes::Rotation(v) => v.len(),
        };
        if n != times.len() * per_key {
            return Err(fail(format!(
                "{n} output values for {} keyframes ({per_key} per keyframe expected)",
                times.len()
            )));
        }
        clip.channels.push(Channel {
            target,
            times,
            values,
            interpolation,
        });
    }
    Ok(clip)
}
