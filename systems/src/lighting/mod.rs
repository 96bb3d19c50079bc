//! The lighting model every step that colors a surface point shares: what light arrives at
//! a point (punctual lights with their shadows, ambient, the environment) and what a
//! material makes of it (the classic Flat, Gouraud and Phong models, glTF's
//! metallic-roughness [`pbr`] with image-based light from [`ibl`]). Shading lights the
//! visibility buffer's pixels with it; the blend pass lights transparent fragments with it;
//! neither owns it. [`prepare_lighting`], the first system of Shading, writes the frame's
//! [`LightingInputs`], which both read.
//!
//! - [`context`]: a screen triangle prepared for lighting and a point of it lit
//!   ([`ShadeContext`]).
//! - [`lanes`]: the Phong model on SIMD lanes, bit for bit the scalar [`light_point`].
//! - [`shadows`]: shadow-map lookups; [`fog`]: fog over a lit color.

pub mod context;
pub mod fog;
pub mod ibl;
pub mod lanes;
pub mod pbr;
pub mod shadows;

use crate::surface::DrawAssets;
use bevy_ecs::prelude::*;
pub use context::{BaseColor, Interpolant, ShadeContext, TriangleShader};
use glam::{Vec3, Vec4};
use limner_engine::pipeline::{ActiveView, FrameErrors, ProjectedGeometry, View};
use limner_engine::{
    AmbientLight, GlobalTransform, Light, LightKind, Material, ShadingModel, SpecularModel,
};
pub use shadows::{ShadowInputs, ShadowLookup};

/// A light prepared for shading: world-space position/direction and radiance.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LightSample {
    /// What kind of falloff applies.
    pub kind: PreparedKind,
    /// `color · intensity`.
    pub radiance: Vec3,
    /// Its shadow: an index into the frame's `ShadowViews::lights` (`None`: unshadowed).
    pub shadow: Option<u32>,
}

/// Kind-specific geometry of a [`LightSample`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum PreparedKind {
    /// Unit vector from surfaces towards the light.
    Directional { to_light: Vec3 },
    /// Position and range.
    Point { position: Vec3, range: f32 },
    /// Position, unit spot direction, range and the cosines of the cone angles.
    Spot {
        position: Vec3,
        direction: Vec3,
        range: f32,
        cos_inner: f32,
        cos_outer: f32,
    },
}

/// Smooth range window times inverse-square falloff: `clamp(1 − (d/r)⁴, 0, 1)² / d²`
/// (the curve glTF's KHR_lights_punctual recommends).
#[inline]
pub fn distance_attenuation(distance: f32, range: f32) -> f32 {
    let ratio = distance / range;
    let window = (1.0 - ratio * ratio * ratio * ratio).clamp(0.0, 1.0);
    window * window / (distance * distance).max(1e-8)
}

/// Smooth cone falloff between the outer and inner angles.
#[inline]
pub fn spot_attenuation(cos_angle: f32, cos_inner: f32, cos_outer: f32) -> f32 {
    let t = ((cos_angle - cos_outer) / (cos_inner - cos_outer).max(1e-6)).clamp(0.0, 1.0);
    t * t
}

impl LightSample {
    /// Prepares a light at the given world transform.
    pub fn new(light: &Light, global: &GlobalTransform) -> Self {
        let position = global.translation();
        let direction = global.forward();
        let kind = match light.kind {
            LightKind::Directional => PreparedKind::Directional {
                to_light: -direction,
            },
            LightKind::Point { range } => PreparedKind::Point { position, range },
            LightKind::Spot {
                range,
                inner_angle,
                outer_angle,
            } => PreparedKind::Spot {
                position,
                direction,
                range,
                cos_inner: inner_angle.cos(),
                cos_outer: outer_angle.cos(),
            },
        };
        Self {
            kind,
            radiance: light.color * light.intensity,
            shadow: None,
        }
    }

    /// The unit direction from `p` towards the light and the radiance arriving at `p`.
    #[inline]
    pub fn incidence(&self, p: Vec3) -> Option<(Vec3, Vec3)> {
        match self.kind {
            PreparedKind::Directional { to_light } => Some((to_light, self.radiance)),
            PreparedKind::Point { position, range } => {
                let d = position - p;
                let dist = d.length();
                let l = d.try_normalize()?;
                Some((l, self.radiance * distance_attenuation(dist, range)))
            }
            PreparedKind::Spot {
                position,
                direction,
                range,
                cos_inner,
                cos_outer,
            } => {
                let d = position - p;
                let dist = d.length();
                let l = d.try_normalize()?;
                let cone = spot_attenuation((-l).dot(direction), cos_inner, cos_outer);
                Some((l, self.radiance * distance_attenuation(dist, range) * cone))
            }
        }
    }
}

