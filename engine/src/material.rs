//! Surface appearance: base color and texture, the shading model, the Phong coefficients and
//! glTF's metallic-roughness inputs (textures, alpha mode, emission).

use crate::assets::Handle;
use crate::error::{LimnerError, Result};
use crate::texture::Texture;
use bevy_ecs::prelude::*;
use glam::{Vec2, Vec3, Vec4};

/// Where lighting is evaluated (Janke ch. on shading).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ShadingModel {
    /// One normal per face: each triangle is lit uniformly (its geometric normal).
    Flat,
    /// Lighting evaluated at the vertices and interpolated across the triangle.
    Gouraud,
    /// Normals interpolated and lighting evaluated at every pixel.
    #[default]
    Phong,
    /// No lighting: the base color (times texture and vertex color) as it is.
    Unlit,
    /// glTF 2.0's physically based metallic-roughness BRDF (spec appendix B: Lambert diffuse,
    /// GGX distribution, Smith height-correlated visibility, Schlick Fresnel), per pixel.
    MetallicRoughness,
}

/// How a material's alpha is used (glTF `alphaMode`).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum AlphaMode {
    /// Alpha ignored: the surface is opaque.
    #[default]
    Opaque,
    /// Fragments with alpha below `cutoff` are not drawn; the rest are opaque.
    Mask {
        /// The alpha threshold (glTF's default is 0.5).
        cutoff: f32,
    },
    /// Blended over what is behind it ("over" operator), drawn back to front after opaque.
    Blend,
}

/// A 2D affine map of texture coordinates (glTF's `KHR_texture_transform`):
/// `uv' = translation · rotation · scale · uv`, rotation counter-clockwise in uv space.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct UvTransform {
    /// Added last.
    pub offset: Vec2,
    /// Radians.
    pub rotation: f32,
    /// Applied first.
    pub scale: Vec2,
}

impl Default for UvTransform {
    fn default() -> Self {
        Self {
            offset: Vec2::ZERO,
            rotation: 0.0,
            scale: Vec2::ONE,
        }
    }
}

impl UvTransform {
    /// Whether this is the identity (so samplers may skip it).
    pub fn is_identity(&self) -> bool {
        *self == Self::default()
    }

    /// Applies the transform to one coordinate pair.
    #[inline]
    pub fn apply(&self, uv: Vec2) -> Vec2 {
        let (s, c) = self.rotation.sin_cos();
        let (x, y) = (uv.x * self.scale.x, uv.y * self.scale.y);
        Vec2::new(c * x + s * y, -s * x + c * y) + self.offset
    }
}

/// A texture as a material slot uses it: which image, which texture-coordinate set of the
/// mesh (0 or 1) and the transform applied to those coordinates first.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TextureSlot {
    /// The image.
    pub texture: Handle<Texture>,
    /// Index of the mesh's texture-coordinate set (`Mesh::uv_set`).
    pub tex_coord: u32,
    /// Transform applied to the coordinates before sampling.
    pub transform: UvTransform,
}

impl From<Handle<Texture>> for TextureSlot {
    fn from(texture: Handle<Texture>) -> Self {
        Self {
            texture,
            tex_coord: 0,
            transform: UvTransform::default(),
        }
    }
}

/// Which specular term the lighting equation uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum SpecularModel {
    /// Phong: `(R·V)^shininess`, `R` the light direction reflected about the normal.
    Phong,
    /// Blinn-Phong: `(N·H)^shininess`, `H` the half vector of light and view directions.
    #[default]
    BlinnPhong,
}

/// A surface material. Colors are linear RGBA.
#[derive(Debug, Clone, PartialEq)]
pub struct Material {
    /// Linear base color (albedo); its alpha is used as [`Material::alpha_mode`] says.
    pub base_color: Vec4,
    /// Optional texture multiplied into the base color (sRGB color, alpha in `a`).
    pub base_color_texture: Option<TextureSlot>,
    /// Where lighting is evaluated.
    pub shading: ShadingModel,
    /// Specular term.
    pub specular_model: SpecularModel,
    /// Ambient coefficient `k_a` (times the scene's [`crate::AmbientLight`]).
    pub ambient: f32,
    /// Diffuse (Lambert) coefficient `k_d`.
    pub diffuse: f32,
    /// Specular coefficient `k_s`.
    pub specular: f32,
    /// Specular exponent.
    pub shininess: f32,
    /// Draw back faces too (their normals flipped towards the viewer).
    pub double_sided: bool,
    /// How alpha is used.
    pub alpha_mode: AlphaMode,
    /// Metalness in `[0, 1]` (MetallicRoughness only).
    pub metallic: f32,
    /// Perceptual roughness in `[0, 1]` (MetallicRoughness only).
    pub roughness: f32,
    /// Roughness in G and metalness in B, multiplying the factors (linear data).
    pub metallic_roughness_texture: Option<TextureSlot>,
    /// Tangent-space normal map (linear data, `n = 2·rgb − 1`), needs mesh tangents.
    pub normal_texture: Option<TextureSlot>,
    /// Scales the normal map's x and y.
    pub normal_scale: f32,
    /// Ambient occlusion in R (linear data).
    pub occlusion_texture: Option<TextureSlot>,
    /// How much occlusion applies: `1 + strength · (ao − 1)`.
    pub occlusion_strength: f32,
    /// Linear emitted color, added after lighting.
    pub emissive: Vec3,
    /// Multiplies `emissive` (sRGB color).
    pub emissive_texture: Option<TextureSlot>,
}

