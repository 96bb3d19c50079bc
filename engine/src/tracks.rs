//! Keyframe animation authored in code: [`Track`]s of keys (any [`Animatable`] value) with
//! step, linear or cubic interpolation and an [`Ease`] per track, gathered into [`Clip`]s
//! that animate an entity's translation, rotation, scale, material color, light
//! intensity or anything else (a closure), and an [`Animator`] component that plays
//! several clips on one entity at once, looping, ping-ponging and blended by weight.
//! The Modeling stage's `play_clips` system applies them from `Time`.

use crate::easing::Ease;
use bevy_ecs::prelude::*;
use bevy_ecs::world::EntityWorldMut;
use glam::{Quat, Vec3, Vec4};
use std::sync::Arc;

/// A value keyframes can hold: interpolated between keys and blended across clips.
pub trait Animatable: Copy + Send + Sync + 'static {
    /// The value a fraction `f` of the way from `a` to `b`.
    fn lerp(a: Self, b: Self, f: f32) -> Self;
    /// The cubic (Catmull-Rom) value at fraction `f` between `p1` and `p2`, with `p0` the
    /// key before and `p3` the key after: passes through every key with continuous slope.
    fn cubic(p0: Self, p1: Self, p2: Self, p3: Self, f: f32) -> Self;
    /// Blends values with weights (which sum to 1).
    fn blend(values: &[(Self, f32)]) -> Self;
}

/// Catmull-Rom on anything with vector arithmetic.
fn catmull_rom<T>(p0: T, p1: T, p2: T, p3: T, f: f32) -> T
where
    T: Copy
        + std::ops::Mul<f32, Output = T>
        + std::ops::Add<Output = T>
        + std::ops::Sub<Output = T>,
{
    let (f2, f3) = (f * f, f * f * f);
    let m1 = (p2 - p0) * 0.5;
    let m2 = (p3 - p1) * 0.5;
    p1 * (2.0 * f3 - 3.0 * f2 + 1.0)
        + m1 * (f3 - 2.0 * f2 + f)
        + p2 * (-2.0 * f3 + 3.0 * f2)
        + m2 * (f3 - f2)
}

macro_rules! vector_animatable {
    ($($t:ty => $zero:expr),*) => {$(
        impl Animatable for $t {
            fn lerp(a: Self, b: Self, f: f32) -> Self {
                a + (b - a) * f
            }
            fn cubic(p0: Self, p1: Self, p2: Self, p3: Self, f: f32) -> Self {
                catmull_rom(p0, p1, p2, p3, f)
            }
            fn blend(values: &[(Self, f32)]) -> Self {
                values.iter().fold($zero, |acc, (v, w)| acc + *v * *w)
            }
        }
    )*};
}
vector_animatable!(f32 => 0.0, Vec3 => Vec3::ZERO, Vec4 => Vec4::ZERO);

impl Animatable for Quat {
    /// Spherical linear interpolation (shortest arc).
    fn lerp(a: Self, b: Self, f: f32) -> Self {
        a.slerp(b, f)
    }
    /// Catmull-Rom on the components (neighbors flipped into `p1`'s hemisphere), then
    /// normalized: at the keys it equals them exactly.
    fn cubic(p0: Self, p1: Self, p2: Self, p3: Self, f: f32) -> Self {
        let near = |q: Quat, r: Quat| if q.dot(r) < 0.0 { -q } else { q };
        let p0 = near(p0, p1);
        let p2 = near(p2, p1);
        let p3 = near(p3, p2);
        let v = catmull_rom(
            Vec4::from(p0),
            Vec4::from(p1),
            Vec4::from(p2),
            Vec4::from(p3),
            f,
        );
        Quat::from_vec4(v).normalize()
    }
    /// Weighted sum in the first value's hemisphere, normalized (a weight ½ blend of two
    /// rotations is their slerp halfway for rotations up to 180° apart).
    fn blend(values: &[(Self, f32)]) -> Self {
        let Some((first, _)) = values.first() else {
            return Quat::IDENTITY;
        };
        let sum = values.iter().fold(Vec4::ZERO, |acc, (q, w)| {
            let q = if q.dot(*first) < 0.0 { -*q } else { *q };
            acc + Vec4::from(q) * *w
        });
        sum.try_normalize().map_or(*first, Quat::from_vec4)
    }
}