/// Light at a surface point: `diffuse` multiplies the surface color, `specular` adds to it.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Lighting {
    /// `k_a · ambient + Σ k_d · max(N·L, 0) · radiance`.
    pub diffuse: Vec3,
    /// `Σ k_s · radiance · spec(N, L, V)` where `N·L > 0`.
    pub specular: Vec3,
}

impl std::ops::Mul<f32> for Lighting {
    type Output = Lighting;
    fn mul(self, k: f32) -> Lighting {
        Lighting {
            diffuse: self.diffuse * k,
            specular: self.specular * k,
        }
    }
}

impl std::ops::Add for Lighting {
    type Output = Lighting;
    fn add(self, o: Lighting) -> Lighting {
        Lighting {
            diffuse: self.diffuse + o.diffuse,
            specular: self.specular + o.specular,
        }
    }
}

/// The lights that reach point `p` from above its surface (unit normal `n`): for each, the
/// unit direction to it, the radiance arriving (less what its shadow holds back) and
/// `N·L > 0`.
#[inline]
pub fn lights_above<'a>(
    lights: &'a [LightSample],
    shadows: &'a ShadowLookup<'a>,
    p: Vec3,
    n: Vec3,
) -> impl Iterator<Item = (Vec3, Vec3, f32)> + 'a {
    lights.iter().filter_map(move |light| {
        let (l, radiance) = light.incidence(p)?;
        let n_dot_l = n.dot(l);
        if n_dot_l.is_nan() || n_dot_l <= 0.0 {
            return None;
        }
        match light.shadow {
            None => Some((l, radiance, n_dot_l)),
            Some(shadow) => {
                let visible = shadows.visibility(shadow, p, n, l);
                (visible > 0.0).then_some((l, radiance * visible, n_dot_l))
            }
        }
    })
}

/// The lighting equation at point `p` with unit normal `n`, unit direction to the viewer `v`.
#[inline]
pub fn light_point(
    material: &Material,
    ambient: Vec3,
    lights: &[LightSample],
    shadows: &ShadowLookup,
    p: Vec3,
    n: Vec3,
    v: Vec3,
) -> Lighting {
    let mut diffuse = ambient * material.ambient;
    let mut specular = Vec3::ZERO;
    for (l, radiance, n_dot_l) in lights_above(lights, shadows, p, n) {
        diffuse += radiance * (material.diffuse * n_dot_l);
        if material.specular > 0.0 {
            let term = match material.specular_model {
                SpecularModel::Phong => {
                    let r = 2.0 * n_dot_l * n - l; // l reflected about n
                    r.dot(v).max(0.0)
                }
                SpecularModel::BlinnPhong => {
                    // N·H for H = (L + V) / |L + V|: the dot taken before the division by
                    // the length (one product per pixel instead of three).
                    let half = l + v;
                    let rcp = half.length_recip();
                    if rcp.is_finite() && rcp > 0.0 {
                        (n.dot(half) * rcp).max(0.0)
                    } else {
                        0.0
                    }
                }
            };
            specular += radiance * (material.specular * specular_power(term, material.shininess));
        }
    }
    Lighting { diffuse, specular }
}

/// `term^shininess`; whole exponents up to 256 (the common case) by repeated squaring,
/// which is several times cheaper than `powf`.
#[inline]
pub fn specular_power(term: f32, shininess: f32) -> f32 {
    match whole_exponent(shininess) {
        Some(n) => whole_power(term, n, 1.0),
        None => term.powf(shininess),
    }
}

/// `shininess` as a whole exponent up to 256, the case [`whole_power`] takes.
#[inline]
pub fn whole_exponent(shininess: f32) -> Option<u32> {
    // `as` conversions, not `fract()`: without SSE4.1 `trunc` is a libm call per pixel.
    ((0.0..=256.0).contains(&shininess) && (shininess as u32) as f32 == shininess)
        .then_some(shininess as u32)
}

/// `base^n` by repeated squaring, for scalars and SIMD lanes alike (the same
/// multiplications in the same order).
#[inline(always)]
pub fn whole_power<T: Copy + std::ops::MulAssign>(mut base: T, mut n: u32, one: T) -> T {
    let mut acc = one;
    while n > 0 {
        if n & 1 == 1 {
            acc *= base;
        }
        n >>= 1;
        // No square past the highest bit: unused, and for small bases it is a subnormal
        // number, which this hardware computes many times slower.
        if n > 0 {
            base *= base;
        }
    }
    acc
}

/// The frame's prepared lights, written by Shading and read again by the blend pass
/// (which shades transparent fragments after Texturing).
#[derive(Resource, Debug, Default, Clone)]
pub struct LightingInputs {
    /// Valid lights, in entity order.
    pub lights: Vec<LightSample>,
    /// Ambient radiance of the classic models (`color · intensity`, plus the environment's
    /// mean radiance when there is one).
    pub ambient: Vec3,
    /// Ambient radiance of the metallic-roughness model (`AmbientLight` only: the
    /// environment lights it through [`ibl`]).
    pub pbr_ambient: Vec3,
    /// The frame's image-based light ([`limner_engine::Environment`]), prefiltered.
    pub environment: Option<ibl::EnvironmentLighting>,
    /// Gouraud lighting per world vertex (empty when no draw is Gouraud; only the Gouraud
    /// draws' vertices are filled).
    pub vertex_lighting: Vec<Lighting>,
}

