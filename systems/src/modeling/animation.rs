//! Animation components driven by `Time`: spinning and orbiting entities.

use bevy_ecs::prelude::*;
use glam::{Quat, Vec3};
use limner_engine::{Time, Transform};

/// Rotates the entity about `axis` (in its parent's space) at `speed` radians per second.
#[derive(Component, Debug, Clone, Copy, PartialEq)]
pub struct Spin {
    /// Rotation axis (need not be normalized; a zero axis does nothing).
    pub axis: Vec3,
    /// Angular speed in radians per second.
    pub speed: f32,
}

/// Moves the entity on a horizontal circle: at time `t` its translation is
/// `center + radius · (sin(phase + speed·t), 0, cos(phase + speed·t))`.
#[derive(Component, Debug, Clone, Copy, PartialEq)]
pub struct Orbit {
    /// Circle center in the parent's space.
    pub center: Vec3,
    /// Circle radius.
    pub radius: f32,
    /// Angular speed in radians per second.
    pub speed: f32,
    /// Angle at `t = 0`, radians.
    pub phase: f32,
}

/// Turns every [`Spin`] entity by `speed · dt` about its axis for each of the frame's
/// [`Time::substeps`] (one `Time::delta`, or each fixed step).
pub(crate) fn spin(time: Res<Time>, mut spinning: Query<(&Spin, &mut Transform)>) {
    for dt in time.substeps() {
        for (spin, mut transform) in &mut spinning {
            if let Some(axis) = spin.axis.try_normalize() {
                let turn = Quat::from_axis_angle(axis, spin.speed * dt);
                transform.rotation = (turn * transform.rotation).normalize();
            }
        }
    }
}

/// Places every [`Orbit`] entity on its circle for `Time::elapsed`.
pub(crate) fn orbit(time: Res<Time>, mut orbiting: Query<(&Orbit, &mut Transform)>) {
    let t = time.elapsed_f32();
    for (orbit, mut transform) in &mut orbiting {
        let (s, c) = (orbit.phase + orbit.speed * t).sin_cos();
        transform.translation = orbit.center + orbit.radius * Vec3::new(s, 0.0, c);
    }
}