/// How a track goes from one key to the next.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Interp {
    /// Hold each key's value until the next key.
    Step,
    /// Straight (slerp for rotations).
    #[default]
    Linear,
    /// A Catmull-Rom spline through the keys (end keys repeated at the ends).
    Cubic,
}

/// Keys of one value over time.
#[derive(Debug, Clone, PartialEq)]
pub struct Track<T> {
    keys: Vec<(f32, T)>,
    interp: Interp,
    ease: Ease,
}

impl<T: Animatable> Track<T> {
    /// A track through `keys` (time in seconds, value), sorted by time here, linear and
    /// not eased. Keys at the same time keep their order (a jump).
    pub fn new(keys: impl IntoIterator<Item = (f32, T)>) -> Self {
        let mut keys: Vec<(f32, T)> = keys.into_iter().filter(|(t, _)| t.is_finite()).collect();
        keys.sort_by(|a, b| a.0.total_cmp(&b.0));
        Self {
            keys,
            interp: Interp::Linear,
            ease: Ease::Linear,
        }
    }

    /// With this interpolation.
    pub fn interp(mut self, interp: Interp) -> Self {
        self.interp = interp;
        self
    }

    /// With each segment's fraction shaped by `ease`.
    pub fn ease(mut self, ease: Ease) -> Self {
        self.ease = ease;
        self
    }

    /// The time of the last key (0 without keys).
    pub fn duration(&self) -> f32 {
        self.keys.last().map_or(0.0, |k| k.0)
    }

    /// The value at time `t`, held at the first and last keys; `None` without keys.
    pub fn sample(&self, t: f32) -> Option<T> {
        let keys = &self.keys;
        let first = keys.first()?;
        let last = keys.last()?;
        if t <= first.0 {
            return Some(first.1);
        }
        if t >= last.0 {
            return Some(last.1);
        }
        let next = keys.partition_point(|k| k.0 <= t);
        let prev = next - 1;
        let (t0, t1) = (keys[prev].0, keys[next].0);
        let f = self.ease.apply((t - t0) / (t1 - t0));
        Some(match self.interp {
            Interp::Step => keys[prev].1,
            Interp::Linear => T::lerp(keys[prev].1, keys[next].1, f),
            Interp::Cubic => {
                let p0 = keys[prev.saturating_sub(1)].1;
                let p3 = keys[(next + 1).min(keys.len() - 1)].1;
                T::cubic(p0, keys[prev].1, keys[next].1, p3, f)
            }
        })
    }
}

/// Applies a blended value of a custom track to an entity.
pub type ApplyFn = Arc<dyn Fn(&mut EntityWorldMut<'_>, f32) + Send + Sync>;

/// What one track of a clip animates.
#[derive(Clone)]
pub enum Property {
    /// `Transform::translation`.
    Translation(Track<Vec3>),
    /// `Transform::rotation`.
    Rotation(Track<Quat>),
    /// `Transform::scale`.
    Scale(Track<Vec3>),
    /// The base color of the entity's material (the `Material` asset, shared by every
    /// entity that uses it).
    Color(Track<Vec4>),
    /// `Light::intensity`.
    LightIntensity(Track<f32>),
    /// The weight of morph target `index` (`MorphWeights`, grown as needed).
    MorphWeight(usize, Track<f32>),
    /// Anything else: a number over time, given (blended) to the closure with the entity.
    Custom {
        /// A name, to tell custom tracks apart (tracks of one name blend together).
        name: &'static str,
        /// The values.
        track: Track<f32>,
        /// Writes the value into the entity (any component).
        apply: ApplyFn,
    },
}

impl std::fmt::Debug for Property {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Property::Translation(t) => f.debug_tuple("Translation").field(t).finish(),
            Property::Rotation(t) => f.debug_tuple("Rotation").field(t).finish(),
            Property::Scale(t) => f.debug_tuple("Scale").field(t).finish(),
            Property::Color(t) => f.debug_tuple("Color").field(t).finish(),
            Property::LightIntensity(t) => f.debug_tuple("LightIntensity").field(t).finish(),
            Property::MorphWeight(i, t) => f.debug_tuple("MorphWeight").field(i).field(t).finish(),
            Property::Custom { name, track, .. } => f
                .debug_struct("Custom")
                .field("name", name)
                .field("track", track)
                .finish_non_exhaustive(),
        }
    }
}

