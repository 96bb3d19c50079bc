//! Playing keyframe clips ([`AnimationClip`], e.g. glTF animations) from `Time`.

use bevy_ecs::prelude::*;
use limner_engine::{AnimationClip, AnimationPlayer, Assets, ChannelValue, Time, Transform};

/// Sets every channel target's translation, rotation or scale to its clip's value at the
/// player's local time (`Time::elapsed`, offset, scaled and looped as the player says).
/// Channels of one clip are applied in order, so a later channel on the same property wins.
pub fn play_animations(
    time: Res<Time>,
    clips: Res<Assets<AnimationClip>>,
    players: Query<&AnimationPlayer>,
    mut transforms: Query<&mut Transform>,
) {
    let elapsed = time.elapsed_f32();
    for player in &players {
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
