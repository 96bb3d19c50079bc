//! glTF 2.0's metallic-roughness BRDF (the specification's appendix B): Lambert diffuse,
//! the GGX (Trowbridge-Reitz) microfacet distribution, the height-correlated Smith visibility
//! term and Schlick's Fresnel approximation, mixed by metalness.

use super::LightSample;
use glam::Vec3;
use std::f32::consts::PI;

/// The material inputs at one surface point, after textures.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PbrInputs {
    /// Linear base color.
    pub base_color: Vec3,
    /// Metalness in `[0, 1]`.
    pub metallic: f32,
    /// Perceptual roughness in `[0, 1]` (`α = roughness²`).
    pub roughness: f32,
    /// Ambient occlusion factor in `[0, 1]`.
    pub occlusion: f32,
    /// Emitted linear color.
    pub emissive: Vec3,
}

/// Dielectric reflectance at normal incidence (4 %), the spec's `f0` for non-metals.
pub const DIELECTRIC_F0: f32 = 0.04;

/// Smallest `α` used, so that a perfectly smooth surface keeps a finite highlight.
pub const MIN_ALPHA: f32 = 1e-3;

/// GGX normal distribution `D = α² / (π ((N·H)² (α² − 1) + 1)²)`.
#[inline]
pub fn distribution_ggx(n_dot_h: f32, alpha: f32) -> f32 {
    let a2 = alpha * alpha;
    let d = n_dot_h * n_dot_h * (a2 - 1.0) + 1.0;
    a2 / (PI * d * d)
}

/// Height-correlated Smith visibility `V = G / (4 |N·L| |N·V|)`.
#[inline]
pub fn visibility_smith_ggx(n_dot_l: f32, n_dot_v: f32, alpha: f32) -> f32 {
    let a2 = alpha * alpha;
    let gv = n_dot_l * (n_dot_v * n_dot_v * (1.0 - a2) + a2).sqrt();
    let gl = n_dot_v * (n_dot_l * n_dot_l * (1.0 - a2) + a2).sqrt();
    let sum = gv + gl;
    if sum > 0.0 { 0.5 / sum } else { 0.0 }
}

/// Schlick's Fresnel `F = f0 + (1 − f0)(1 − V·H)⁵`.
#[inline]
pub fn fresnel_schlick(f0: Vec3, v_dot_h: f32) -> Vec3 {
    let k = (1.0 - v_dot_h).clamp(0.0, 1.0);
    let k2 = k * k;
    f0 + (Vec3::ONE - f0) * (k2 * k2 * k)
}

/// Outgoing linear radiance at point `p` with unit normal `n`, unit view vector `v`:
/// the BRDF times `N·L` and the radiance of every light, plus ambient light × base color ×
/// occlusion, plus the environment's image-based light × occlusion when there is one,
/// plus emission.
#[allow(clippy::too_many_arguments)]
pub fn shade(
    inputs: &PbrInputs,
    ambient: Vec3,
    environment: Option<&super::ibl::EnvironmentLighting>,
    lights: &[LightSample],
    shadows: &super::ShadowLookup,
    p: Vec3,
    n: Vec3,
    v: Vec3,
) -> Vec3 {
    let metallic = inputs.metallic.clamp(0.0, 1.0);
    let alpha = (inputs.roughness.clamp(0.0, 1.0).powi(2)).max(MIN_ALPHA);
    let c_diff = inputs.base_color * (1.0 - metallic);
    let f0 = Vec3::splat(DIELECTRIC_F0).lerp(inputs.base_color, metallic);
    let n_dot_v = n.dot(v).abs().max(1e-4);
    let mut color = ambient * inputs.base_color * inputs.occlusion + inputs.emissive;
    if let Some(env) = environment {
        let roughness = inputs.roughness.clamp(0.0, 1.0);
        color += env.reflect(n, v, n_dot_v, roughness, c_diff, f0) * inputs.occlusion;
    }
    for (l, radiance, n_dot_l) in super::lights_above(lights, shadows, p, n) {
        let h = (l + v).normalize_or(n);
        let fresnel = fresnel_schlick(f0, v.dot(h).max(0.0));
        let d = distribution_ggx(n.dot(h).max(0.0), alpha);
        let vis = visibility_smith_ggx(n_dot_l, n_dot_v, alpha);
        let diffuse = (Vec3::ONE - fresnel) * c_diff / PI;
        let specular = fresnel * (d * vis);
        color += (diffuse + specular) * radiance * n_dot_l;
    }
    color
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ggx_integrates_to_one_over_the_hemisphere() {
        // ∫ D(h) (n·h) dω = 1 for any α: a Riemann sum in spherical coordinates.
        for alpha in [0.2f32, 0.5, 1.0] {
            let steps = 4000;
            let mut sum = 0.0f64;
            for i in 0..steps {
                let theta = (i as f64 + 0.5) / steps as f64 * std::f64::consts::FRAC_PI_2;
                let c = theta.cos() as f32;
                sum += f64::from(distribution_ggx(c, alpha))
                    * f64::from(c)
                    * theta.sin()
                    * (std::f64::consts::FRAC_PI_2 / steps as f64)
                    * std::f64::consts::TAU;
            }
            assert!((sum - 1.0).abs() < 1e-3, "alpha {alpha}: {sum}");
        }
    }

    #[test]
    fn fresnel_is_f0_head_on_and_one_at_grazing() {
        let f0 = Vec3::splat(0.04);
        assert_eq!(fresnel_schlick(f0, 1.0), f0);
        assert!((fresnel_schlick(f0, 0.0) - Vec3::ONE).abs().max_element() < 1e-6);
    }

    #[test]
    fn rough_dielectric_lit_head_on_matches_the_closed_form() {
        // n = l = v: D = 1/(π α²), V = 1/(4 α)... with α = 1: D = 1/π, V = 1/4,
        // F = f0 = 0.04; result = ((1 − 0.04) c/π + 0.04/(4π)) · E.
        let light = LightSample {
            kind: super::super::PreparedKind::Directional { to_light: Vec3::Z },
            radiance: Vec3::splat(2.0),
            shadow: None,
        };
        let inputs = PbrInputs {
            base_color: Vec3::new(0.5, 0.25, 1.0),
            metallic: 0.0,
            roughness: 1.0,
            occlusion: 1.0,
            emissive: Vec3::ZERO,
        };
        let got = shade(
            &inputs,
            Vec3::ZERO,
            None,
            &[light],
            &super::super::ShadowLookup::NONE,
            Vec3::ZERO,
            Vec3::Z,
            Vec3::Z,
        );
        let want = (inputs.base_color * 0.96 / PI + Vec3::splat(0.04 / (4.0 * PI))) * 2.0;
        assert!((got - want).abs().max_element() < 1e-5, "{got} vs {want}");
    }
}
