//! Playing code-authored keyframe clips ([`Animator`]) and the path and look-at helpers,
//! from `Time`. Runs after the other Modeling systems, so an animated property set here
//! wins over a `Spin` or glTF clip on the same entity.

use bevy_ecs::prelude::*;
use glam::Vec3;
use limner_engine::tracks::{Property, blend_layers};
use limner_engine::{
    Animator, Assets, FollowPath, Light, LookAt, Material, MeshMaterial, MorphWeights, Time,
    Transform,
};

/// Sets every [`Animator`] entity's animated properties to the weighted blend of its
/// layers at `Time::elapsed`. Exclusive: custom tracks write any component.
pub(crate) fn play_clips(world: &mut World, animated: &mut QueryState<(Entity, &Animator)>) {
    let elapsed = world.resource::<Time>().elapsed_f32();
    // The query's state is the system's own (kept between frames: making it anew costs
    // allocations every frame).
    let jobs: Vec<(Entity, Vec<limner_engine::Layer>)> = animated
        .iter(world)
        .map(|(e, a)| (e, a.layers.clone()))
        .collect();
    for (entity, layers) in jobs {
        let translation = blend_layers(&layers, elapsed, |p| match p {
            Property::Translation(t) => Some(t),
            _ => None,
        });
        let rotation = blend_layers(&layers, elapsed, |p| match p {
            Property::Rotation(t) => Some(t),
            _ => None,
        });
        let scale = blend_layers(&layers, elapsed, |p| match p {
            Property::Scale(t) => Some(t),
            _ => None,
        });
        let color = blend_layers(&layers, elapsed, |p| match p {
            Property::Color(t) => Some(t),
            _ => None,
        });
        let intensity = blend_layers(&layers, elapsed, |p| match p {
            Property::LightIntensity(t) => Some(t),
            _ => None,
        });
        let Ok(mut e) = world.get_entity_mut(entity) else {
            continue;
        };
        if let Some(mut transform) = e.get_mut::<Transform>() {
            if let Some(v) = translation {
                transform.translation = v;
            }
            if let Some(q) = rotation {
                transform.rotation = q;
            }
            if let Some(s) = scale {
                transform.scale = s;
            }
        }
        if let (Some(i), Some(mut light)) = (intensity, e.get_mut::<Light>()) {
            light.intensity = i;
        }
        let mut targets: Vec<usize> = layers
            .iter()
            .flat_map(|l| &l.clip.tracks)
            .filter_map(|p| match p {
                Property::MorphWeight(i, _) => Some(*i),
                _ => None,
            })
            .collect();
        targets.sort_unstable();
        targets.dedup();
        for index in targets {
            let w = blend_layers(&layers, elapsed, |p| match p {
                Property::MorphWeight(i, t) if *i == index => Some(t),
                _ => None,
            });
            if let Some(w) = w {
                let mut weights = e.get::<MorphWeights>().cloned().unwrap_or_default();
                if weights.0.len() <= index {
                    weights.0.resize(index + 1, 0.0);
                }
                weights.0[index] = w;
                e.insert(weights);
            }
        }
        // Custom tracks, one blend per name, in the order they first appear.
        let mut names: Vec<&'static str> = Vec::new();
        for layer in &layers {
            for p in &layer.clip.tracks {
                if let Property::Custom { name, .. } = p
                    && !names.contains(name)
                {
                    names.push(name);
                }
            }
        }
        for name in names {
            let value = blend_layers(&layers, elapsed, |p| match p {
                Property::Custom { name: n, track, .. } if *n == name => Some(track),
                _ => None,
            });
            let apply = layers
                .iter()
                .flat_map(|l| &l.clip.tracks)
                .find_map(|p| match p {
                    Property::Custom { name: n, apply, .. } if *n == name => Some(apply.clone()),
                    _ => None,
                });
            if let (Some(v), Some(apply)) = (value, apply) {
                apply(&mut e, v);
            }
        }
        let material = e.get::<MeshMaterial>().map(|m| m.0);
        if let (Some(c), Some(handle)) = (color, material)
            && let Some(m) = world.resource_mut::<Assets<Material>>().get_mut(handle)
        {
            m.base_color = c;
        }
    }
}

/// Places every [`FollowPath`] entity at its path's point for `Time::elapsed`.
pub(crate) fn follow_paths(time: Res<Time>, mut moving: Query<(&FollowPath, &mut Transform)>) {
    let t = time.elapsed_f32();
    for (path, mut transform) in &mut moving {
        if let Some(p) = path.position(t) {
            transform.translation = p;
        }
    }
}

/// Turns every [`LookAt`] entity's −Z towards its target (+Y up; straight up or down
/// keeps the rotation). An entity target is read at its current `Transform` translation
/// (its position in the same parent's space).
pub(crate) fn look_at(
    mut lookers: Query<(Entity, &LookAt)>,
    mut transforms: Query<&mut Transform>,
) {
    for (entity, look) in &mut lookers {
        let target = match *look {
            LookAt::Point(p) => Some(p),
            LookAt::Entity(e) => transforms.get(e).ok().map(|t| t.translation),
        };
        if let (Some(target), Ok(mut transform)) = (target, transforms.get_mut(entity)) {
            let dir = target - transform.translation;
            if dir.cross(Vec3::Y).length_squared() > 1e-12 {
                *transform = transform.looking_to(dir, Vec3::Y);
            }
        }
    }
}
