//! A screen triangle prepared for lighting ([`TriangleShader`]) and the color of its points
//! ([`ShadeContext`]): Shading lights runs of pixels of it ([`ShadeContext::shade_run`]),
//! the blend pass single fragments ([`ShadeContext::surface_color`]).

use super::{
    Lighting, LightingInputs, ShadedPixels, ShadowLookup, lanes, light_point, pbr, view_vector,
};
use crate::surface::{DrawInputs, Surface, surface_of};
use glam::{Vec3, Vec4};
use limner_engine::pipeline::{Corners, NO_TRIANGLE, ProjectedGeometry, View};
use limner_engine::{Mesh, ShadingModel, Topology};

/// One shaded surface point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ShadedPoint {
    /// Base color × diffuse light (without the base texture, which
    /// [`ShadeContext::surface_color`] applies), or for metallic-roughness materials the
    /// final color (their textures are already applied).
    pub diffuse: Vec4,
    /// Light added on top.
    pub specular: Vec3,
    /// Texel reads made.
    pub texture_samples: u64,
}

impl ShadedPoint {
    /// Nothing to shade (the draw's mesh is missing).
    pub const NONE: ShadedPoint = ShadedPoint {
        diffuse: Vec4::ZERO,
        specular: Vec3::ZERO,
        texture_samples: 0,
    };
}

/// What shading one pixel needs, borrowed for the frame.
pub struct ShadeContext<'a> {
    /// The camera.
    pub view: &'a View,
    /// The frame's geometry.
    pub geometry: &'a ProjectedGeometry,
    /// Per-draw mesh, material and textures.
    pub draws: &'a [DrawInputs<'a>],
    /// Lights.
    pub lighting: &'a LightingInputs,
    /// The shadow maps the lights' shadows are looked up in.
    pub shadows: ShadowLookup<'a>,
}

/// A screen triangle prepared for shading: its attributes at the three screen vertices
/// (clipping weights and world transforms already applied), so that each covered pixel
/// only interpolates with its barycentrics. Consecutive pixels of one triangle reuse it.
#[derive(Debug, Clone, Copy)]
pub struct TriangleShader {
    /// The screen triangle ([`NO_TRIANGLE`] while unused).
    pub id: u32,
    draw: u32,
    /// A base-color texture scales its diffuse light ([`DrawInputs::applied_texture`]).
    textured: bool,
    base: BaseColor,
    kind: ShaderKind,
}

/// A triangle's base color (material color × vertex colors).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum BaseColor {
    /// The same at all three corners (always so without vertex colors): the color of every
    /// pixel, exactly, with no interpolation.
    Uniform(Vec4),
    /// At the screen corners, interpolated per pixel.
    Corners([Vec4; 3]),
}

impl BaseColor {
    /// The base color of corners `c`, uniform when they are equal.
    #[inline]
    pub fn of(c: [Vec4; 3]) -> Self {
        if c[0] == c[1] && c[1] == c[2] {
            BaseColor::Uniform(c[0])
        } else {
            BaseColor::Corners(c)
        }
    }

    /// The base color at perspective-correct barycentrics `(b1, b2)`.
    #[inline(always)]
    pub fn at(&self, b: [f32; 2]) -> Vec4 {
        match self {
            BaseColor::Uniform(c) => *c,
            BaseColor::Corners(c) => blend3(c, b),
        }
    }
}

impl TriangleShader {
    /// The triangle as Shading's row blocks light it ([`lanes::shade_row`]): a Phong
    /// triangle without a texture and with one base color; `None` for any other.
    #[inline(always)]
    pub fn phong_view(&self) -> Option<lanes::PhongView<'_>> {
        match (&self.kind, &self.base, self.textured) {
            (ShaderKind::Phong { p, n, params }, BaseColor::Uniform(base), false) => {
                Some(lanes::PhongView {
                    p,
                    n,
                    base,
                    draw: self.draw,
                    params,
                })
            }
            _ => None,
        }
    }

    /// A slot no triangle is prepared in.
    pub const EMPTY: TriangleShader = TriangleShader {
        id: NO_TRIANGLE,
        draw: 0,
        textured: false,
        base: BaseColor::Uniform(Vec4::ZERO),
        kind: ShaderKind::Missing,
    };
}

