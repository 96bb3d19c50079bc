//! Per-pixel Phong shading of a run of pixels of one triangle, [`LANES`] pixels at a time in
//! structure-of-arrays form on SIMD vectors (`wide::f32x8`: one AVX register, or two SSE
//! ones on the baseline x86-64 target). Each lane performs exactly the floating-point
//! operations of the scalar [`light_point`] (same order, no fused multiply-add), so the
//! result is bit-identical to it; branches on a lane's values (a light below the surface, a
//! degenerate half vector) become selects.
//!
//! [`light_point`]: super::light_point

use super::{BaseColor, LightSample, PreparedKind, ShadedPixels};
use glam::{Vec3, Vec4};
use limner_engine::pipeline::View;
use limner_engine::{Material, SpecularModel};
use wide::{CmpGt, CmpLt, f32x4, f32x8};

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

    /// glam's `try_normalize`: the unit vector and where it exists (an all-ones mask:
    /// `1 / length` finite and positive).
    #[inline(always)]
    fn try_normalize(self) -> (Self, Lane) {
        let rcp = Lane::ONE / self.length();
        let ok = rcp.cmp_gt(Lane::ZERO) & rcp.cmp_lt(Lane::splat(f32::INFINITY));
        (self.scale(rcp), ok)
    }

    /// glam's `normalize_or`. Every lane normalizes in practice: then no select is needed.
    #[inline(always)]
    fn normalize_or(self, fallback: Self) -> Self {
        let (unit, ok) = self.try_normalize();
        if ok.all() {
            unit
        } else {
            Self::select(ok, unit, fallback)
        }
    }

    #[inline(always)]
    fn select(mask: Lane, a: Self, b: Self) -> Self {
        Self {
            x: mask.blend(a.x, b.x),
            y: mask.blend(a.y, b.y),
            z: mask.blend(a.z, b.z),
        }
    }

    /// `self + radiance · factor` where `mask` holds, `self` elsewhere: elsewhere the factor
    /// is masked to +0, and `radiance · 0 = 0` for the finite, non-negative radiance of a
    /// valid light. (One mask per lane instead of a select per component; the only
    /// difference, a −0 sum turned +0, vanishes once a color is added to it.)
    #[inline(always)]
    fn add_light_where(&mut self, mask: Lane, radiance: Self, factor: Lane) {
        *self = self.add(radiance.scale(factor & mask));
    }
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

/// The material constants of the lighting equation (pixels of one batch share them).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PhongParams {
    ambient: f32,
    diffuse: f32,
    specular: f32,
    shininess: f32,
    /// `shininess` as a whole exponent, if it is one.
    exponent: Option<u32>,
    model: SpecularModel,
}

impl PhongParams {
    /// The constants of `material`.
    pub fn of(material: &Material) -> Self {
        Self {
            ambient: material.ambient,
            diffuse: material.diffuse,
            specular: material.specular,
            shininess: material.shininess,
            exponent: super::whole_exponent(material.shininess),
            model: material.specular_model,
        }
    }
}

/// Phong pixels gathered across triangles until [`LANES`] of them can be lit together.
/// Each holds its interpolated world position, normal (not yet normalized) and base color,
/// and where its result goes. Pixels are kept as rows (one `Vec4` each, as interpolated)
/// and turned into lanes by transposes: writing lanes one float at a time and reading
/// them back as vectors would stall on store forwarding.
pub struct PhongBatch {
    params: Option<PhongParams>,
    /// The draw whose constants `params` are, if known: its pixels need no comparison.
    draw: Option<u32>,
    len: usize,
    p: [Vec4; LANES],
    n: [Vec4; LANES],
    base: [Vec4; LANES],
    index: [usize; LANES],
    textured: [bool; LANES],
}

impl Default for PhongBatch {
    fn default() -> Self {
        Self {
            params: None,
            draw: None,
            len: 0,
            p: [Vec4::ZERO; LANES],
            n: [Vec4::ZERO; LANES],
            base: [Vec4::ZERO; LANES],
            index: [0; LANES],
            textured: [false; LANES],
        }
    }
}