impl Default for Material {
    fn default() -> Self {
        Self {
            base_color: Vec4::ONE,
            base_color_texture: None,
            shading: ShadingModel::Phong,
            specular_model: SpecularModel::BlinnPhong,
            ambient: 1.0,
            diffuse: 1.0,
            specular: 0.25,
            shininess: 32.0,
            double_sided: false,
            alpha_mode: AlphaMode::Opaque,
            metallic: 0.0,
            roughness: 0.5,
            metallic_roughness_texture: None,
            normal_texture: None,
            normal_scale: 1.0,
            occlusion_texture: None,
            occlusion_strength: 1.0,
            emissive: Vec3::ZERO,
            emissive_texture: None,
        }
    }
}

impl Material {
    /// A default Phong-shaded material of the given linear color.
    pub fn from_color(base_color: Vec4) -> Self {
        Self {
            base_color,
            ..Self::default()
        }
    }

    /// A glTF metallic-roughness material with the given factors and no textures.
    pub fn metallic_roughness(base_color: Vec4, metallic: f32, roughness: f32) -> Self {
        Self {
            base_color,
            shading: ShadingModel::MetallicRoughness,
            metallic,
            roughness,
            ..Self::default()
        }
    }

    /// Every texture slot the material uses, base color first.
    pub fn texture_slots(&self) -> impl Iterator<Item = TextureSlot> + '_ {
        [
            self.base_color_texture,
            self.metallic_roughness_texture,
            self.normal_texture,
            self.occlusion_texture,
            self.emissive_texture,
        ]
        .into_iter()
        .flatten()
    }

    /// An unlit material of the given linear color.
    pub fn unlit(base_color: Vec4) -> Self {
        Self {
            base_color,
            shading: ShadingModel::Unlit,
            ..Self::default()
        }
    }

    /// Checks every numeric field: colors and coefficients finite and `>= 0` (colors may
    /// exceed 1: linear HDR), alpha, metalness, roughness and occlusion strength in
    /// `[0, 1]`, the mask cutoff finite and `>= 0`, the normal scale and every texture
    /// slot's transform finite. Both backends check each drawn material every frame and
    /// fail the frame with the first field that is wrong (a
    /// [`LimnerError::InvalidParameter`] named `material.<field>`). A slot's `tex_coord`
    /// beyond the mesh's sets reads set 0 ([`crate::Mesh::uv_set`]): not an error.
    pub fn validate(&self) -> Result<()> {
        fn check(name: &'static str, v: f32, ok: bool, expected: &'static str) -> Result<()> {
            if ok {
                Ok(())
            } else {
                Err(LimnerError::InvalidParameter {
                    name,
                    value: v.to_string(),
                    expected,
                })
            }
        }
        let non_negative =
            |name, v: f32| check(name, v, v.is_finite() && v >= 0.0, "finite and >= 0");
        let unit = |name, v: f32| check(name, v, (0.0..=1.0).contains(&v), "in [0, 1]");
        let finite = |name, v: f32| check(name, v, v.is_finite(), "finite");
        for v in self.base_color.truncate().to_array() {
            non_negative("material.base_color", v)?;
        }
        unit("material.base_color.a", self.base_color.w)?;
        non_negative("material.ambient", self.ambient)?;
        non_negative("material.diffuse", self.diffuse)?;
        non_negative("material.specular", self.specular)?;
        non_negative("material.shininess", self.shininess)?;
        if let AlphaMode::Mask { cutoff } = self.alpha_mode {
            non_negative("material.alpha_mode.cutoff", cutoff)?;
        }
        unit("material.metallic", self.metallic)?;
        unit("material.roughness", self.roughness)?;
        finite("material.normal_scale", self.normal_scale)?;
        unit("material.occlusion_strength", self.occlusion_strength)?;
        for v in self.emissive.to_array() {
            non_negative("material.emissive", v)?;
        }
        for slot in self.texture_slots() {
            let t = slot.transform;
            for v in [t.offset.x, t.offset.y, t.rotation, t.scale.x, t.scale.y] {
                finite("material texture slot transform", v)?;
            }
        }
        Ok(())
    }
}

/// Points an entity at its [`Material`] in `Assets<Material>`. A mesh without one is drawn
/// with `Material::default()`.
#[derive(Component, Debug, Clone, Copy, PartialEq, Eq)]
pub struct MeshMaterial(pub Handle<Material>);
