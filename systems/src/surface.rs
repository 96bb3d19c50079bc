//! Rebuilding a pixel's surface from the visibility buffer: which draw and mesh triangle it
//! shows and the barycentric weights over that triangle's vertices, and each draw's mesh,
//! material and textures as Projection's `DrawTable` resolved them. Shared by the stages that read attributes
//! at a pixel (Rasterization's alpha test, Shading, Texturing).

use crate::sampling::sample;
use bevy_ecs::prelude::*;
use bevy_ecs::system::SystemParam;
use glam::{Vec3, Vec4};
use limner_engine::pipeline::{
    DrawEntry, DrawTable, NO_TRIANGLE, ProjectedGeometry, VisibilityBuffer,
};
use limner_engine::{AlphaMode, Assets, Material, Mesh, Texture, TextureSlot};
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
    let mesh = draws[source.draw as usize].mesh?;
    let t = source.triangle as usize * 3;
    let indices = mesh.indices();
    let w = geometry.corner_weights(source);
    Some(Surface {
        draw: source.draw as usize,
        vertices: [indices[t], indices[t + 1], indices[t + 2]],
        weights: w[0] * (1.0 - b1 - b2) + w[1] * b1 + w[2] * b2,
        back_facing: source.back_facing,
    })
}

/// The surface at pixel `index`, or `None` where no triangle was drawn.
#[inline]
pub fn surface_at(
    vis: &VisibilityBuffer,
    index: usize,
    geometry: &ProjectedGeometry,
    draws: &[DrawInputs],
) -> Option<Surface> {
    let id = vis.triangle[index];
    if id == NO_TRIANGLE {
        return None;
    }
    surface_of(geometry, draws, id, vis.barycentrics[index])
}

/// A material texture slot with its texture looked up.
#[derive(Debug, Clone, Copy)]
pub struct ResolvedSlot<'a> {
    /// The image.
    pub texture: &'a Texture,
    /// Which uv set and transform.
    pub slot: TextureSlot,
}

impl ResolvedSlot<'_> {
    /// Samples the slot at a surface point of `mesh`: linear RGBA and the texel reads made.
    #[inline]
    pub fn sample(&self, mesh: &Mesh, surface: &Surface) -> (Vec4, u64) {
        let uv = surface.interpolate(mesh.uv_set(self.slot.tex_coord));
        let uv = if self.slot.transform.is_identity() {
            uv
        } else {
            self.slot.transform.apply(uv)
        };
        sample(self.texture, uv)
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
                .map(|entry| draw_inputs(entry, &self.meshes, &self.textures)),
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
) -> DrawInputs<'a> {
    let material = &entry.material;
    let resolve = |slot: Option<TextureSlot>| {
        let slot = slot?;
        textures
            .get(slot.texture)
            .map(|texture| ResolvedSlot { texture, slot })
    };
    DrawInputs {
        mesh: meshes.get(entry.mesh),
        material,
        base: resolve(material.base_color_texture),
        metallic_roughness: resolve(material.metallic_roughness_texture),
        normal: resolve(material.normal_texture),
        occlusion: resolve(material.occlusion_texture),
        emissive: resolve(material.emissive_texture),
    }
}
