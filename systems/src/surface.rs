//! Rebuilding a pixel's surface from the visibility buffer: which draw and mesh triangle it
//! shows and the barycentric weights over that triangle's vertices, and each draw's mesh,
//! material and textures as Projection's `DrawTable` resolved them. Shared by the stages that read attributes
//! at a pixel (Rasterization's alpha test, Shading, Texturing).
//!
//! It is also where the pixel footprint comes from, for textures sampled with a level of
//! detail: the exact screen-space derivatives of the perspective-correct barycentrics at
//! the pixel center ([`barycentric_derivatives`]), from the screen triangle's fixed-point
//! vertices and `1/w`, so every stage that samples gets the same mip levels.

use crate::sampling::{sample, sample_footprint};
use bevy_ecs::prelude::*;
use bevy_ecs::system::SystemParam;
use glam::{Vec2, Vec3, Vec4};
use limner_engine::pipeline::{DrawEntry, DrawTable, ProjectedGeometry, ScreenTriangle};
use limner_engine::{
    AlphaMode, Assets, Material, Mesh, MipLevel, Texture, TextureFiltering, TextureSlot,
    UvTransform,
};
use std::sync::LazyLock;

/// The surface seen through one pixel.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Surface {
    /// Index into `ProjectedGeometry::draws`.
    pub draw: usize,
    /// The mesh's vertex indices of the triangle.
    pub vertices: [u32; 3],
    /// Perspective-correct barycentric weights over `vertices` at the pixel center.
    pub weights: Vec3,
    /// The triangle faces away from the camera (double-sided materials only).
    pub back_facing: bool,
    /// How `weights` change per pixel step in x and in y (zero unless the draw samples a
    /// texture with a level of detail, [`DrawInputs::footprint`]).
    pub weight_derivatives: [Vec3; 2],
}

impl Surface {
    /// Interpolates a per-vertex attribute.
    #[inline]
    pub fn interpolate<T>(&self, values: &[T]) -> T
    where
        T: Copy + std::ops::Mul<f32, Output = T> + std::ops::Add<Output = T>,
    {
        let [a, b, c] = self.vertices.map(|i| values[i as usize]);
        a * self.weights.x + b * self.weights.y + c * self.weights.z
    }

    /// How a per-vertex attribute changes per pixel step in x and in y.
    #[inline]
    pub fn derivatives<T>(&self, values: &[T]) -> [T; 2]
    where
        T: Copy + std::ops::Mul<f32, Output = T> + std::ops::Add<Output = T>,
    {
        let [a, b, c] = self.vertices.map(|i| values[i as usize]);
        self.weight_derivatives.map(|d| a * d.x + b * d.y + c * d.z)
    }
}

/// The derivatives of perspective-correct barycentrics `(b1, b2)` of screen vertices 1
/// and 2 per pixel step in x and in y, exactly, at a point of `tri` where they are `b`:
/// `[[∂b1/∂x, ∂b2/∂x], [∂b1/∂y, ∂b2/∂y]]`. With screen-space (affine) weights `λᵢ` and
/// `qᵢ = 1/wᵢ`, `bᵢ = λᵢqᵢ / Σλⱼqⱼ`, so `∂bᵢ = w·(qᵢ ∂λᵢ − bᵢ Σ qⱼ ∂λⱼ)` where
/// `w = 1/Σλⱼqⱼ = Σ bⱼ/qⱼ` is the point's clip `w`, and `∂λᵢ` are the edge functions'
/// constant gradients over twice the area. Zero for a degenerate triangle.
#[inline]
pub fn barycentric_derivatives(tri: &ScreenTriangle, [b1, b2]: [f32; 2]) -> [[f32; 2]; 2] {
    let (ex1, ey1) = (
        i64::from(tri.x[1]) - i64::from(tri.x[0]),
        i64::from(tri.y[1]) - i64::from(tri.y[0]),
    );
    let (ex2, ey2) = (
        i64::from(tri.x[2]) - i64::from(tri.x[0]),
        i64::from(tri.y[2]) - i64::from(tri.y[0]),
    );
    // Twice the area in 1/256 px², exact; edge vectors in 1/256 px: gradients per pixel.
    let area = (ex1 * ey2 - ex2 * ey1) as f32;
    let q = tri.inv_w;
    let w = (1.0 - b1 - b2) / q[0] + b1 / q[1] + b2 / q[2];
    if area == 0.0 || !w.is_finite() {
        return [[0.0; 2]; 2];
    }
    let k = 256.0 / area;
    let gradient = |dl1: f32, dl2: f32| {
        let dl0 = -(dl1 + dl2);
        let sum = q[0] * dl0 + q[1] * dl1 + q[2] * dl2;
        [w * (q[1] * dl1 - b1 * sum), w * (q[2] * dl2 - b2 * sum)]
    };
    [
        gradient(ey2 as f32 * k, -(ey1 as f32) * k),
        gradient(-(ex2 as f32) * k, ex1 as f32 * k),
    ]
}