/// Lanes `0..4` from `a`, `4..8` from `b` (the same bytes: on SSE an `f32x8` is two
/// `f32x4` registers, so this moves nothing).
#[inline(always)]
fn join(a: f32x4, b: f32x4) -> Lane {
    bytemuck::cast([a, b])
}

/// Lanes `0..4` and `4..8`.
#[inline(always)]
fn split(v: Lane) -> [f32x4; 2] {
    bytemuck::cast(v)
}

/// The `x, y, z` of [`LANES`] rows as lanes (their `w` is ignored).
#[inline(always)]
fn rows_to_lanes(rows: &[Vec4; LANES]) -> V3 {
    let half = |r: &[Vec4]| f32x4::transpose([0, 1, 2, 3].map(|k| f32x4::from(r[k].to_array())));
    let [ax, ay, az, _] = half(&rows[..4]);
    let [bx, by, bz, _] = half(&rows[4..]);
    V3 {
        x: join(ax, bx),
        y: join(ay, by),
        z: join(az, bz),
    }
}

/// Lanes as rows `(x, y, z, w)`, one per pixel.
#[inline(always)]
fn lanes_to_rows(v: V3, w: f32) -> [Vec4; LANES] {
    let ([x0, x1], [y0, y1], [z0, z1]) = (split(v.x), split(v.y), split(v.z));
    let w = f32x4::splat(w);
    let [a, b] = [[x0, y0, z0, w], [x1, y1, z1, w]].map(f32x4::transpose);
    let row = |r: f32x4| Vec4::from_array(r.to_array());
    [
        row(a[0]),
        row(a[1]),
        row(a[2]),
        row(a[3]),
        row(b[0]),
        row(b[1]),
        row(b[2]),
        row(b[3]),
    ]
}

/// Writes the first `base.len()` pixels' results through `put(k, diffuse, specular)`:
/// `diffuse` is the base color times the diffuse light (alpha the base color's, times 1),
/// as [`super::ShadeContext::shade_triangle`] computes it.
#[inline(always)]
fn put_results(base: &[Vec4], light: (V3, V3), mut put: impl FnMut(usize, Vec4, Vec3)) {
    let diffuse = lanes_to_rows(light.0, 1.0);
    let specular = lanes_to_rows(light.1, 0.0);
    for (k, base) in base.iter().enumerate() {
        put(k, *base * diffuse[k], specular[k].truncate());
    }
}

impl PhongBatch {
    /// Makes `params` the material constants of the pixels pushed next, lighting what was
    /// gathered under other constants first.
    #[inline]
    pub fn use_params(&mut self, scene: &PhongScene, params: PhongParams, out: &mut ShadedPixels) {
        if self.params != Some(params) {
            self.flush(scene, out);
            self.params = Some(params);
        }
        self.draw = None;
    }

    /// [`Self::use_params`] for the constants of draw `draw`: only compared when the draw
    /// changes.
    #[inline]
    pub fn use_draw_params(
        &mut self,
        scene: &PhongScene,
        draw: u32,
        params: &PhongParams,
        out: &mut ShadedPixels,
    ) {
        if self.draw != Some(draw) {
            self.use_params(scene, *params, out);
            self.draw = Some(draw);
        }
    }

    /// Adds pixel `index` of `out` (world position, unnormalized normal, base color; whether
    /// Texturing textures it); lights the batch when it is full.
    #[inline]
    pub fn push(
        &mut self,
        scene: &PhongScene,
        (p, n, base): (Vec4, Vec4, Vec4),
        (index, textured): (usize, bool),
        out: &mut ShadedPixels,
    ) {
        let k = self.len;
        (self.p[k], self.n[k], self.base[k]) = (p, n, base);
        (self.index[k], self.textured[k]) = (index, textured);
        self.len += 1;
        if self.len == LANES {
            self.flush(scene, out);
        }
    }

