//! Tone mapping and exposure: how Output turns the pipeline's linear HDR color into the
//! `[0, 1]` range before the sRGB encode.
//!
//! The [`ToneMapping`] resource (absent, or [`ToneMapping::default`]: no exposure change and
//! plain clamping, the fast path) is honored by both backends' Output with the same
//! formulas: the CPU's `encode_frame` applies [`ToneMapping::apply`] to every pixel; the GPU
//! backend draws into a floating-point target and applies the same curve in a full-screen
//! pass (`systems/src/gpu/tonemap.wgsl`) before the hardware's sRGB encode. The curve is
//! applied after everything else, blended surfaces included, to the whole frame (clear
//! color too), per view (a camera rendering into a texture gets a tone-mapped picture, as
//! a screen in the scene would show it).

use crate::error::{LimnerError, Result};
use bevy_ecs::prelude::*;
use glam::Vec3;

/// The curve from exposed linear radiance to display `[0, 1]`, per channel unless said
/// otherwise. Negative and NaN components are taken as 0.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Hash)]
pub enum ToneMapper {
    /// Clamp to `[0, 1]` (no curve).
    #[default]
    None,
    /// Reinhard's simple operator, per channel: `x / (1 + x)`.
    Reinhard,
    /// Krzysztof Narkowicz's fit of the ACES RRT + ODT (2016, "ACES Filmic Tone Mapping
    /// Curve"), per channel: `x (2.51 x + 0.03) / (x (2.43 x + 0.59) + 0.14)`, clamped to
    /// `[0, 1]`. His data was pre-exposed (1 maps to about 0.8); multiply by 0.6, an exposure
    /// of about −0.74 EV, for the original curve's brightness.
    Aces,
    /// The Khronos PBR Neutral tone mapper (2024, the specification in
    /// KhronosGroup/ToneMapping `PBR_Neutral/README.md`): colors whose channels stay within
    /// `[0.08, 0.8]` come out as `c − 0.04` (base colors kept); brighter ones have their
    /// peak compressed towards 1 and are desaturated towards white, without hue shifts.
    Neutral,
}

impl ToneMapper {
    /// Every operator, in the order of their names in [`ToneMapper::NAMES`].
    pub const ALL: [ToneMapper; 4] = [
        ToneMapper::None,
        ToneMapper::Reinhard,
        ToneMapper::Aces,
        ToneMapper::Neutral,
    ];

    /// The names `FromStr` and the command line accept.
    pub const NAMES: [&'static str; 4] = ["none", "reinhard", "aces", "neutral"];

    /// The operator's name (`none`, `reinhard`, `aces`, `neutral`).
    pub fn name(self) -> &'static str {
        Self::NAMES[self as usize]
    }

    /// The curve applied to one linear color (already exposed).
    #[inline]
    pub fn map(self, rgb: Vec3) -> Vec3 {
        // `max` with 0 also turns NaN into 0 (glam's `max` is `f32::max` per lane).
        let c = rgb.max(Vec3::ZERO);
        match self {
            ToneMapper::None => c.min(Vec3::ONE),
            ToneMapper::Reinhard => c / (Vec3::ONE + c),
            ToneMapper::Aces => {
                let (a, b, cc, d, e) = (2.51, 0.03, 2.43, 0.59, 0.14);
                ((c * (c * a + b)) / (c * (c * cc + d) + e)).clamp(Vec3::ZERO, Vec3::ONE)
            }
            ToneMapper::Neutral => pbr_neutral(c),
        }
    }
}

/// Khronos PBR Neutral: `F90 = 0.04`, `Ks = 0.8 − F90`, `Kd = 0.15`; `x = min(R, G, B)`,
/// `f = x − x²/(4 F90)` for `x ≤ 2 F90` else `F90`; `p = max(c − f)`; below `Ks` the result
/// is `c − f`, above it `(c − f)·(pₙ/p)·g + pₙ·(1 − g)` with `pₙ = 1 − (1 − Ks)²/(p + 1 − 2Ks)`
/// and `g = 1 / (Kd (p − pₙ) + 1)`.
#[inline]
fn pbr_neutral(c: Vec3) -> Vec3 {
    const F90: f32 = 0.04;
    const START_COMPRESSION: f32 = 0.8 - F90;
    const DESATURATION: f32 = 0.15;
    let x = c.min_element();
    let offset = if x < 2.0 * F90 {
        x - x * x / (4.0 * F90)
    } else {
        F90
    };
    let c = c - Vec3::splat(offset);
    let peak = c.max_element();
    if peak < START_COMPRESSION {
        return c;
    }
    let d = 1.0 - START_COMPRESSION;
    let new_peak = 1.0 - d * d / (peak + d - START_COMPRESSION);
    let g = 1.0 / (DESATURATION * (peak - new_peak) + 1.0);
    c * (new_peak / peak * g) + Vec3::splat(new_peak * (1.0 - g))
}