/// A direction in texture space through the linear part of a uv transform.
#[inline]
fn transform_vector(t: &UvTransform, d: Vec2) -> Vec2 {
    let (s, c) = t.rotation.sin_cos();
    let (x, y) = (d.x * t.scale.x, d.y * t.scale.y);
    Vec2::new(c * x + s * y, -s * x + c * y)
}

/// The surface of screen triangle `id` at perspective-correct barycentrics `(b1, b2)` of its
/// screen vertices 1 and 2 (`None` if the draw's mesh is missing).
#[inline]
pub fn surface_of(
    geometry: &ProjectedGeometry,
    draws: &[DrawInputs],
    id: u32,
    [b1, b2]: [f32; 2],
) -> Option<Surface> {
    let source = &geometry.sources[id as usize];
    // A draw whose mesh is missing has no surface.
    draws[source.draw as usize].mesh?;
    let w = geometry.corner_weights(source);
    let weight_derivatives = if draws[source.draw as usize].footprint {
        let (d1, d2) = (w[1] - w[0], w[2] - w[0]);
        barycentric_derivatives(&geometry.triangles[id as usize], [b1, b2])
            .map(|[db1, db2]| d1 * db1 + d2 * db2)
    } else {
        [Vec3::ZERO; 2]
    };
    Some(Surface {
        draw: source.draw as usize,
        vertices: source.vertices,
        weights: w[0] * (1.0 - b1 - b2) + w[1] * b1 + w[2] * b2,
        back_facing: source.back_facing,
        weight_derivatives,
    })
}

/// A material texture slot with its texture looked up.
#[derive(Debug, Clone, Copy)]
pub struct ResolvedSlot<'a> {
    /// The image.
    pub texture: &'a Texture,
    /// Which uv set and transform.
    pub slot: TextureSlot,
    /// The mip levels below the base it samples (empty: level 0 only).
    pub mips: &'a [MipLevel],
    /// Whether samples need the pixel footprint ([`limner_engine::Sampler::needs_lod`]).
    pub lod: bool,
    /// The anisotropy its samples use (1: isotropic).
    pub anisotropy: u8,
}

impl ResolvedSlot<'_> {
    /// Samples the slot at a surface point of `mesh`: linear RGBA and the texel reads made.
    #[inline]
    pub fn sample(&self, mesh: &Mesh, surface: &Surface) -> (Vec4, u64) {
        let uvs = mesh.uv_set(self.slot.tex_coord);
        let uv = surface.interpolate(uvs);
        let transform = &self.slot.transform;
        let identity = transform.is_identity();
        let uv = if identity { uv } else { transform.apply(uv) };
        if !self.lod {
            return sample(self.texture, uv);
        }
        let [dx, dy] = surface.derivatives(uvs);
        let [dx, dy] = if identity {
            [dx, dy]
        } else {
            [dx, dy].map(|d| transform_vector(transform, d))
        };
        sample_footprint(self.texture, self.mips, self.anisotropy, uv, dx, dy)
    }
}

/// Everything about one draw that per-pixel work reads, resolved once per frame.
#[derive(Debug, Clone, Copy)]
pub struct DrawInputs<'a> {
    /// The mesh (`None` if its handle dangles; the Transform stage reports it).
    pub mesh: Option<&'a Mesh>,
    /// The material (the default material when the draw has none).
    pub material: &'a Material,
    /// Base color texture.
    pub base: Option<ResolvedSlot<'a>>,
    /// Metallic-roughness texture.
    pub metallic_roughness: Option<ResolvedSlot<'a>>,
    /// Normal map.
    pub normal: Option<ResolvedSlot<'a>>,
    /// Occlusion texture.
    pub occlusion: Option<ResolvedSlot<'a>>,
    /// Emissive texture.
    pub emissive: Option<ResolvedSlot<'a>>,
    /// Some slot samples with a level of detail: surfaces get their weight derivatives.
    pub footprint: bool,
}

