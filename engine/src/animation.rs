//! Keyframe animation of transforms (glTF animations) and skeletal skins. The data lives
//! here; the Modeling stage plays clips and the Transform stage skins meshes.

use crate::assets::Handle;
use crate::mesh::Mesh;
use bevy_ecs::prelude::*;
use glam::{Mat4, Quat, Vec3};

/// How values between two keyframes are found.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Interpolation {
    /// Hold the previous keyframe's value.
    Step,
    /// Straight line (translation, scale) or spherical linear (rotation).
    #[default]
    Linear,
    /// Cubic Hermite spline with per-keyframe in and out tangents.
    CubicSpline,
}

/// The keyframe values of one channel. For [`Interpolation::CubicSpline`] each keyframe has
/// three entries: in-tangent, value, out-tangent.
#[derive(Debug, Clone, PartialEq)]
pub enum Keyframes {
    /// Translations.
    Translation(Vec<Vec3>),
    /// Rotations (unit quaternions).
    Rotation(Vec<Quat>),
    /// Scales.
    Scale(Vec<Vec3>),
}

/// One animated property of one entity.
#[derive(Debug, Clone, PartialEq)]
pub struct Channel {
    /// The entity whose [`crate::Transform`] is animated.
    pub target: Entity,
    /// Keyframe times in seconds, strictly increasing.
    pub times: Vec<f32>,
    /// Keyframe values.
    pub values: Keyframes,
    /// How values between keyframes are found.
    pub interpolation: Interpolation,
}

/// A value of a channel at some time.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ChannelValue {
    /// New translation.
    Translation(Vec3),
    /// New rotation.
    Rotation(Quat),
    /// New scale.
    Scale(Vec3),
}

/// Where `t` falls among the keyframes: the keyframe before it and the fraction to the next.
fn locate(times: &[f32], t: f32) -> (usize, f32, f32) {
    let last = times.len() - 1;
    if t <= times[0] {
        return (0, 0.0, 0.0);
    }
    if t >= times[last] {
        return (last, 0.0, 0.0);
    }
    let next = times.partition_point(|&k| k <= t).min(last);
    let prev = next - 1;
    let dt = times[next] - times[prev];
    let f = if dt > 0.0 {
        (t - times[prev]) / dt
    } else {
        0.0
    };
    (prev, f, dt)
}

/// Cubic Hermite basis: value at fraction `s` between `p0` (out-tangent `m0`) and `p1`
/// (in-tangent `m1`), tangents scaled by the keyframe spacing `dt` (glTF appendix C).
fn hermite<T>(p0: T, m0: T, p1: T, m1: T, s: f32, dt: f32) -> T
where
    T: Copy + std::ops::Mul<f32, Output = T> + std::ops::Add<Output = T>,
{
    let (s2, s3) = (s * s, s * s * s);
    p0 * (2.0 * s3 - 3.0 * s2 + 1.0)
        + m0 * ((s3 - 2.0 * s2 + s) * dt)
        + p1 * (-2.0 * s3 + 3.0 * s2)
        + m1 * ((s3 - s2) * dt)
}

fn sample_track<T>(
    times: &[f32],
    values: &[T],
    interpolation: Interpolation,
    t: f32,
    lerp: impl Fn(T, T, f32) -> T,
) -> Option<T>
where
    T: Copy + std::ops::Mul<f32, Output = T> + std::ops::Add<Output = T>,
{
    if times.is_empty() {
        return None;
    }
    let (k, f, dt) = locate(times, t);
    let cubic = interpolation == Interpolation::CubicSpline;
    let value = |i: usize| {
        if cubic {
            values.get(3 * i + 1)
        } else {
            values.get(i)
        }
    };
    if f == 0.0 || interpolation == Interpolation::Step {
        return value(k).copied();
    }
    if cubic {
        let (p0, m0) = (*values.get(3 * k + 1)?, *values.get(3 * k + 2)?);
        let (m1, p1) = (*values.get(3 * k + 3)?, *values.get(3 * k + 4)?);
        return Some(hermite(p0, m0, p1, m1, f, dt));
    }
    Some(lerp(*value(k)?, *value(k + 1)?, f))
}

