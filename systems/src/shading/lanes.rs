//! Per-pixel Phong shading of a run of pixels of one triangle, [`LANES`] pixels at a time in
//! structure-of-arrays form on SIMD vectors (`wide::f32x8`: one AVX register, or two SSE
//! ones on the baseline x86-64 target). Each lane performs exactly the floating-point
//! operations of the scalar [`light_point`] (same order, no fused multiply-add), so the
//! result is bit-identical to it; branches on a lane's values (a light below the surface, a
//! degenerate half vector) become selects.
//!
//! [`light_point`]: super::light_point

use super::{LightSample, PreparedKind};
use glam::{Vec3, Vec4};
use limner_engine::pipeline::View;
use limner_engine::{Material, SpecularModel};
use wide::{CmpGt, CmpLt, f32x8};

/// Pixels shaded together.
pub const LANES: usize = 8;

/// One `f32` per lane.
type Lane = f32x8;

/// A 3-vector per lane.
#[derive(Clone, Copy)]
struct V3 {
    x: Lane,
    y: Lane,
    z: Lane,
}

impl V3 {
    #[inline(always)]
    fn splat(v: Vec3) -> Self {
        Self {
            x: Lane::splat(v.x),
            y: Lane::splat(v.y),
            z: Lane::splat(v.z),
        }
    }

    /// `c0·(1 − b1 − b2) + c1·b1 + c2·b2`, as [`super::blend3`] computes it.
    #[inline(always)]
    fn blend(c: &[Vec3; 3], b1: Lane, b2: Lane) -> Self {
        let b0 = Lane::ONE - b1 - b2;
        let axis = |c0: f32, c1: f32, c2: f32| {
            Lane::splat(c0) * b0 + Lane::splat(c1) * b1 + Lane::splat(c2) * b2
        };
        Self {
            x: axis(c[0].x, c[1].x, c[2].x),
            y: axis(c[0].y, c[1].y, c[2].y),
            z: axis(c[0].z, c[1].z, c[2].z),
        }
    }

    #[inline(always)]
    fn add(self, o: Self) -> Self {
        Self {
            x: self.x + o.x,
            y: self.y + o.y,
            z: self.z + o.z,
        }
    }

    #[inline(always)]
    fn sub(self, o: Self) -> Self {
        Self {
            x: self.x - o.x,
            y: self.y - o.y,
            z: self.z - o.z,
        }
    }

    #[inline(always)]
    fn scale(self, s: Lane) -> Self {
        Self {
            x: self.x * s,
            y: self.y * s,
            z: self.z * s,
        }
    }

    /// `(x·x + y·y) + z·z`, glam's order.
    #[inline(always)]
    fn dot(self, o: Self) -> Lane {
        self.x * o.x + self.y * o.y + self.z * o.z
    }

    #[inline(always)]
    fn length(self) -> Lane {
        self.dot(self).sqrt()
    }

    /// glam's `try_normalize`: the unit vector and where it exists (an all-ones mask).
    #[inline(always)]
    fn try_normalize(self) -> (Self, Lane) {
        let rcp = Lane::ONE / self.length();
        let ok = rcp.is_finite() & rcp.cmp_gt(Lane::ZERO);
        (self.scale(rcp), ok)
    }

    /// glam's `normalize_or`.
    #[inline(always)]
    fn normalize_or(self, fallback: Self) -> Self {
        let (unit, ok) = self.try_normalize();
        Self::select(ok, unit, fallback)
    }

    #[inline(always)]
    fn select(mask: Lane, a: Self, b: Self) -> Self {
        Self {
            x: mask.blend(a.x, b.x),
            y: mask.blend(a.y, b.y),
            z: mask.blend(a.z, b.z),
        }
    }

    /// `self + term` where `mask` holds, `self` elsewhere.
    #[inline(always)]
    fn add_where(&mut self, mask: Lane, term: Self) {
        *self = Self::select(mask, self.add(term), *self);
    }
}

/// A Phong-shaded triangle: world position, normal (facing the viewer) and base color at its
/// three screen vertices.
pub struct PhongCorners<'a> {
    /// World positions.
    pub p: &'a [Vec3; 3],
    /// World normals, not yet normalized.
    pub n: &'a [Vec3; 3],
    /// Base color (material × vertex color).
    pub base: &'a [Vec4; 3],
}

