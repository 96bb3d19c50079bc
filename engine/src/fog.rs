//! Depth cueing / fog (the book's 9.5.1): surfaces fade into a fog color with their distance
//! from the eye.
//!
//! The [`Fog`] resource (absent: no fog) is applied by both backends with the same formula:
//! the shaded color `c` of a surface point at distance `d` becomes `c·f + fog·(1 − f)`,
//! where the blend factor `f` ([`Fog::factor`]) is 1 near the eye and falls towards 0 far
//! away. `d` is the Euclidean distance from the camera's position to the point in world
//! (= view) space, `|p − eye|`, for perspective and orthographic cameras alike: unlike depth
//! along the view axis it does not change when the camera turns, so fog does not swim at
//! the frame's edges. On the CPU, Shading applies it to every opaque and alpha-tested
//! pixel after lighting and texturing (`systems/src/shading/fog.rs`) and the blend pass to
//! each transparent fragment before composing it; on the GPU the fragment shader does it
//! before the blend. Alpha is left alone.
//!
//! The background (the camera's clear color) is not fogged: it is what the user asked to see
//! where there is no surface. For a horizon that disappears into the fog, use the fog
//! color as the clear color.

use crate::error::{LimnerError, Result};
use bevy_ecs::prelude::*;
use glam::{Vec3, Vec4};

/// How the blend factor falls with distance `d`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum FogFalloff {
    /// `f = (end − d) / (end − start)`, clamped to `[0, 1]`: no fog up to `start`, only fog
    /// from `end` on.
    Linear {
        /// Distance where fog begins.
        start: f32,
        /// Distance where only the fog color is left.
        end: f32,
    },
    /// `f = e^(−density·d)`.
    Exponential {
        /// Extinction per unit of distance.
        density: f32,
    },
    /// `f = e^(−(density·d)²)`: clearer near the eye, thicker beyond.
    ExponentialSquared {
        /// Extinction per unit of distance.
        density: f32,
    },
}

/// Scene-wide fog (a resource). Built by [`Fog::linear`], [`Fog::exponential`] or
/// [`Fog::exponential_squared`], which check their parameters.
#[derive(Resource, Debug, Clone, Copy, PartialEq)]
pub struct Fog {
    color: Vec3,
    falloff: FogFalloff,
}

fn check(name: &'static str, value: f32, ok: bool, expected: &'static str) -> Result<()> {
    if ok {
        Ok(())
    } else {
        Err(LimnerError::InvalidParameter {
            name,
            value: value.to_string(),
            expected,
        })
    }
}

impl Fog {
    fn new(color: Vec3, falloff: FogFalloff) -> Result<Self> {
        for c in color.to_array() {
            check("fog color", c, c.is_finite() && c >= 0.0, "finite and >= 0")?;
        }
        Ok(Self { color, falloff })
    }

    /// Linear fog from `start` to `end` (finite, `0 <= start < end`).
    pub fn linear(color: Vec3, start: f32, end: f32) -> Result<Self> {
        check(
            "fog start",
            start,
            start.is_finite() && start >= 0.0,
            "finite and >= 0",
        )?;
        check(
            "fog end",
            end,
            end.is_finite() && end > start,
            "finite and greater than the fog start",
        )?;
        Self::new(color, FogFalloff::Linear { start, end })
    }

    /// Exponential fog of `density` (finite, `>= 0`).
    pub fn exponential(color: Vec3, density: f32) -> Result<Self> {
        check_density(density)?;
        Self::new(color, FogFalloff::Exponential { density })
    }

    /// Exponential-squared fog of `density` (finite, `>= 0`).
    pub fn exponential_squared(color: Vec3, density: f32) -> Result<Self> {
        check_density(density)?;
        Self::new(color, FogFalloff::ExponentialSquared { density })
    }

    /// The fog color (linear).
    pub fn color(&self) -> Vec3 {
        self.color
    }

    /// How the fog thickens with distance.
    pub fn falloff(&self) -> FogFalloff {
        self.falloff
    }

    /// The blend factor at distance `d` from the eye: the share of the surface's own color
    /// that is left, in `[0, 1]`.
    #[inline]
    pub fn factor(&self, d: f32) -> f32 {
        let f = match self.falloff {
            FogFalloff::Linear { start, end } => (end - d) / (end - start),
            FogFalloff::Exponential { density } => (-(density * d)).exp(),
            FogFalloff::ExponentialSquared { density } => {
                let x = density * d;
                (-(x * x)).exp()
            }
        };
        f.clamp(0.0, 1.0)
    }

    /// A surface color seen from `d` away: `c·f + fog·(1 − f)` on RGB, alpha kept.
    #[inline]
    pub fn apply(&self, color: Vec4, d: f32) -> Vec4 {
        let f = self.factor(d);
        (color.truncate() * f + self.color * (1.0 - f)).extend(color.w)
    }
}

fn check_density(density: f32) -> Result<()> {
    check(
        "fog density",
        density,
        density.is_finite() && density >= 0.0,
        "finite and >= 0",
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parameters_are_checked() {
        assert!(Fog::linear(Vec3::ONE, 5.0, 5.0).is_err());
        assert!(Fog::linear(Vec3::ONE, -1.0, 5.0).is_err());
        assert!(Fog::exponential(Vec3::ONE, f32::NAN).is_err());
        assert!(Fog::exponential_squared(Vec3::ONE, -0.1).is_err());
        assert!(Fog::exponential(Vec3::new(0.5, f32::INFINITY, 0.0), 0.1).is_err());
    }

    #[test]
    fn linear_fog_ramps_between_start_and_end() {
        let fog = Fog::linear(Vec3::ONE, 2.0, 6.0).unwrap();
        assert_eq!(fog.factor(1.0), 1.0);
        assert_eq!(fog.factor(4.0), 0.5);
        assert_eq!(fog.factor(9.0), 0.0);
        assert_eq!(
            fog.apply(Vec4::new(0.0, 0.5, 1.0, 0.25), 4.0),
            Vec4::new(0.5, 0.75, 1.0, 0.25)
        );
    }
}