impl Channel {
    /// Time of the last keyframe.
    pub fn end_time(&self) -> f32 {
        self.times.last().copied().unwrap_or(0.0)
    }

    /// The channel's value at time `t` (clamped to the first and last keyframes);
    /// `None` when the channel has fewer values than its keyframes need.
    pub fn sample(&self, t: f32) -> Option<ChannelValue> {
        let (times, mode) = (&self.times[..], self.interpolation);
        match &self.values {
            Keyframes::Translation(v) => {
                sample_track(times, v, mode, t, Vec3::lerp).map(ChannelValue::Translation)
            }
            Keyframes::Scale(v) => {
                sample_track(times, v, mode, t, Vec3::lerp).map(ChannelValue::Scale)
            }
            Keyframes::Rotation(v) => {
                // Quat's `Mul<f32>`/`Add` are component-wise, as the Hermite spline needs;
                // the result is renormalized (glTF: "must be normalized").
                sample_track(times, v, mode, t, |a, b, f| a.slerp(b, f))
                    .map(|q| ChannelValue::Rotation(q.normalize()))
            }
        }
    }
}

/// A named set of channels played together (one glTF animation).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct AnimationClip {
    /// Name from the file (may be empty).
    pub name: String,
    /// The channels.
    pub channels: Vec<Channel>,
}

impl AnimationClip {
    /// Length in seconds: the last keyframe of any channel.
    pub fn duration(&self) -> f32 {
        self.channels
            .iter()
            .map(Channel::end_time)
            .fold(0.0, f32::max)
    }
}

/// Plays an [`AnimationClip`] from [`crate::Time`]: the Modeling stage sets the targets'
/// transforms to the clip's values at `(time.elapsed − start) · speed`, looping if asked.
#[derive(Component, Debug, Clone, Copy, PartialEq)]
pub struct AnimationPlayer {
    /// The clip in `Assets<AnimationClip>`.
    pub clip: Handle<AnimationClip>,
    /// Scene time at which the clip starts.
    pub start: f32,
    /// Playback speed (1 = real time).
    pub speed: f32,
    /// Start over after the last keyframe (otherwise hold it).
    pub looping: bool,
    /// Share in the blend where several players animate the same property of a node
    /// (normalized over them; 0 leaves it to the others).
    pub weight: f32,
}

impl AnimationPlayer {
    /// Plays `clip` from time 0 at normal speed, looping.
    pub fn new(clip: Handle<AnimationClip>) -> Self {
        Self {
            clip,
            start: 0.0,
            speed: 1.0,
            looping: true,
            weight: 1.0,
        }
    }

    /// The clip-local time at scene time `elapsed`, for a clip of length `duration`.
    pub fn local_time(&self, elapsed: f32, duration: f32) -> f32 {
        let t = (elapsed - self.start) * self.speed;
        if self.looping && duration > 0.0 {
            t.rem_euclid(duration)
        } else {
            t
        }
    }
}

/// A skeleton binding for a skinned mesh entity (glTF skin): the joint entities and the
/// inverse bind matrices that take the mesh into each joint's space. The Transform stage
/// writes the skinned vertices (in world space) into [`SkinnedMesh::skinned`].
#[derive(Component, Debug, Clone, PartialEq)]
pub struct Skin {
    /// Joint entities, indexed by the mesh's joint indices.
    pub joints: Vec<Entity>,
    /// One per joint (identity when the file gives none).
    pub inverse_bind_matrices: Vec<Mat4>,
}

/// The bind-pose mesh a skinned entity deforms; its [`crate::Mesh3d`] points at
/// `skinned`, which the Transform stage rewrites every frame.
#[derive(Component, Debug, Clone, Copy, PartialEq, Eq)]
pub struct SkinnedMesh {
    /// The mesh as authored (bind pose, model space).
    pub bind_pose: Handle<Mesh>,
    /// The deformed mesh drawn (world space: the entity's own transform is not applied).
    pub skinned: Handle<Mesh>,
}
