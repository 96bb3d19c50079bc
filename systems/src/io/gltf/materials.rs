//! glTF materials, textures and samplers to limner's: metallic-roughness factors and the
//! five texture slots (with `texCoord` and `KHR_texture_transform`), alpha mode and cutoff,
//! double-sidedness and `KHR_materials_unlit`.

use super::{DecodedImage, scene_error};
use glam::{Vec2, Vec3, Vec4};
use gltf::texture::{MagFilter, MinFilter, WrappingMode};
use limner_engine::{
    AlphaMode, App, ColorSpace, FilterMode, Handle, Material, MipmapMode, Result, Sampler,
    ShadingModel, Texture, TextureSlot, UvTransform, WrapMode,
};
use std::collections::HashMap;
use std::path::Path;

/// Textures made so far from one file's images, one per (image, sampler, color space).
pub(crate) struct TextureCache<'a> {
    path: &'a Path,
    images: &'a [DecodedImage],
    made: HashMap<(usize, Option<usize>, bool), Handle<Texture>>,
}

fn wrap(mode: WrappingMode) -> WrapMode {
    match mode {
        WrappingMode::ClampToEdge => WrapMode::ClampToEdge,
        WrappingMode::MirroredRepeat => WrapMode::MirroredRepeat,
        WrappingMode::Repeat => WrapMode::Repeat,
    }
}

/// The sampler limner uses for a glTF sampler: wrap per axis, the magnification filter and
/// all six minification filters (texel filter and mipmap mode). Filters the file leaves
/// out are linear with trilinear mipmaps (glTF lets viewers choose).
pub(crate) fn sampler(s: &gltf::texture::Sampler) -> Sampler {
    let (min, mipmap) = match s.min_filter() {
        Some(MinFilter::Nearest) => (FilterMode::Nearest, MipmapMode::None),
        Some(MinFilter::Linear) => (FilterMode::Linear, MipmapMode::None),
        Some(MinFilter::NearestMipmapNearest) => (FilterMode::Nearest, MipmapMode::Nearest),
        Some(MinFilter::LinearMipmapNearest) => (FilterMode::Linear, MipmapMode::Nearest),
        Some(MinFilter::NearestMipmapLinear) => (FilterMode::Nearest, MipmapMode::Linear),
        Some(MinFilter::LinearMipmapLinear) | None => (FilterMode::Linear, MipmapMode::Linear),
    };
    Sampler {
        wrap_u: wrap(s.wrap_s()),
        wrap_v: wrap(s.wrap_t()),
        filter: match s.mag_filter() {
            Some(MagFilter::Nearest) => FilterMode::Nearest,
            _ => FilterMode::Linear,
        },
        min_filter: Some(min),
        mipmap,
        ..Sampler::default()
    }
}

impl<'a> TextureCache<'a> {
    pub(crate) fn new(path: &'a Path, images: &'a [DecodedImage]) -> Self {
        Self {
            path,
            images,
            made: HashMap::new(),
        }
    }

    fn texture(
        &mut self,
        app: &mut App,
        texture: &gltf::Texture,
        color_space: ColorSpace,
    ) -> Result<Handle<Texture>> {
        let image = texture.source().index();
        let key = (
            image,
            texture.sampler().index(),
            color_space == ColorSpace::Srgb,
        );
        if let Some(&h) = self.made.get(&key) {
            return Ok(h);
        }
        let (path, decoded) = (self.path, &self.images[image]);
        let made = Texture::from_rgba8(decoded.width, decoded.height, &decoded.rgba, color_space)
            .map_err(|e| scene_error(path, format!("images[{image}]"), e.to_string()))?
            .with_sampler(sampler(&texture.sampler()));
        let handle = app.add_texture(made);
        self.made.insert(key, handle);
        Ok(handle)
    }