/// What every pixel of the frame shares.
pub struct PhongScene<'a> {
    /// The camera.
    pub view: &'a View,
    /// Ambient radiance.
    pub ambient: Vec3,
    /// The lights.
    pub lights: &'a [LightSample],
}

/// Shades pixels at perspective-correct barycentrics `bary` of one Phong triangle, writing
/// `diffuse` and `specular` as [`super::ShadeContext::shade_triangle`] would.
pub fn shade_phong_run(
    scene: &PhongScene,
    material: &Material,
    corners: &PhongCorners,
    bary: &[[f32; 2]],
    diffuse: &mut [Vec4],
    specular: &mut [Vec3],
) {
    for ((bary, diffuse), specular) in bary
        .chunks(LANES)
        .zip(diffuse.chunks_mut(LANES))
        .zip(specular.chunks_mut(LANES))
    {
        // A short last block computes on zero barycentrics; those lanes are not written.
        let (mut b1, mut b2) = ([0.0; LANES], [0.0; LANES]);
        for (k, b) in bary.iter().enumerate() {
            (b1[k], b2[k]) = (b[0], b[1]);
        }
        let (light_diffuse, light_specular) =
            light_lanes(scene, material, corners, Lane::from(b1), Lane::from(b2));
        let [dx, dy, dz] = [light_diffuse.x, light_diffuse.y, light_diffuse.z].map(Lane::to_array);
        let [sx, sy, sz] =
            [light_specular.x, light_specular.y, light_specular.z].map(Lane::to_array);
        for (k, (d, s)) in diffuse.iter_mut().zip(specular.iter_mut()).enumerate() {
            let base = super::blend3(corners.base, [b1[k], b2[k]]);
            *d = (base.truncate() * Vec3::new(dx[k], dy[k], dz[k])).extend(base.w);
            *s = Vec3::new(sx[k], sy[k], sz[k]);
        }
    }
}

/// [`super::light_point`] for [`LANES`] pixels: diffuse and specular light.
#[inline(always)]
fn light_lanes(
    scene: &PhongScene,
    material: &Material,
    corners: &PhongCorners,
    b1: Lane,
    b2: Lane,
) -> (V3, V3) {
    let p = V3::blend(corners.p, b1, b2);
    let n = V3::blend(corners.n, b1, b2).normalize_or(V3::splat(Vec3::ZERO));
    let back = V3::splat(-scene.view.forward);
    let v = if scene.view.orthographic {
        back
    } else {
        V3::splat(scene.view.eye).sub(p).normalize_or(back)
    };
    let mut diffuse = V3::splat(scene.ambient * material.ambient);
    let mut specular = V3::splat(Vec3::ZERO);
    for light in scene.lights {
        let (l, radiance, reaches) = incidence_lanes(light, p);
        let n_dot_l = n.dot(l);
        let above = reaches & n_dot_l.cmp_gt(Lane::ZERO);
        diffuse.add_where(
            above,
            radiance.scale(Lane::splat(material.diffuse) * n_dot_l),
        );
        if material.specular > 0.0 {
            let term = match material.specular_model {
                SpecularModel::Phong => {
                    let r = n.scale(Lane::splat(2.0) * n_dot_l).sub(l);
                    r.dot(v).max(Lane::ZERO)
                }
                SpecularModel::BlinnPhong => {
                    let (h, ok) = l.add(v).try_normalize();
                    ok.blend(n.dot(h).max(Lane::ZERO), Lane::ZERO)
                }
            };
            let power = power_lanes(term, material.shininess);
            specular.add_where(
                above,
                radiance.scale(Lane::splat(material.specular) * power),
            );
        }
    }
    (diffuse, specular)
}