impl Property {
    /// The time of the track's last key.
    pub fn duration(&self) -> f32 {
        match self {
            Property::Translation(t) | Property::Scale(t) => t.duration(),
            Property::Rotation(t) => t.duration(),
            Property::Color(t) => t.duration(),
            Property::LightIntensity(t)
            | Property::MorphWeight(_, t)
            | Property::Custom { track: t, .. } => t.duration(),
        }
    }
}

/// Tracks played together on one entity.
#[derive(Debug, Clone, Default)]
pub struct Clip {
    /// The tracks.
    pub tracks: Vec<Property>,
}

impl Clip {
    /// An empty clip.
    pub fn new() -> Self {
        Self::default()
    }

    /// Adds a translation track.
    pub fn translation(mut self, track: Track<Vec3>) -> Self {
        self.tracks.push(Property::Translation(track));
        self
    }

    /// Adds a rotation track.
    pub fn rotation(mut self, track: Track<Quat>) -> Self {
        self.tracks.push(Property::Rotation(track));
        self
    }

    /// Adds a scale track.
    pub fn scale(mut self, track: Track<Vec3>) -> Self {
        self.tracks.push(Property::Scale(track));
        self
    }

    /// Adds a material base-color track (linear RGBA).
    pub fn color(mut self, track: Track<Vec4>) -> Self {
        self.tracks.push(Property::Color(track));
        self
    }

    /// Adds a light-intensity track.
    pub fn light_intensity(mut self, track: Track<f32>) -> Self {
        self.tracks.push(Property::LightIntensity(track));
        self
    }

    /// Adds a track of morph target `index`'s weight.
    pub fn morph_weight(mut self, index: usize, track: Track<f32>) -> Self {
        self.tracks.push(Property::MorphWeight(index, track));
        self
    }

    /// Adds a track of any component: `apply(entity, value)` writes the value.
    pub fn custom(
        mut self,
        name: &'static str,
        track: Track<f32>,
        apply: impl Fn(&mut EntityWorldMut<'_>, f32) + Send + Sync + 'static,
    ) -> Self {
        self.tracks.push(Property::Custom {
            name,
            track,
            apply: Arc::new(apply),
        });
        self
    }

    /// Length in seconds: the last key of any track.
    pub fn duration(&self) -> f32 {
        self.tracks
            .iter()
            .map(Property::duration)
            .fold(0.0, f32::max)
    }
}

/// What a clip does after its last key.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Repeat {
    /// Hold the last key.
    #[default]
    Once,
    /// Start over.
    Loop,
    /// Play backwards to the start, then forwards again.
    PingPong,
}

/// One clip playing in an [`Animator`].
#[derive(Debug, Clone)]
pub struct Layer {
    /// The clip.
    pub clip: Arc<Clip>,
    /// Its share in the blend (weights of the layers animating a property are normalized
    /// to sum to 1; a layer of weight 0 has no effect).
    pub weight: f32,
    /// Scene time at which it starts.
    pub start: f32,
    /// Playback speed (1 = real time).
    pub speed: f32,
    /// After the last key.
    pub repeat: Repeat,
}

impl Layer {
    /// `clip` from time 0 at weight 1, normal speed, once.
    pub fn new(clip: Clip) -> Self {
        Self {
            clip: Arc::new(clip),
            weight: 1.0,
            start: 0.0,
            speed: 1.0,
            repeat: Repeat::Once,
        }
    }

    /// With this weight.
    pub fn weight(mut self, weight: f32) -> Self {
        self.weight = weight;
        self
    }

    /// With this repeat mode.
    pub fn repeat(mut self, repeat: Repeat) -> Self {
        self.repeat = repeat;
        self
    }