/// The color of a pixel no texture changes: base color × diffuse light plus specular light,
/// covering the pixel fully (blended surfaces are composed over it later, by the blend pass).
#[inline]
pub fn lit_color(diffuse: Vec4, specular: Vec3) -> Vec4 {
    (diffuse + specular.extend(0.0)).truncate().extend(1.0)
}

/// Where one worker's shaded pixels go: its rows of the
/// [`ColorBuffer`](limner_engine::pipeline::ColorBuffer).
pub struct ShadedPixels<'a> {
    /// [`ColorBuffer::color`](limner_engine::pipeline::ColorBuffer::color) rows.
    pub color: &'a mut [Vec4],
}

impl ShadedPixels<'_> {
    /// Writes pixel `i`'s lit color.
    #[inline(always)]
    pub fn put(&mut self, i: usize, diffuse: Vec4, specular: Vec3) {
        self.color[i] = lit_color(diffuse, specular);
    }
}

/// Unit vector from `p` towards the viewer.
#[inline]
pub fn view_vector(view: &View, p: Vec3) -> Vec3 {
    if view.orthographic {
        -view.forward
    } else {
        (view.eye - p).normalize_or(-view.forward)
    }
}

/// Prepares the frame's lighting for every step that lights surface points: the valid
/// lights in entity order (a fixed order keeps sums bit-identical; invalid ones reported),
/// the ambient terms, the prefiltered environment, and the Gouraud draws' per-vertex light.
#[allow(clippy::too_many_arguments)]
pub fn prepare_lighting(
    view: Res<ActiveView>,
    geometry: Res<ProjectedGeometry>,
    assets: DrawAssets,
    ambient: Res<AmbientLight>,
    lights: Query<(Entity, &Light, &GlobalTransform)>,
    shadow_maps: ShadowInputs,
    mut environment: ibl::EnvironmentInputs,
    mut errors: ResMut<FrameErrors>,
    mut out: ResMut<LightingInputs>,
    mut sorted_lights: Local<Vec<(Entity, &'static Light, &'static GlobalTransform)>>,
) {
    let Some(view) = view.0 else {
        return;
    };
    let out = &mut *out;
    out.lights.clear();
    // Last frame's allocation (crate::recycle), refilled.
    let mut sorted: Vec<(Entity, &Light, &GlobalTransform)> =
        crate::recycle::recycle(std::mem::take(&mut *sorted_lights));
    sorted.extend(lights.iter());
    sorted.sort_unstable_by_key(|(e, _, _)| *e);
    for &(entity, light, global) in &sorted {
        match light.validate() {
            Ok(()) if global.is_finite() => out.lights.push(LightSample {
                shadow: shadow_maps.views.of(entity),
                ..LightSample::new(light, global)
            }),
            Ok(()) => errors.push(limner_engine::LimnerError::NonFiniteTransform {
                entity: format!("{entity}"),
            }),
            Err(e) => errors.push(e),
        }
    }
    *sorted_lights = crate::recycle::recycle(sorted);
    let draws = assets.inputs();
    let mut ambient = ambient.color * ambient.intensity;
    out.pbr_ambient = ambient;
    out.environment = environment.lighting().unwrap_or_else(|e| {
        errors.push(e);
        None
    });
    if let Some(env) = &out.environment {
        ambient += env.map.mean * env.intensity;
    }
    out.ambient = ambient;
    let shadows = shadow_maps.lookup(&view);

    // Gouraud: light every vertex of Gouraud draws once.
    // Sized only when some draw is Gouraud: at a million vertices the fill alone costs ~1 ms.
    out.vertex_lighting.clear();
    if draws
        .iter()
        .any(|d| d.material.shading == ShadingModel::Gouraud)
    {
        out.vertex_lighting
            .resize(geometry.world_positions.len(), Lighting::default());
    }
    for (d, record) in geometry.draws.iter().enumerate() {
        if draws[d].material.shading != ShadingModel::Gouraud {
            continue;
        }
        let Some(mesh) = draws[d].mesh else {
            continue;
        };
        let first = record.first_vertex as usize;
        for i in first..first + mesh.positions().len() {
            let p = geometry.world_positions[i];
            let nrm = geometry.world_normals[i];
            let v = view_vector(&view, p);
            out.vertex_lighting[i] =
                light_point(draws[d].material, ambient, &out.lights, &shadows, p, nrm, v);
        }
    }
}