impl DrawInputs<'_> {
    /// The base-color texture applied to this draw's lit color (`diffuse · texture +
    /// specular`), with the mesh it is sampled on: a base texture on a classic shading model
    /// (metallic-roughness surfaces sample theirs inside the BRDF).
    #[inline]
    pub fn applied_texture(&self) -> Option<(&ResolvedSlot<'_>, &Mesh)> {
        match (&self.base, self.mesh) {
            (Some(slot), Some(mesh))
                if self.material.shading != limner_engine::ShadingModel::MetallicRoughness =>
            {
                Some((slot, mesh))
            }
            _ => None,
        }
    }

    /// Base color × vertex color × base texture at a surface point, and the texel reads.
    #[inline]
    pub fn base_color(&self, mesh: &Mesh, surface: &Surface) -> (Vec4, u64) {
        let mut base = self.material.base_color;
        if let Some(colors) = mesh.colors() {
            base *= surface.interpolate(colors);
        }
        match &self.base {
            Some(slot) => {
                let (texel, reads) = slot.sample(mesh, surface);
                (base * texel, reads)
            }
            None => (base, 0),
        }
    }

    /// Whether a fragment at this surface point survives the material's alpha test.
    #[inline]
    pub fn passes_alpha_test(&self, surface: &Surface) -> bool {
        let (AlphaMode::Mask { cutoff }, Some(mesh)) = (self.material.alpha_mode, self.mesh) else {
            return true;
        };
        self.base_color(mesh, surface).0.w >= cutoff
    }
}

/// The default material, for draws without one.
pub static DEFAULT_MATERIAL: LazyLock<Material> = LazyLock::new(Material::default);

/// What per-pixel stages read about the frame's draws: Projection's [`DrawTable`] and the
/// stores its handles point into.
#[derive(SystemParam)]
pub struct DrawAssets<'w, 's> {
    /// Each visible draw's mesh and resolved material.
    pub table: Res<'w, DrawTable>,
    /// Meshes.
    pub meshes: Res<'w, Assets<Mesh>>,
    /// Textures.
    pub textures: Res<'w, Assets<Texture>>,
    /// The allocation of [`DrawAssets::inputs`]' list between frames (empty;
    /// [`crate::recycle`]).
    spare: Local<'s, Spare>,
    /// Mipmaps and anisotropy.
    pub filtering: Res<'w, TextureFiltering>,
}

impl DrawAssets<'_, '_> {
    /// Every draw's inputs, by reference into the table and the stores (no lookup fails:
    /// Projection resolved and reported everything). The list's allocation is the last
    /// frame's: it goes back when the list is dropped.
    pub fn inputs(&self) -> Inputs<'_> {
        let spare = self.spare.lock().map(|mut v| std::mem::take(&mut *v));
        let mut list = crate::recycle::recycle(spare.unwrap_or_default());
        list.extend(
            self.table
                .draws
                .iter()
                .map(|entry| draw_inputs(entry, &self.meshes, &self.textures, &self.filtering)),
        );
        Inputs {
            list,
            home: Some(&self.spare),
        }
    }
}

/// The frame's draw inputs ([`DrawAssets::inputs`]), a slice of [`DrawInputs`] by draw.
/// `Default` is an empty list.
#[derive(Default)]
pub struct Inputs<'a> {
    list: Vec<DrawInputs<'a>>,
    home: Option<&'a Spare>,
}

/// Where [`Inputs`] leaves its allocation (a lock only so that the list can be shared
/// by the workers: it is taken once and given back once per frame).
type Spare = std::sync::Mutex<Vec<DrawInputs<'static>>>;

impl<'a> std::ops::Deref for Inputs<'a> {
    type Target = [DrawInputs<'a>];
    fn deref(&self) -> &Self::Target {
        &self.list
    }
}

impl Drop for Inputs<'_> {
    fn drop(&mut self) {
        if let Some(home) = self.home
            && let Ok(mut spare) = home.lock()
        {
            *spare = crate::recycle::recycle(std::mem::take(&mut self.list));
        }
    }
}