    /// Starting at scene time `start`.
    pub fn start(mut self, start: f32) -> Self {
        self.start = start;
        self
    }

    /// At this speed.
    pub fn speed(mut self, speed: f32) -> Self {
        self.speed = speed;
        self
    }

    /// The clip-local time at scene time `elapsed`.
    pub fn local_time(&self, elapsed: f32) -> f32 {
        let t = ((elapsed - self.start) * self.speed).max(0.0);
        let d = self.clip.duration();
        if d <= 0.0 {
            return 0.0;
        }
        match self.repeat {
            Repeat::Once => t.min(d),
            Repeat::Loop => t.rem_euclid(d),
            Repeat::PingPong => {
                let u = t.rem_euclid(2.0 * d);
                if u <= d { u } else { 2.0 * d - u }
            }
        }
    }
}

/// Plays clips on its entity, blended by weight (see [`Layer`]).
#[derive(Component, Debug, Clone, Default)]
pub struct Animator {
    /// The clips playing.
    pub layers: Vec<Layer>,
}

impl Animator {
    /// One clip at weight 1.
    pub fn new(layer: Layer) -> Self {
        Self {
            layers: vec![layer],
        }
    }

    /// And another.
    pub fn with(mut self, layer: Layer) -> Self {
        self.layers.push(layer);
        self
    }
}

/// The weighted blend of what each layer's tracks of one kind give at `elapsed`
/// (`pick` extracts the track of that kind from a property); `None` if no layer with a
/// positive weight animates it.
pub fn blend_layers<T: Animatable>(
    layers: &[Layer],
    elapsed: f32,
    pick: impl Fn(&Property) -> Option<&Track<T>>,
) -> Option<T> {
    let mut values = Vec::new();
    for layer in layers.iter().filter(|l| l.weight > 0.0) {
        let t = layer.local_time(elapsed);
        for track in layer.clip.tracks.iter().filter_map(&pick) {
            if let Some(v) = track.sample(t) {
                values.push((v, layer.weight));
            }
        }
    }
    let total: f32 = values.iter().map(|(_, w)| w).sum();
    if values.is_empty() || total <= 0.0 {
        return None;
    }
    for (_, w) in &mut values {
        *w /= total;
    }
    Some(T::blend(&values))
}

/// Turns the entity (its −Z) towards a point or another entity every frame.
#[derive(Component, Debug, Clone, Copy, PartialEq)]
pub enum LookAt {
    /// A fixed point (in the parent's space).
    Point(Vec3),
    /// Another entity's world position.
    Entity(Entity),
}

/// Moves the entity along a polyline through `points`, at constant speed, taking
/// `duration` seconds from the first point to the last.
#[derive(Component, Debug, Clone, PartialEq)]
pub struct FollowPath {
    /// The path's corners (in the parent's space).
    pub points: Vec<Vec3>,
    /// Seconds for the whole path.
    pub duration: f32,
    /// After the end.
    pub repeat: Repeat,
}

impl FollowPath {
    /// The point at scene time `t` (by arc length), `None` without points.
    pub fn position(&self, t: f32) -> Option<Vec3> {
        let first = *self.points.first()?;
        let lengths: Vec<f32> = self
            .points
            .windows(2)
            .map(|w| w[0].distance(w[1]))
            .collect();
        let total: f32 = lengths.iter().sum();
        if total <= 0.0 || self.duration <= 0.0 {
            return Some(first);
        }
        let d = self.duration;
        let t = t.max(0.0);
        let u = match self.repeat {
            Repeat::Once => t.min(d),
            Repeat::Loop => t.rem_euclid(d),
            Repeat::PingPong => {
                let u = t.rem_euclid(2.0 * d);
                if u <= d { u } else { 2.0 * d - u }
            }
        };
        let mut s = u / d * total;
        for (w, len) in self.points.windows(2).zip(&lengths) {
            if s <= *len && *len > 0.0 {
                return Some(w[0].lerp(w[1], s / len));
            }
            s -= len;
        }
        self.points.last().copied()
    }
}