impl std::str::FromStr for ToneMapper {
    type Err = LimnerError;
    fn from_str(s: &str) -> Result<Self> {
        Self::NAMES
            .iter()
            .position(|&n| n == s)
            .map(|i| Self::ALL[i])
            .ok_or_else(|| LimnerError::InvalidParameter {
                name: "tonemap",
                value: s.to_string(),
                expected: "none, reinhard, aces or neutral",
            })
    }
}

impl std::fmt::Display for ToneMapper {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// Largest exposure change accepted, in EV either way (`2^±64` keeps every finite radiance
/// limner produces finite).
pub const MAX_EXPOSURE_EV: f32 = 64.0;

/// Exposure and tone curve applied by Output before the sRGB encode (a resource; see the
/// module docs). Built by [`ToneMapping::new`], which checks the exposure.
#[derive(Resource, Debug, Clone, Copy, PartialEq)]
pub struct ToneMapping {
    operator: ToneMapper,
    exposure: f32,
    /// `2^exposure`, computed once (both backends multiply by this same value).
    scale: f32,
}

/// No exposure change, no curve.
impl Default for ToneMapping {
    fn default() -> Self {
        Self {
            operator: ToneMapper::None,
            exposure: 0.0,
            scale: 1.0,
        }
    }
}

impl ToneMapping {
    /// `operator` after multiplying linear color by `2^exposure` (exposure in EV, finite,
    /// within ±[`MAX_EXPOSURE_EV`]).
    pub fn new(operator: ToneMapper, exposure: f32) -> Result<Self> {
        if !(exposure.is_finite() && exposure.abs() <= MAX_EXPOSURE_EV) {
            return Err(LimnerError::InvalidParameter {
                name: "exposure",
                value: exposure.to_string(),
                expected: "finite EV within -64..=64",
            });
        }
        Ok(Self {
            operator,
            exposure,
            scale: exposure.exp2(),
        })
    }

    /// The curve.
    pub fn operator(&self) -> ToneMapper {
        self.operator
    }

    /// The exposure change in EV.
    pub fn exposure(&self) -> f32 {
        self.exposure
    }

    /// The factor linear color is multiplied by, `2^exposure`.
    pub fn scale(&self) -> f32 {
        self.scale
    }

    /// Whether this changes nothing the plain clamp-and-encode would not do (no curve, no
    /// exposure): Output then keeps its fast path.
    pub fn is_identity(&self) -> bool {
        self.operator == ToneMapper::None && self.exposure == 0.0
    }

    /// Exposure, then the curve, of one linear color.
    #[inline]
    pub fn apply(&self, rgb: Vec3) -> Vec3 {
        self.operator.map(rgb * self.scale)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_parse_back() {
        for op in ToneMapper::ALL {
            assert_eq!(op.name().parse::<ToneMapper>().unwrap(), op);
        }
        let err = "filmic".parse::<ToneMapper>().unwrap_err().to_string();
        assert!(err.contains("filmic") && err.contains("neutral"), "{err}");
    }

    #[test]
    fn exposure_is_checked() {
        assert!(ToneMapping::new(ToneMapper::Aces, f32::NAN).is_err());
        assert!(ToneMapping::new(ToneMapper::Aces, 65.0).is_err());
        let t = ToneMapping::new(ToneMapper::None, -2.0).unwrap();
        assert_eq!(t.scale(), 0.25);
        assert!(!t.is_identity());
        assert!(ToneMapping::default().is_identity());
        assert_eq!(ToneMapping::default().scale(), 1.0);
    }
}