#[derive(Debug, Clone, Copy)]
enum ShaderKind {
    /// Base color only.
    Unlit,
    /// One lighting result for the whole triangle.
    Flat(Lighting),
    /// Lighting at the screen vertices, interpolated.
    Gouraud([Lighting; 3]),
    /// World position and normal (facing the viewer) over the screen triangle, `w` = 0: four
    /// lanes interpolate them at once, and the lanes kernel transposes them.
    Phong {
        p: Interpolant,
        n: Interpolant,
        /// The material's constants, read once per triangle rather than per run.
        params: lanes::PhongParams,
    },
    /// Metallic-roughness: textures need the mesh surface, rebuilt per pixel.
    MetallicRoughness,
    /// The draw's mesh is missing.
    Missing,
}

/// An attribute over a screen triangle as its value at corner 0 and its changes towards
/// corners 1 and 2: at barycentrics `(b₁, b₂)` it is `origin + Δ₁·b₁ + Δ₂·b₂`, two products
/// per component where the corners' weighted sum takes three (and `b₀`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Interpolant {
    /// The value at corner 0.
    pub origin: Vec4,
    /// Corner 1's value minus corner 0's.
    pub d1: Vec4,
    /// Corner 2's value minus corner 0's.
    pub d2: Vec4,
}

impl Interpolant {
    /// The attribute with these values at the three corners.
    #[inline]
    pub fn of([c0, c1, c2]: [Vec4; 3]) -> Self {
        Self {
            origin: c0,
            d1: c1 - c0,
            d2: c2 - c0,
        }
    }

    /// The value at barycentrics `(b1, b2)` of corners 1 and 2.
    #[inline(always)]
    pub fn at(&self, [b1, b2]: [f32; 2]) -> Vec4 {
        self.origin + self.d1 * b1 + self.d2 * b2
    }
}

/// A vertex attribute at a screen triangle's corners, from its values at the source
/// triangle's vertices: the same or swapped order for unclipped triangles (no arithmetic),
/// the clip weights for clipped ones.
#[inline]
fn at_corners<T>(geometry: &ProjectedGeometry, corners: Corners, values: [T; 3]) -> [T; 3]
where
    T: Copy + std::ops::Mul<f32, Output = T> + std::ops::Add<Output = T>,
{
    match corners {
        Corners::Same => values,
        Corners::Swapped => [values[0], values[2], values[1]],
        Corners::Clipped(i) => geometry.clip_weights[i as usize]
            .map(|w| values[0] * w.x + values[1] * w.y + values[2] * w.z),
    }
}

#[inline]
fn blend3<T>(values: &[T; 3], [b1, b2]: [f32; 2]) -> T
where
    T: Copy + std::ops::Mul<f32, Output = T> + std::ops::Add<Output = T>,
{
    values[0] * (1.0 - b1 - b2) + values[1] * b1 + values[2] * b2
}

