//! Light sources. Position and direction come from the entity's `GlobalTransform`:
//! lights shine along their local −Z (use `Transform::looking_at`).

use bevy_ecs::prelude::*;
use glam::Vec3;

use crate::error::{LimnerError, Result};

/// The kind of light and its kind-specific parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum LightKind {
    /// Parallel rays along the entity's forward (−Z) direction, like the sun.
    Directional,
    /// Radiates from the entity's position, falling off as `1/d²` and smoothly to zero at `range`.
    Point {
        /// Distance beyond which the light contributes nothing.
        range: f32,
    },
    /// A point light restricted to a cone around the entity's forward direction.
    Spot {
        /// Distance beyond which the light contributes nothing.
        range: f32,
        /// Half-angle (radians) inside which the light is at full strength.
        inner_angle: f32,
        /// Half-angle (radians) outside which it is dark; falls off smoothly in between.
        outer_angle: f32,
    },
}

/// A light: kind, linear color and intensity.
#[derive(Component, Debug, Clone, Copy, PartialEq)]
#[require(crate::Transform)]
pub struct Light {
    /// Kind and parameters.
    pub kind: LightKind,
    /// Linear RGB color.
    pub color: Vec3,
    /// Multiplier on color (irradiance for directional lights, intensity at 1 unit for others).
    pub intensity: f32,
    /// Shadow mapping for this light (`None`: it casts no shadows).
    pub shadows: Option<ShadowSettings>,
}

/// How a light casts shadows: the scene is rendered depth-only from the light (one map for
/// a spot light, six cube faces for a point light, 1–4 cascades fitted to the camera's
/// frustum for a directional light) and every lit point compares its own depth with the
/// map's, averaged over a square percentage-closer-filtering (PCF) kernel.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ShadowSettings {
    /// Texels per side of each map (16 to 8192).
    pub map_size: u32,
    /// Constant bias: the lit point is moved this far towards the light (world units)
    /// before its depth is compared, so a surface does not shadow itself ("acne").
    pub depth_bias: f32,
    /// Normal-offset bias: the lit point is moved along its surface normal by this many
    /// shadow-map texels (measured in world units at the point), which removes acne on
    /// surfaces seen at grazing angles without the "peter-panning" a large depth bias causes.
    pub normal_bias: f32,
    /// PCF kernel radius `r`: `(2r + 1)²` texels around the point's texel are compared and
    /// the fraction that passes is the light's visibility (0: one hard comparison; at most 4).
    pub pcf_radius: u32,
    /// Directional lights: cascades (1 to 4), splitting the camera's depth range by the
    /// practical split scheme so that near shadows get more texels. Other lights ignore it.
    pub cascades: u32,
    /// Directional lights: shadows end this far from the camera (world units; infinity:
    /// as far as the camera and the scene's bounds reach).
    pub max_distance: f32,
}

impl Default for ShadowSettings {
    /// 2048² maps, depth bias 0.02, normal bias 1 texel, a 3 × 3 PCF kernel, one cascade.
    fn default() -> Self {
        Self {
            map_size: 2048,
            depth_bias: 0.02,
            normal_bias: 1.0,
            pcf_radius: 1,
            cascades: 1,
            max_distance: f32::INFINITY,
        }
    }
}

impl ShadowSettings {
    /// The default settings with another map size.
    pub fn with_map_size(map_size: u32) -> Self {
        Self {
            map_size,
            ..Self::default()
        }
    }