    /// A material slot from a texture reference: its uv set and transform.
    fn slot(
        &mut self,
        app: &mut App,
        texture: gltf::Texture,
        tex_coord: u32,
        transform: Option<gltf::texture::TextureTransform>,
        color_space: ColorSpace,
    ) -> Result<TextureSlot> {
        let handle = self.texture(app, &texture, color_space)?;
        let (tex_coord, transform) = match transform {
            Some(t) => (
                t.tex_coord().unwrap_or(tex_coord),
                UvTransform {
                    offset: Vec2::from(t.offset()),
                    rotation: t.rotation(),
                    scale: Vec2::from(t.scale()),
                },
            ),
            None => (tex_coord, UvTransform::default()),
        };
        Ok(TextureSlot {
            texture: handle,
            tex_coord,
            transform,
        })
    }
}

/// glTF's default material (§3.9.6: white, fully metallic, fully rough), for primitives
/// without one.
pub(crate) fn default_material() -> Material {
    Material {
        double_sided: false,
        ..Material::metallic_roughness(Vec4::ONE, 1.0, 1.0)
    }
}

/// Converts one glTF material, creating its textures in `app`.
pub(crate) fn material(
    app: &mut App,
    cache: &mut TextureCache,
    m: &gltf::Material,
) -> Result<Material> {
    let pbr = m.pbr_metallic_roughness();
    let mut out = Material::metallic_roughness(
        Vec4::from(pbr.base_color_factor()),
        pbr.metallic_factor(),
        pbr.roughness_factor(),
    );
    if m.unlit() {
        out.shading = ShadingModel::Unlit;
    }
    out.double_sided = m.double_sided();
    out.alpha_mode = match m.alpha_mode() {
        gltf::material::AlphaMode::Opaque => AlphaMode::Opaque,
        gltf::material::AlphaMode::Mask => AlphaMode::Mask {
            cutoff: m.alpha_cutoff().unwrap_or(0.5),
        },
        gltf::material::AlphaMode::Blend => AlphaMode::Blend,
    };
    out.emissive = Vec3::from(m.emissive_factor());
    let (srgb, linear) = (ColorSpace::Srgb, ColorSpace::Linear);
    if let Some(info) = pbr.base_color_texture() {
        let t = info.texture_transform();
        out.base_color_texture =
            Some(cache.slot(app, info.texture(), info.tex_coord(), t, srgb)?);
    }
    if let Some(info) = pbr.metallic_roughness_texture() {
        let t = info.texture_transform();
        out.metallic_roughness_texture =
            Some(cache.slot(app, info.texture(), info.tex_coord(), t, linear)?);
    }
    if let Some(info) = m.emissive_texture() {
        let t = info.texture_transform();
        out.emissive_texture = Some(cache.slot(app, info.texture(), info.tex_coord(), t, srgb)?);
    }
    if let Some(normal) = m.normal_texture() {
        out.normal_scale = normal.scale();
        out.normal_texture =
            Some(cache.slot(app, normal.texture(), normal.tex_coord(), None, linear)?);
    }
    if let Some(occlusion) = m.occlusion_texture() {
        out.occlusion_strength = occlusion.strength();
        out.occlusion_texture = Some(cache.slot(
            app,
            occlusion.texture(),
            occlusion.tex_coord(),
            None,
            linear,
        )?);
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn all_six_minification_filters_and_both_magnification_filters_map() {
        let json = r#"{"asset":{"version":"2.0"},"samplers":[
            {"minFilter":9728,"magFilter":9728},
            {"minFilter":9729,"magFilter":9729},
            {"minFilter":9984},
            {"minFilter":9985},
            {"minFilter":9986},
            {"minFilter":9987},
            {}
        ]}"#;
        let gltf = gltf::Gltf::from_slice(json.as_bytes()).unwrap();
        let got: Vec<_> = gltf
            .samplers()
            .map(|s| {
                let s = sampler(&s);
                (s.filter, s.min(), s.mipmap)
            })
            .collect();
        use FilterMode::{Linear, Nearest};
        assert_eq!(
            got,
            [
                (Nearest, Nearest, MipmapMode::None),
                (Linear, Linear, MipmapMode::None),
                (Linear, Nearest, MipmapMode::Nearest),
                (Linear, Linear, MipmapMode::Nearest),
                (Linear, Nearest, MipmapMode::Linear),
                (Linear, Linear, MipmapMode::Linear),
                (Linear, Linear, MipmapMode::Linear),
            ]
        );
    }
}