/// [`LightSample::incidence`] per lane: direction to the light, radiance arriving, and
/// where the direction exists (an all-ones mask).
#[inline(always)]
fn incidence_lanes(light: &LightSample, p: V3) -> (V3, V3, Lane) {
    let radiance = V3::splat(light.radiance);
    let all = Lane::ZERO.cmp_lt(Lane::ONE);
    match light.kind {
        PreparedKind::Directional { to_light } => (V3::splat(to_light), radiance, all),
        PreparedKind::Point { position, range } => {
            let d = V3::splat(position).sub(p);
            let dist = d.length();
            let (l, ok) = d.try_normalize();
            (l, radiance.scale(distance_attenuation(dist, range)), ok)
        }
        PreparedKind::Spot {
            position,
            direction,
            range,
            cos_inner,
            cos_outer,
        } => {
            let d = V3::splat(position).sub(p);
            let dist = d.length();
            let (l, ok) = d.try_normalize();
            let cos_angle = V3 {
                x: -l.x,
                y: -l.y,
                z: -l.z,
            }
            .dot(V3::splat(direction));
            // `(radiance · distance term) · cone`, the scalar order.
            let cone = spot_attenuation(cos_angle, cos_inner, cos_outer);
            let arriving = radiance
                .scale(distance_attenuation(dist, range))
                .scale(cone);
            (l, arriving, ok)
        }
    }
}

/// [`super::distance_attenuation`] per lane.
#[inline(always)]
fn distance_attenuation(distance: Lane, range: f32) -> Lane {
    let ratio = distance / Lane::splat(range);
    let window = clamp01(Lane::ONE - ratio * ratio * ratio * ratio);
    window * window / (distance * distance).max(Lane::splat(1e-8))
}

/// [`super::spot_attenuation`] per lane.
#[inline(always)]
fn spot_attenuation(cos_angle: Lane, cos_inner: f32, cos_outer: f32) -> Lane {
    let width = (cos_inner - cos_outer).max(1e-6);
    let t = clamp01((cos_angle - Lane::splat(cos_outer)) / Lane::splat(width));
    t * t
}

/// `f32::clamp(x, 0, 1)` per lane (NaN stays NaN).
#[inline(always)]
fn clamp01(x: Lane) -> Lane {
    let below = x.cmp_lt(Lane::ZERO);
    let above = x.cmp_gt(Lane::ONE);
    below.blend(Lane::ZERO, above.blend(Lane::ONE, x))
}

