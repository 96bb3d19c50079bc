//! Playing keyframe clips ([`AnimationClip`], e.g. glTF animations) from `Time`.

use bevy_ecs::prelude::*;
use limner_engine::{AnimationClip, AnimationPlayer, Assets, ChannelValue, Time, Transform};

/// Sets every channel target's translation, rotation or scale to its clip's value at the
/// player's local time (`Time::elapsed`, offset, scaled and looped as the player says).
/// Channels of one clip are applied in order, so a later channel on the same property wins;
/// players are applied by entity index, the order they were spawned in (so of the players a glTF file's `all_animations`
/// spawns, the later animation in the file wins).
pub fn play_animations(
    time: Res<Time>,
    clips: Res<Assets<AnimationClip>>,
    players: Query<(Entity, &AnimationPlayer)>,
    mut transforms: Query<&mut Transform>,
) {
    let elapsed = time.elapsed_f32();
    let mut players: Vec<(Entity, &AnimationPlayer)> = players.iter().collect();
    players.sort_unstable_by_key(|(e, _)| e.index_u32());
    for (_, player) in players {
        let Some(clip) = clips.get(player.clip) else {
            continue;
        };
        let t = player.local_time(elapsed, clip.duration());
        for channel in &clip.channels {
            let (Ok(mut transform), Some(value)) =
                (transforms.get_mut(channel.target), channel.sample(t))
            else {
                continue;
            };
            match value {
                ChannelValue::Translation(v) => transform.translation = v,
                ChannelValue::Rotation(q) => transform.rotation = q,
                ChannelValue::Scale(s) => transform.scale = s,
            }
        }
    }
}