impl ShadeContext<'_> {
    /// Prepares screen triangle `id` for shading.
    pub fn triangle(&self, id: u32) -> TriangleShader {
        let mut shader = TriangleShader::EMPTY;
        self.prepare(id, &mut shader);
        shader
    }

    /// Asks for what preparing triangle `id` reads first: its source record (a frame of a
    /// million small triangles finds it in memory, not in the caches, for nearly every
    /// triangle). Ids past the end are ignored.
    #[inline(always)]
    pub fn prefetch_source(&self, id: u32) {
        if let Some(source) = self.geometry.sources.get(id as usize) {
            crate::streaming::prefetch(source);
        }
    }

    /// Prepares screen triangle `id` for shading into `shader`, field by field: a
    /// triangle built elsewhere and moved in would be copied by a call to `memcpy` (its
    /// ≈ 190 bytes), once for nearly every pixel of a million-triangle frame.
    #[inline(always)]
    pub fn prepare(&self, id: u32, shader: &mut TriangleShader) {
        let source = &self.geometry.sources[id as usize];
        let d = source.draw as usize;
        let inputs = &self.draws[d];
        let material = inputs.material;
        let record = &self.geometry.draws[d];
        shader.id = id;
        shader.draw = source.draw;
        shader.textured = inputs.applied_texture().is_some();
        shader.base = BaseColor::Uniform(material.base_color);
        let Some(mesh) = inputs.mesh else {
            shader.kind = ShaderKind::Missing;
            return;
        };
        let corners = |values| at_corners(self.geometry, source.corners, values);
        let vertices = source.vertices;
        let world = vertices.map(|i| (i + record.first_vertex) as usize);
        if let Some(colors) = mesh.colors() {
            let c = corners(vertices.map(|i| colors[i as usize]));
            shader.base = BaseColor::of(c.map(|c| material.base_color * c));
        }
        let facing = if source.back_facing { -1.0 } else { 1.0 };
        let (lights, ambient) = (&self.lighting.lights, self.lighting.ambient);
        let positions = world.map(|i| self.geometry.world_positions[i]);
        shader.kind = match material.shading {
            ShadingModel::MetallicRoughness => ShaderKind::MetallicRoughness,
            ShadingModel::Unlit => ShaderKind::Unlit,
            ShadingModel::Gouraud => ShaderKind::Gouraud(at_corners(
                self.geometry,
                source.corners,
                world.map(|i| self.lighting.vertex_lighting[i]),
            )),
            // Lines and points have no face: the first vertex's normal and position.
            ShadingModel::Flat if mesh.topology() != Topology::Triangles => {
                let (p, n) = (positions[0], self.geometry.world_normals[world[0]]);
                ShaderKind::Flat(light_point(
                    material,
                    ambient,
                    lights,
                    &self.shadows,
                    p,
                    n,
                    view_vector(self.view, p),
                ))
            }
            ShadingModel::Flat => {
                let [a, b, c] = positions;
                let outward = if record.mirrored { -1.0 } else { 1.0 };
                let n = (b - a).cross(c - a).normalize_or_zero() * (facing * outward);
                let centroid = (a + b + c) / 3.0;
                let v = view_vector(self.view, centroid);
                ShaderKind::Flat(light_point(
                    material,
                    ambient,
                    lights,
                    &self.shadows,
                    centroid,
                    n,
                    v,
                ))
            }
            ShadingModel::Phong => ShaderKind::Phong {
                params: lanes::PhongParams::of(material),
                p: Interpolant::of(
                    at_corners(self.geometry, source.corners, positions).map(|p| p.extend(0.0)),
                ),
                n: Interpolant::of(
                    at_corners(
                        self.geometry,
                        source.corners,
                        world.map(|i| self.geometry.world_normals[i] * facing),
                    )
                    .map(|n| n.extend(0.0)),
                ),
            },
        };
    }

    /// The frame's lights and camera, as the [`lanes`] kernel takes them.
    pub fn phong_scene(&self) -> lanes::PhongScene<'_> {
        lanes::PhongScene::new(self.view, self.lighting.ambient, &self.lighting.lights)
            .with_shadows(self.shadows)
    }

    /// Shades a run of pixels of one prepared triangle: pixels `first..` of `out`, at
    /// barycentrics `bary`; returns the texel reads made. Phong pixels are lit in lanes:
    /// the run's whole blocks directly ([`lanes::shade_blocks`]), the rest gathered in
    /// `batch` and lit [`lanes::BATCH_LANES`] at a time (whatever triangle they belong to;
    /// the caller flushes the batch at the end); the others pixel by pixel.
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    pub fn shade_run(
        &self,
        scene: &lanes::PhongScene,
        t: &TriangleShader,
        bary: &[[f32; 2]],
        first: usize,
        batch: &mut lanes::PhongBatch,
        out: &mut ShadedPixels,
    ) -> u64 {
        // Textured pixels are lit one by one below (the texture applied per pixel).
        if let ShaderKind::Phong { p, n, params } = &t.kind
            && !t.textured
        {
            let corners = lanes::PhongCorners {
                p,
                n,
                base: &t.base,
            };
            // Whole blocks of this run go straight to the lanes, even while the batch holds
            // pixels of earlier runs (pixels are lit independently, in any order); the rest
            // waits in the batch for pixels of the next runs.
            // Most runs of small triangles are shorter than a block.
            let done = if bary.len() >= lanes::BLOCK_LANES {
                lanes::shade_blocks(scene, params, &corners, bary, first, out)
            } else {
                0
            };
            let tail = &bary[done..];
            if !tail.is_empty() {
                batch.use_draw_params(scene, t.draw, params, out);
            }
            let at = first + bary.len() - tail.len();
            for (k, &b) in tail.iter().enumerate() {
                let point = (p.at(b), n.at(b), t.base.at(b));
                batch.push(scene, point, at + k, out);
            }
            return 0;
        }
        let mut samples = 0;
        for (k, &b) in bary.iter().enumerate() {
            if t.textured {
                let Some(surface) = surface_of(self.geometry, self.draws, t.id, b) else {
                    continue;
                };
                let (color, reads) = self.surface_color(t, b, &surface);
                // Opaque and alpha-tested surfaces cover the pixel fully; blended ones are
                // composed over this by the blend pass.
                out.color[first + k] = color.truncate().extend(1.0);
                samples += reads;
                continue;
            }
            let shaded = self.shade_triangle(t, b);
            out.put(first + k, shaded.diffuse, shaded.specular);
            samples += shaded.texture_samples;
        }
        samples
    }

    /// The linear RGBA color of a surface point of a prepared triangle: its lighting, then
    /// for the classic models its base-color texture (`diffuse · texture + specular`, what a
    /// forward renderer computes; metallic-roughness surfaces are textured while shaded).
    /// Also returns the texel reads made.
    #[inline]
    pub fn surface_color(
        &self,
        t: &TriangleShader,
        bary: [f32; 2],
        surface: &Surface,
    ) -> (Vec4, u64) {
        let shaded = self.shade_triangle(t, bary);
        let specular = shaded.specular.extend(0.0);
        match self.draws[surface.draw].applied_texture() {
            Some((slot, mesh)) => {
                let (texel, reads) = slot.sample(mesh, surface);
                (
                    shaded.diffuse * texel + specular,
                    shaded.texture_samples + reads,
                )
            }
            None => (shaded.diffuse + specular, shaded.texture_samples),
        }
    }

    /// Shades the point of a prepared triangle at perspective-correct barycentrics
    /// `(b1, b2)` of its screen vertices 1 and 2.
    #[inline]
    pub fn shade_triangle(&self, t: &TriangleShader, bary: [f32; 2]) -> ShadedPoint {
        let lighting = match t.kind {
            ShaderKind::Missing => {
                return ShadedPoint::NONE;
            }
            ShaderKind::MetallicRoughness => {
                return match surface_of(self.geometry, self.draws, t.id, bary) {
                    Some(surface) => self.shade(&surface),
                    None => ShadedPoint::NONE,
                };
            }
            ShaderKind::Unlit => Lighting {
                diffuse: Vec3::ONE,
                specular: Vec3::ZERO,
            },
            ShaderKind::Flat(lighting) => lighting,
            ShaderKind::Gouraud(corners) => blend3(&corners, bary),
            ShaderKind::Phong { p, n, .. } => {
                let material = self.draws[t.draw as usize].material;
                let p = p.at(bary).truncate();
                let n = n.at(bary).truncate().normalize_or_zero();
                let v = view_vector(self.view, p);
                light_point(
                    material,
                    self.lighting.ambient,
                    &self.lighting.lights,
                    &self.shadows,
                    p,
                    n,
                    v,
                )
            }
        };
        let base = t.base.at(bary);
        ShadedPoint {
            diffuse: (base.truncate() * lighting.diffuse).extend(base.w),
            specular: lighting.specular,
            texture_samples: 0,
        }
    }

    /// Shades one metallic-roughness surface point (its textures need the mesh surface).
    #[inline]
    pub fn shade(&self, s: &Surface) -> ShadedPoint {
        let inputs = &self.draws[s.draw];
        let Some(mesh) = inputs.mesh else {
            return ShadedPoint::NONE;
        };
        let record = &self.geometry.draws[s.draw];
        let first = record.first_vertex;
        let world = Surface {
            vertices: s.vertices.map(|i| i + first),
            ..*s
        };
        let facing = if s.back_facing { -1.0 } else { 1.0 };
        self.shade_metallic_roughness(inputs, mesh, s, &world, facing)
    }

    /// glTF metallic-roughness: textures sampled, normal mapped, BRDF evaluated.
    fn shade_metallic_roughness(
        &self,
        inputs: &DrawInputs,
        mesh: &Mesh,
        s: &Surface,
        world: &Surface,
        facing: f32,
    ) -> ShadedPoint {
        let material = inputs.material;
        let (base, mut samples) = inputs.base_color(mesh, s);
        let mut sample = |slot: &Option<crate::surface::ResolvedSlot>| {
            slot.as_ref().map(|slot| {
                let (texel, reads) = slot.sample(mesh, s);
                samples += reads;
                texel
            })
        };
        let (mut metallic, mut roughness) = (material.metallic, material.roughness);
        if let Some(mr) = sample(&inputs.metallic_roughness) {
            roughness *= mr.y;
            metallic *= mr.z;
        }
        let occlusion = sample(&inputs.occlusion)
            .map_or(1.0, |ao| 1.0 + material.occlusion_strength * (ao.x - 1.0));
        let mut emissive = material.emissive;
        if let Some(e) = sample(&inputs.emissive) {
            emissive *= e.truncate();
        }
        let normal_texel = sample(&inputs.normal);
        let p = world.interpolate(&self.geometry.world_positions);
        let mut n = world
            .interpolate(&self.geometry.world_normals)
            .normalize_or_zero()
            * facing;
        if let (Some(texel), Some(tangents)) = (normal_texel, mesh.tangents()) {
            let record = &self.geometry.draws[s.draw];
            let t = s.interpolate(tangents);
            let handedness = if t.w < 0.0 { -1.0 } else { 1.0 };
            let t = record.world.transform_vector3(t.truncate());
            let t = (t - n * n.dot(t)).normalize_or_zero();
            let b = n.cross(t) * handedness;
            let m = (texel.truncate() * 2.0 - Vec3::ONE)
                * Vec3::new(material.normal_scale, material.normal_scale, 1.0);
            n = (t * m.x + b * m.y + n * m.z).normalize_or(n);
        }
        let v = view_vector(self.view, p);
        let color = pbr::shade(
            &pbr::PbrInputs {
                base_color: base.truncate(),
                metallic,
                roughness,
                occlusion,
                emissive,
            },
            self.lighting.pbr_ambient,
            self.lighting.environment.as_ref(),
            &self.lighting.lights,
            &self.shadows,
            p,
            n,
            v,
        );
        ShadedPoint {
            diffuse: color.extend(base.w),
            specular: Vec3::ZERO,
            texture_samples: samples,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn equal_corner_colors_are_one_exact_color() {
        let c = Vec4::new(0.1, 0.7, 0.3, 0.9);
        let uniform = BaseColor::of([c; 3]);
        assert_eq!(uniform, BaseColor::Uniform(c));
        let mut rng = crate::test_support::Rng(7);
        let mut blending_drifts = false;
        for _ in 0..1000 {
            let b1 = rng.unit();
            let b = [b1, (1.0 - b1) * rng.unit()];
            assert_eq!(uniform.at(b), c, "at {b:?}");
            blending_drifts |= blend3(&[c; 3], b) != c;
        }
        // What interpolating the equal corners would have given instead.
        assert!(blending_drifts);
        // Corners that differ in one channel, or are NaN, are interpolated.
        let other = Vec4::new(0.1, 0.7, 0.3, 1.0);
        assert_eq!(
            BaseColor::of([c, c, other]),
            BaseColor::Corners([c, c, other])
        );
        assert!(matches!(
            BaseColor::of([Vec4::NAN; 3]),
            BaseColor::Corners(_)
        ));
        let corners = BaseColor::Corners([c, other, other]);
        assert_eq!(
            corners.at([0.25, 0.5]),
            blend3(&[c, other, other], [0.25, 0.5])
        );
    }
}