/// One draw's inputs from its table entry.
fn draw_inputs<'a>(
    entry: &'a DrawEntry,
    meshes: &'a Assets<Mesh>,
    textures: &'a Assets<Texture>,
    filtering: &TextureFiltering,
) -> DrawInputs<'a> {
    let material = &entry.material;
    let resolve = |slot: Option<TextureSlot>| {
        let slot = slot?;
        textures.get(slot.texture).map(|texture| {
            let sampler = &texture.sampler;
            ResolvedSlot {
                texture,
                slot,
                // Built here, once per texture (and again after it changed), not per pixel.
                mips: if sampler.uses_mipmaps(filtering) {
                    texture.mip_levels()
                } else {
                    &[]
                },
                lod: sampler.needs_lod(filtering),
                anisotropy: sampler.anisotropy(filtering),
            }
        })
    };
    let slots = [
        resolve(material.base_color_texture),
        resolve(material.metallic_roughness_texture),
        resolve(material.normal_texture),
        resolve(material.occlusion_texture),
        resolve(material.emissive_texture),
    ];
    let footprint = slots.iter().flatten().any(|s| s.lod);
    let [base, metallic_roughness, normal, occlusion, emissive] = slots;
    DrawInputs {
        mesh: meshes.get(entry.mesh),
        material,
        base,
        metallic_roughness,
        normal,
        occlusion,
        emissive,
        footprint,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Perspective-correct (b1, b2) at a screen point, in f64, from the definition.
    fn bary_at(tri: &ScreenTriangle, x: f64, y: f64) -> [f64; 2] {
        let p: Vec<(f64, f64)> = (0..3)
            .map(|i| (f64::from(tri.x[i]) / 256.0, f64::from(tri.y[i]) / 256.0))
            .collect();
        let area = (p[1].0 - p[0].0) * (p[2].1 - p[0].1) - (p[2].0 - p[0].0) * (p[1].1 - p[0].1);
        let l1 = ((x - p[0].0) * (p[2].1 - p[0].1) - (y - p[0].1) * (p[2].0 - p[0].0)) / area;
        let l2 = ((p[1].0 - p[0].0) * (y - p[0].1) - (p[1].1 - p[0].1) * (x - p[0].0)) / area;
        let q = tri.inv_w.map(f64::from);
        let s = (1.0 - l1 - l2) * q[0] + l1 * q[1] + l2 * q[2];
        [l1 * q[1] / s, l2 * q[2] / s]
    }

    #[test]
    fn barycentric_derivatives_match_finite_differences() {
        let mut rng = crate::test_support::Rng(0x9e37_79b9_7f4a_7c15);
        for _ in 0..500 {
            let c: [i32; 6] = std::array::from_fn(|_| (rng.unit() * 200.0 * 256.0) as i32);
            let tri = ScreenTriangle {
                x: [c[0], c[1], c[2]],
                y: [c[3], c[4], c[5]],
                z: [0.5; 3],
                inv_w: [0.05 + rng.unit(), 0.05 + rng.unit(), 0.05 + rng.unit()],
            };
            let area = (i64::from(c[1] - c[0]) * i64::from(c[5] - c[3])
                - i64::from(c[2] - c[0]) * i64::from(c[4] - c[3])) as f64
                / 65536.0;
            if area.abs() < 100.0 {
                continue; // slivers: finite differences, not the formula, lose accuracy
            }
            let (x, y) = (f64::from(rng.unit()) * 200.0, f64::from(rng.unit()) * 200.0);
            let b = bary_at(&tri, x, y);
            if !b.iter().all(|v| v.is_finite()) {
                continue;
            }
            let got = barycentric_derivatives(&tri, [b[0] as f32, b[1] as f32]);
            let h = 1e-4;
            for (axis, (dx, dy)) in [(h, 0.0), (0.0, h)].into_iter().enumerate() {
                let (p, m) = (bary_at(&tri, x + dx, y + dy), bary_at(&tri, x - dx, y - dy));
                for k in 0..2 {
                    let expected = (p[k] - m[k]) / (2.0 * h);
                    let scale = expected.abs().max(1e-3);
                    assert!(
                        (f64::from(got[axis][k]) - expected).abs() / scale < 2e-3,
                        "{tri:?} at ({x}, {y}): axis {axis} b{}: {} vs {expected}",
                        k + 1,
                        got[axis][k]
                    );
                }
            }
        }
    }

    #[test]
    fn an_affine_triangle_has_constant_derivatives() {
        // Equal 1/w: screen-space weights; x from 0 to 10 px on vertex 1, y 0..20 on 2.
        let tri = ScreenTriangle {
            x: [0, 10 * 256, 0],
            y: [0, 0, 20 * 256],
            z: [0.0; 3],
            inv_w: [0.5; 3],
        };
        for b in [[0.1, 0.2], [0.5, 0.3]] {
            let d = barycentric_derivatives(&tri, b);
            let expected = [[0.1, 0.0], [0.0, 0.05]];
            for (row, want) in d.iter().zip(expected) {
                for (got, want) in row.iter().zip(want) {
                    assert!((got - want).abs() < 1e-7, "{d:?} at {b:?}");
                }
            }
        }
    }
}