    /// Lights the pixels gathered so far and writes them to `out` as
    /// [`super::ShadeContext::shade_triangle`] would (unused lanes compute on zeros).
    pub fn flush(&mut self, scene: &PhongScene, out: &mut ShadedPixels) {
        let Some(params) = self.params else { return };
        if self.len == 0 {
            return;
        }
        let light = light_lanes(
            scene,
            &params,
            rows_to_lanes(&self.p),
            rows_to_lanes(&self.n),
        );
        let (index, textured) = (&self.index, &self.textured);
        put_results(&self.base[..self.len], light, |k, d, s| {
            out.put(index[k], d, s, textured[k]);
        });
        self.len = 0;
        // Stale lanes keep finite values: no NaN work on the next partial batch.
    }
}

/// A Phong triangle's attributes at its three screen corners.
#[derive(Debug, Clone, Copy)]
pub struct PhongCorners<'a> {
    /// World positions (`w` = 0).
    pub p: &'a [Vec4; 3],
    /// World normals (facing the viewer, not yet normalized; `w` = 0).
    pub n: &'a [Vec4; 3],
    /// Base color.
    pub base: &'a BaseColor,
}

/// Lights [`LANES`] consecutive pixels of one Phong triangle at barycentrics `bary` straight
/// into pixels `at..` of `out`: interpolated in lanes, with no gather through a
/// [`PhongBatch`]. Each lane computes what the batch (and the scalar
/// [`super::light_point`]) would: `blend3`'s operations in its order.
#[inline]
pub fn shade_block(
    scene: &PhongScene,
    params: &PhongParams,
    corners: &PhongCorners,
    bary: &[[f32; 2]],
    (at, textured): (usize, bool),
    out: &mut ShadedPixels,
) {
    let bary = &bary[..LANES];
    // Four pixels' `(b1, b2)` per row, transposed: pixels 0, 2, 4, 6 in the first two rows.
    let flat = bary.as_flattened();
    let quad = |j: usize| f32x4::from([flat[j], flat[j + 1], flat[j + 2], flat[j + 3]]);
    let [even1, even2, odd1, odd2] = f32x4::transpose([quad(0), quad(4), quad(8), quad(12)]);
    // Lanes in pixel order 0, 2, 4, 6, 1, 3, 5, 7: each computes alone, so the order only
    // matters when the results are written back.
    let (b1, b2) = (join(even1, odd1), join(even2, odd2));
    let b0 = Lane::ONE - b1 - b2;
    let blend = |v: &[Vec4; 3]| V3 {
        x: Lane::splat(v[0].x) * b0 + Lane::splat(v[1].x) * b1 + Lane::splat(v[2].x) * b2,
        y: Lane::splat(v[0].y) * b0 + Lane::splat(v[1].y) * b1 + Lane::splat(v[2].y) * b2,
        z: Lane::splat(v[0].z) * b0 + Lane::splat(v[1].z) * b1 + Lane::splat(v[2].z) * b2,
    };
    let light = light_lanes(scene, params, blend(corners.p), blend(corners.n));
    const PIXEL: [usize; LANES] = [0, 2, 4, 6, 1, 3, 5, 7];
    if let (BaseColor::Uniform(c), false) = (corners.base, textured) {
        // Only the lit color is written: combined in lanes, one transpose.
        let (diffuse, specular) = light;
        let lit = V3 {
            x: Lane::splat(c.x) * diffuse.x + specular.x,
            y: Lane::splat(c.y) * diffuse.y + specular.y,
            z: Lane::splat(c.z) * diffuse.z + specular.z,
        };
        for (k, color) in lanes_to_rows(lit, 1.0).into_iter().enumerate() {
            out.color[at + PIXEL[k]] = color;
        }
        return;
    }
    let base = match corners.base {
        BaseColor::Uniform(c) => [*c; LANES],
        BaseColor::Corners(c) => PIXEL.map(|k| super::blend3(c, bary[k])),
    };
    put_results(&base, light, |k, d, s| {
        out.put(at + PIXEL[k], d, s, textured);
    });
}