/// [`super::specular_power`] per lane: the exponent is the same for every lane, so whole
/// exponents square all lanes together.
#[inline(always)]
fn power_lanes(term: Lane, shininess: f32) -> Lane {
    if (0.0..=256.0).contains(&shininess) && (shininess as u32) as f32 == shininess {
        let (mut base, mut n, mut acc) = (term, shininess as u32, Lane::ONE);
        while n > 0 {
            if n & 1 == 1 {
                acc *= base;
            }
            base *= base;
            n >>= 1;
        }
        acc
    } else {
        Lane::from(term.to_array().map(|t| t.powf(shininess)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::shading::{blend3, light_point, view_vector};
    use bevy_ecs::entity::Entity;
    use glam::Mat4;
    use limner_engine::Viewport;

    /// A small deterministic generator (xorshift) for test inputs.
    struct Rng(u64);

    impl Rng {
        fn unit(&mut self) -> f32 {
            self.0 ^= self.0 << 13;
            self.0 ^= self.0 >> 7;
            self.0 ^= self.0 << 17;
            (self.0 >> 40) as f32 / (1u64 << 24) as f32
        }
        fn range(&mut self, lo: f32, hi: f32) -> f32 {
            lo + (hi - lo) * self.unit()
        }
        fn vec3(&mut self, r: f32) -> Vec3 {
            Vec3::new(self.range(-r, r), self.range(-r, r), self.range(-r, r))
        }
    }

    fn view(eye: Vec3, orthographic: bool) -> View {
        View {
            camera: Entity::PLACEHOLDER,
            view: Mat4::IDENTITY,
            projection: Mat4::IDENTITY,
            view_projection: Mat4::IDENTITY,
            eye,
            forward: (-eye).normalize_or(Vec3::NEG_Z),
            orthographic,
            viewport: Viewport {
                x: 0,
                y: 0,
                width: 1,
                height: 1,
            },
            clear_color: Vec4::ZERO,
        }
    }

    fn lights(rng: &mut Rng) -> Vec<LightSample> {
        let mut radiance = || Vec3::new(rng.unit(), rng.unit(), rng.unit()) * 3.0;
        let (r1, r2, r3) = (radiance(), radiance(), radiance());
        vec![
            LightSample {
                kind: PreparedKind::Directional {
                    to_light: rng.vec3(1.0).normalize(),
                },
                radiance: r1,
            },
            LightSample {
                kind: PreparedKind::Point {
                    position: rng.vec3(2.0),
                    range: rng.range(0.5, 4.0),
                },
                radiance: r2,
            },
            LightSample {
                kind: PreparedKind::Spot {
                    position: rng.vec3(2.0),
                    direction: rng.vec3(1.0).normalize(),
                    range: rng.range(1.0, 6.0),
                    cos_inner: 0.9,
                    cos_outer: 0.6,
                },
                radiance: r3,
            },
        ]
    }

    /// What `ShadeContext::shade_triangle` computes for a Phong pixel, one pixel at a time.
    fn scalar(
        scene: &PhongScene,
        material: &Material,
        c: &PhongCorners,
        b: [f32; 2],
    ) -> (Vec4, Vec3) {
        let p = blend3(c.p, b);
        let n = blend3(c.n, b).normalize_or_zero();
        let v = view_vector(scene.view, p);
        let lit = light_point(material, scene.ambient, scene.lights, p, n, v);
        let base = blend3(c.base, b);
        ((base.truncate() * lit.diffuse).extend(base.w), lit.specular)
    }

    #[test]
    fn lanes_are_bit_identical_to_the_scalar_lighting() {
        let mut rng = Rng(0x9e37_79b9_7f4a_7c15);
        for case in 0..400 {
            let p = [rng.vec3(2.0), rng.vec3(2.0), rng.vec3(2.0)];
            let mut scene_lights = lights(&mut rng);
            let mut eye = rng.vec3(5.0);
            if case % 13 == 0 {
                // A pixel exactly at vertex 0 below: put a light, and sometimes the eye, there.
                scene_lights[1].kind = PreparedKind::Point {
                    position: p[0],
                    range: 2.0,
                };
                if case % 26 == 0 {
                    eye = p[0];
                }
            }
            let view = view(eye, case % 5 == 0);
            let scene = PhongScene {
                view: &view,
                ambient: Vec3::splat(rng.unit() * 0.3),
                lights: &scene_lights,
            };
            let material = Material {
                specular_model: if case % 2 == 0 {
                    SpecularModel::BlinnPhong
                } else {
                    SpecularModel::Phong
                },
                shininess: [32.0, 1.0, 0.0, 7.5, 256.0, 300.0][case % 6],
                specular: if case % 7 == 0 { 0.0 } else { rng.unit() },
                ..Material::default()
            };
            // Some triangles have a zero normal, or the eye or a light on the surface.
            let mut n = [rng.vec3(1.0), rng.vec3(1.0), rng.vec3(1.0)];
            if case % 11 == 0 {
                n = [Vec3::ZERO; 3];
            }
            let base = [0, 1, 2].map(|_| Vec4::new(rng.unit(), rng.unit(), rng.unit(), 1.0));
            let corners = PhongCorners {
                p: &p,
                n: &n,
                base: &base,
            };
            let count = 1 + case % 19;
            let bary: Vec<[f32; 2]> = (0..count)
                .map(|k| match (case % 13, k) {
                    (0, 0) => [0.0, 0.0], // exactly at vertex 0
                    _ => {
                        let b1 = rng.unit();
                        [b1, (1.0 - b1) * rng.unit()]
                    }
                })
                .collect();
            let mut diffuse = vec![Vec4::NAN; count];
            let mut specular = vec![Vec3::NAN; count];
            shade_phong_run(
                &scene,
                &material,
                &corners,
                &bary,
                &mut diffuse,
                &mut specular,
            );
            for k in 0..count {
                let (d, s) = scalar(&scene, &material, &corners, bary[k]);
                let bits = |v: Vec4| v.to_array().map(f32::to_bits);
                assert_eq!(bits(diffuse[k]), bits(d), "case {case} pixel {k}");
                assert_eq!(
                    bits(specular[k].extend(0.0)),
                    bits(s.extend(0.0)),
                    "case {case}"
                );
            }
        }
    }
}