    /// Checks the settings: map size in 16..=8192, finite non-negative biases, PCF radius
    /// at most 4, 1 to 4 cascades, a positive maximum distance.
    pub fn validate(&self) -> Result<()> {
        let bad = |name, value: String, expected| {
            Err(LimnerError::InvalidParameter {
                name,
                value,
                expected,
            })
        };
        if !(16..=8192).contains(&self.map_size) {
            return bad(
                "shadows.map_size",
                self.map_size.to_string(),
                "in 16..=8192",
            );
        }
        if !(self.depth_bias >= 0.0 && self.depth_bias.is_finite()) {
            return bad(
                "shadows.depth_bias",
                self.depth_bias.to_string(),
                "finite and >= 0",
            );
        }
        if !(self.normal_bias >= 0.0 && self.normal_bias.is_finite()) {
            return bad(
                "shadows.normal_bias",
                self.normal_bias.to_string(),
                "finite and >= 0",
            );
        }
        if self.pcf_radius > 4 {
            return bad(
                "shadows.pcf_radius",
                self.pcf_radius.to_string(),
                "at most 4",
            );
        }
        if !(1..=4).contains(&self.cascades) {
            return bad("shadows.cascades", self.cascades.to_string(), "in 1..=4");
        }
        if self.max_distance.is_nan() || self.max_distance <= 0.0 {
            return bad("shadows.max_distance", self.max_distance.to_string(), "> 0");
        }
        Ok(())
    }
}

impl Light {
    /// A white directional light.
    pub fn directional(intensity: f32) -> Self {
        Self {
            kind: LightKind::Directional,
            color: Vec3::ONE,
            intensity,
            shadows: None,
        }
    }

    /// A white point light.
    pub fn point(intensity: f32, range: f32) -> Self {
        Self {
            kind: LightKind::Point { range },
            color: Vec3::ONE,
            intensity,
            shadows: None,
        }
    }

    /// A white spot light with the given cone half-angles (radians).
    pub fn spot(intensity: f32, range: f32, inner_angle: f32, outer_angle: f32) -> Self {
        Self {
            kind: LightKind::Spot {
                range,
                inner_angle,
                outer_angle,
            },
            color: Vec3::ONE,
            intensity,
            shadows: None,
        }
    }

    /// Returns the light casting shadows with these settings.
    pub fn with_shadows(mut self, settings: ShadowSettings) -> Self {
        self.shadows = Some(settings);
        self
    }

    /// Returns the light with another color.
    pub fn with_color(mut self, color: Vec3) -> Self {
        self.color = color;
        self
    }

    /// Checks the parameters: finite, non-negative intensity and color, positive range,
    /// `0 <= inner < outer <= π/2` for spots.
    pub fn validate(&self) -> Result<()> {
        let bad = |name, value: f32, expected| LimnerError::InvalidParameter {
            name,
            value: value.to_string(),
            expected,
        };
        if !(self.intensity >= 0.0 && self.intensity.is_finite()) {
            return Err(bad("light.intensity", self.intensity, "finite and >= 0"));
        }
        if !(self.color.is_finite() && self.color.min_element() >= 0.0) {
            return Err(LimnerError::InvalidParameter {
                name: "light.color",
                value: format!("{:?}", self.color),
                expected: "finite and >= 0",
            });
        }
        if let Some(shadows) = &self.shadows {
            shadows.validate()?;
        }
        match self.kind {
            LightKind::Directional => {}
            LightKind::Point { range } => {
                if !(range > 0.0 && range.is_finite()) {
                    return Err(bad("light.range", range, "finite and > 0"));
                }
            }
            LightKind::Spot {
                range,
                inner_angle,
                outer_angle,
            } => {
                if !(range > 0.0 && range.is_finite()) {
                    return Err(bad("light.range", range, "finite and > 0"));
                }
                if !(0.0..std::f32::consts::FRAC_PI_2).contains(&inner_angle) {
                    return Err(bad("light.inner_angle", inner_angle, "in [0, π/2)"));
                }
                if !(outer_angle > inner_angle && outer_angle <= std::f32::consts::FRAC_PI_2) {
                    return Err(bad(
                        "light.outer_angle",
                        outer_angle,
                        "in (inner_angle, π/2]",
                    ));
                }
            }
        }
        Ok(())
    }
}

/// Light that reaches every surface equally, scaled by each material's ambient coefficient.
#[derive(Resource, Debug, Clone, Copy, PartialEq)]
pub struct AmbientLight {
    /// Linear RGB color.
    pub color: Vec3,
    /// Multiplier on color.
    pub intensity: f32,
}

impl Default for AmbientLight {
    fn default() -> Self {
        Self {
            color: Vec3::ONE,
            intensity: 0.05,
        }
    }
}