/// [`super::light_point`] for [`LANES`] pixels at world positions `p` with interpolated
/// normals `n`: diffuse and specular light.
#[inline(always)]
fn light_lanes(scene: &PhongScene, material: &PhongParams, p: V3, n: V3) -> (V3, V3) {
    let n = n.normalize_or(V3::splat(Vec3::ZERO));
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
        diffuse.add_light_where(above, radiance, Lane::splat(material.diffuse) * n_dot_l);
        if material.specular > 0.0 {
            let term = match material.model {
                SpecularModel::Phong => {
                    let r = n.scale(Lane::splat(2.0) * n_dot_l).sub(l);
                    r.dot(v).max(Lane::ZERO)
                }
                SpecularModel::BlinnPhong => {
                    let (h, ok) = l.add(v).try_normalize();
                    n.dot(h).max(Lane::ZERO) & ok
                }
            };
            let power = power_lanes(term, material);
            specular.add_light_where(above, radiance, Lane::splat(material.specular) * power);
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
fn power_lanes(term: Lane, material: &PhongParams) -> Lane {
    match material.exponent {
        // Powers of two (the usual shininess: 8, 16, 32, ...) are that many squarings, which
        // is what `whole_power` computes for them (its last step multiplies 1 by the square),
        // without its loop.
        Some(n) if n.is_power_of_two() => {
            let square = |b: Lane| b * b;
            match n.trailing_zeros() {
                0 => term,
                1 => square(term),
                2 => square(square(term)),
                3 => square(square(square(term))),
                4 => square(square(square(square(term)))),
                5 => square(square(square(square(square(term))))),
                _ => super::whole_power(term, n, Lane::ONE),
            }
        }
        Some(n) => super::whole_power(term, n, Lane::ONE),
        None => Lane::from(term.to_array().map(|t| t.powf(material.shininess))),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::shading::{blend3, light_point, lit_color, view_vector};
    use crate::test_support::Rng;

    fn view(eye: Vec3, orthographic: bool) -> View {
        crate::test_support::view(eye, (-eye).normalize_or(Vec3::NEG_Z), orthographic)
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
        let p = blend3(c.p, b).truncate();
        let n = blend3(c.n, b).truncate().normalize_or_zero();
        let v = view_vector(scene.view, p);
        let lit = light_point(material, scene.ambient, scene.lights, p, n, v);
        let base = c.base.at(b);
        ((base.truncate() * lit.diffuse).extend(base.w), lit.specular)
    }

    /// Whole exponents (powers of two and others, 0 and 256 at the ends), fractional ones and
    /// one past the whole range.
    const SHININESS: [f32; 11] = [32.0, 1.0, 0.0, 7.5, 256.0, 300.0, 2.0, 4.0, 8.0, 16.0, 64.0];

    #[test]
    fn lanes_are_bit_identical_to_the_scalar_lighting() {
        let mut rng = Rng(0x9e37_79b9_7f4a_7c15);
        for case in 0..400 {
            let p = [0, 1, 2].map(|_| rng.vec3(2.0).extend(0.0));
            let mut scene_lights = lights(&mut rng);
            let mut eye = rng.vec3(5.0);
            if case % 13 == 0 {
                // A pixel exactly at vertex 0 below: put a light, and sometimes the eye, there.
                scene_lights[1].kind = PreparedKind::Point {
                    position: p[0].truncate(),
                    range: 2.0,
                };
                if case % 26 == 0 {
                    eye = p[0].truncate();
                }
            }
            let view = view(eye, case % 5 == 0);
            if case % 10 == 5 {
                // Orthographic, lit from straight behind: `L + V` is exactly zero, so the
                // half vector does not exist (Blinn-Phong's specular term is 0 there).
                scene_lights[0].kind = PreparedKind::Directional {
                    to_light: view.forward,
                };
            }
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
                shininess: SHININESS[case % SHININESS.len()],
                specular: if case % 7 == 0 { 0.0 } else { rng.unit() },
                ..Material::default()
            };
            // Some triangles have a zero normal, or the eye or a light on the surface.
            let mut n = [0, 1, 2].map(|_| rng.vec3(1.0).extend(0.0));
            if case % 11 == 0 {
                n = [Vec4::ZERO; 3];
            }
            // Every third triangle has one base color (no vertex colors).
            let base = match case % 3 {
                0 => BaseColor::Uniform(Vec4::new(rng.unit(), rng.unit(), rng.unit(), 0.5)),
                _ => BaseColor::Corners(
                    [0, 1, 2].map(|_| Vec4::new(rng.unit(), rng.unit(), rng.unit(), 1.0)),
                ),
            };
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
            // Every third pixel has other material constants: the batch is lit early.
            let other = Material {
                shininess: 5.0,
                ..material.clone()
            };
            let material_of = |k: usize| if k % 3 == 2 { &other } else { &material };
            // Every other pixel is textured: only those get their parts written apart.
            let textured = |k: usize| k.is_multiple_of(2);
            let (mut color, mut diffuse, mut specular) = (
                vec![Vec4::NAN; count],
                vec![Vec4::NAN; count],
                vec![Vec3::NAN; count],
            );
            let mut out = ShadedPixels {
                color: &mut color,
                diffuse: &mut diffuse,
                specular: &mut specular,
            };
            let mut batch = PhongBatch::default();
            for (k, &b) in bary.iter().enumerate() {
                let point = (blend3(&p, b), blend3(&n, b), base.at(b));
                let params = PhongParams::of(material_of(k));
                batch.use_params(&scene, params, &mut out);
                batch.push(&scene, point, (k, textured(k)), &mut out);
            }
            batch.flush(&scene, &mut out);
            let bits = |v: Vec4| v.to_array().map(f32::to_bits);
            let bits3 = |v: Vec3| bits(v.extend(0.0));
            // Whole blocks of one triangle's pixels, lit without the batch: textured (the
            // parts written too) and not (the lit color only).
            for textured in [true, false].into_iter().filter(|_| count >= LANES) {
                let (mut c, mut d, mut s) =
                    ([Vec4::NAN; LANES], [Vec4::NAN; LANES], [Vec3::NAN; LANES]);
                let mut block = ShadedPixels {
                    color: &mut c,
                    diffuse: &mut d,
                    specular: &mut s,
                };
                let params = PhongParams::of(&material);
                shade_block(&scene, &params, &corners, &bary, (0, textured), &mut block);
                for k in 0..LANES {
                    let (want_d, want_s) = scalar(&scene, &material, &corners, bary[k]);
                    let color = lit_color(want_d, want_s);
                    assert_eq!(bits(c[k]), bits(color), "case {case} block pixel {k}");
                    if textured {
                        assert_eq!(bits(d[k]), bits(want_d), "case {case} block pixel {k}");
                        assert_eq!(bits3(s[k]), bits3(want_s));
                    } else {
                        assert!(d[k].is_nan() && s[k].is_nan(), "case {case}");
                    }
                }
            }
            for k in 0..count {
                let (d, s) = scalar(&scene, material_of(k), &corners, bary[k]);
                assert_eq!(
                    bits(color[k]),
                    bits(lit_color(d, s)),
                    "case {case} pixel {k}"
                );
                if textured(k) {
                    assert_eq!(bits(diffuse[k]), bits(d), "case {case} pixel {k}");
                    assert_eq!(bits3(specular[k]), bits3(s), "case {case}");
                } else {
                    assert!(diffuse[k].is_nan() && specular[k].is_nan(), "case {case}");
                }
            }
        }
    }
}
