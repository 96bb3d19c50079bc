//! Playing keyframe clips ([`AnimationClip`], e.g. glTF animations) from `Time`.

use bevy_ecs::prelude::*;
use glam::{Quat, Vec4};
use limner_engine::{AnimationClip, AnimationPlayer, Assets, ChannelValue, Time, Transform};

/// Sets every channel target's translation, rotation or scale to its clip's value at the
/// player's local time (`Time::elapsed`, offset, scaled and looped as the player says).
/// Within one clip a later channel on the same property wins; where several players
/// animate the same property of a node, their values are blended by
/// `AnimationPlayer::weight` (normalized over them; rotations as a normalized weighted sum
/// in one hemisphere). A property only one player animates takes its value exactly.
pub(crate) fn play_animations(
    time: Res<Time>,
    clips: Res<Assets<AnimationClip>>,
    players: Query<(Entity, &AnimationPlayer)>,
    mut transforms: Query<&mut Transform>,
    mut blend: Local<Vec<Contribution>>,
) {
    let elapsed = time.elapsed_f32();
    let mut players: Vec<(Entity, &AnimationPlayer)> = players.iter().collect();
    players.sort_unstable_by_key(|(e, _)| e.index_u32());
    blend.clear();
    for (_, player) in players {
        let Some(clip) = clips.get(player.clip) else {
            continue;
        };
        if player.weight <= 0.0 {
            continue;
        }
        let t = player.local_time(elapsed, clip.duration());
        let first_of_player = blend.len();
        for channel in &clip.channels {
            let Some(value) = channel.sample(t) else {
                continue;
            };
            let key = (channel.target, std::mem::discriminant(&value));
            // A later channel of the same clip replaces an earlier one.
            match blend[first_of_player..]
                .iter_mut()
                .find(|c| (c.target, c.kind) == key)
            {
                Some(c) => c.value = value,
                None => blend.push(Contribution {
                    target: channel.target,
                    kind: key.1,
                    value,
                    weight: player.weight,
                }),
            }
        }
    }
    // Group by node (a stable sort: players keep their order), then by property.
    blend.sort_by_key(|c| c.target.index_u32());
    for run in blend.chunk_by(|a, b| a.target == b.target) {
        let Ok(mut transform) = transforms.get_mut(run[0].target) else {
            continue;
        };
        let mut done: Vec<std::mem::Discriminant<ChannelValue>> = Vec::new();
        for c in run {
            if done.contains(&c.kind) {
                continue;
            }
            done.push(c.kind);
            let group: Vec<&Contribution> = run.iter().filter(|o| o.kind == c.kind).collect();
            apply(&mut transform, &group);
        }
    }
}

/// One player's value for one property of one node.
pub(crate) struct Contribution {
    target: Entity,
    kind: std::mem::Discriminant<ChannelValue>,
    value: ChannelValue,
    weight: f32,
}

/// Writes the blend of `group` (all of one property of one node) into `transform`.
fn apply(transform: &mut Transform, group: &[&Contribution]) {
    let total: f32 = group.iter().map(|c| c.weight).sum();
    if group.len() == 1 {
        match group[0].value {
            ChannelValue::Translation(v) => transform.translation = v,
            ChannelValue::Rotation(q) => transform.rotation = q,
            ChannelValue::Scale(s) => transform.scale = s,
        }
        return;
    }
    let mut sum = Vec4::ZERO;
    let first_rotation = group.iter().find_map(|c| match c.value {
        ChannelValue::Rotation(q) => Some(q),
        _ => None,
    });
    for c in group {
        let w = c.weight / total;
        sum += match c.value {
            ChannelValue::Translation(v) | ChannelValue::Scale(v) => v.extend(0.0) * w,
            ChannelValue::Rotation(q) => {
                let q = match first_rotation {
                    Some(f) if f.dot(q) < 0.0 => -q,
                    _ => q,
                };
                Vec4::from(q) * w
            }
        };
    }
    match group[0].value {
        ChannelValue::Translation(_) => transform.translation = sum.truncate(),
        ChannelValue::Scale(_) => transform.scale = sum.truncate(),
        ChannelValue::Rotation(q) => {
            transform.rotation = sum.try_normalize().map_or(q, Quat::from_vec4);
        }
    }
}
