//! Material upload: each material's factors packed into a [`GpuMaterial`] (a storage buffer
//! entry per material used in the frame) and its five texture slots bound in one bind group.
//! Textures upload once and again only when their asset's version changes (or the app's
//! `TextureFiltering` asks for other levels or anisotropy); a slot without a texture binds a
//! white 1×1 texel and clears its bit in the material's texture mask. A mipmapped texture
//! uploads every level of the CPU's chain (`Texture::mip_levels`), so both backends sample
//! the same level data; samplers follow `limner_engine::Sampler` (both filters, mipmap
//! mode, anisotropy).

use super::GpuContext;
use bevy_ecs::entity::Entity;
use bytemuck::{Pod, Zeroable};
use limner_engine::pipeline::FrameErrors;
use limner_engine::{
    AlphaMode, Assets, ColorSpace, FilterMode, Handle, LimnerError, Material, MipmapMode,
    ShadingModel, SpecularModel, Texture, TextureFiltering, TextureSlot, WrapMode,
};
use std::collections::HashMap;

/// Number of texture slots a material has (base color, metallic-roughness, normal,
/// occlusion, emissive), in the shader's binding order.
pub(super) const SLOTS: usize = 5;

/// `materials[i].flags.z` bit of the base color texture; the other slots follow.
pub(super) const BASE_COLOR_BIT: u32 = 1;

/// One texture slot's coordinate mapping as the shader reads it.
#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable, Default)]
pub(super) struct GpuSlot {
    /// Scale x, y, offset x, y.
    scale_offset: [f32; 4],
    /// cos and sin of the rotation, uv set (0 or 1), unused.
    rotation: [f32; 4],
}

/// A material as the shader reads it.
#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
pub(super) struct GpuMaterial {
    base_color: [f32; 4],
    /// Ambient, diffuse, specular, shininess.
    coeffs: [f32; 4],
    /// Metallic, roughness, normal scale, occlusion strength.
    pbr: [f32; 4],
    /// Emissive rgb; w: alpha cutoff.
    emissive: [f32; 4],
    /// Shading model, specular model, texture mask, alpha mode (the pipeline's constants
    /// repeat all but the mask).
    pub(super) flags: [u32; 4],
    slots: [GpuSlot; SLOTS],
}

/// The shader's `SHADING` constant for a shading model.
pub(super) fn shading_constant(shading: ShadingModel) -> u32 {
    match shading {
        ShadingModel::Flat => 0,
        ShadingModel::Gouraud => 1,
        ShadingModel::Phong => 2,
        ShadingModel::Unlit => 3,
        ShadingModel::MetallicRoughness => 4,
    }
}

/// The shader's `SPECULAR` constant for a specular model.
pub(super) fn specular_constant(specular: SpecularModel) -> u32 {
    match specular {
        SpecularModel::Phong => 0,
        SpecularModel::BlinnPhong => 1,
    }
}

/// The shader's `ALPHA_MODE` constant (0 opaque, 1 mask, 2 blend).
pub(super) fn alpha_constant(alpha: AlphaMode) -> u32 {
    match alpha {
        AlphaMode::Opaque => 0,
        AlphaMode::Mask { .. } => 1,
        AlphaMode::Blend => 2,
    }
}

fn slots(material: &Material) -> [Option<TextureSlot>; SLOTS] {
    [
        material.base_color_texture,
        material.metallic_roughness_texture,
        material.normal_texture,
        material.occlusion_texture,
        material.emissive_texture,
    ]
}

/// Packs `material`; `bound[k]` says whether slot `k` has a texture bound.
pub(super) fn pack(material: &Material, bound: [bool; SLOTS]) -> GpuMaterial {
    let mask = (0..SLOTS)
        .filter(|&k| bound[k])
        .fold(0, |m, k| m | BASE_COLOR_BIT << k);
    let cutoff = match material.alpha_mode {
        AlphaMode::Mask { cutoff } => cutoff,
        _ => 0.0,
    };
    let gpu_slot = |slot: Option<TextureSlot>| {
        slot.map_or_else(GpuSlot::default, |s| {
            let (sin, cos) = s.transform.rotation.sin_cos();
            let t = s.transform;
            GpuSlot {
                scale_offset: [t.scale.x, t.scale.y, t.offset.x, t.offset.y],
                rotation: [cos, sin, if s.tex_coord == 1 { 1.0 } else { 0.0 }, 0.0],
            }
        })
    };
    GpuMaterial {
        base_color: material.base_color.to_array(),
        coeffs: [
            material.ambient,
            material.diffuse,
            material.specular,
            material.shininess,
        ],
        pbr: [
            material.metallic,
            material.roughness,
            material.normal_scale,
            material.occlusion_strength,
        ],
        emissive: material.emissive.extend(cutoff).to_array(),
        flags: [
            shading_constant(material.shading),
            specular_constant(material.specular_model),
            mask,
            alpha_constant(material.alpha_mode),
        ],
        slots: slots(material).map(gpu_slot),
    }
}

/// An uploaded texture and its sampler.
struct GpuTexture {
    version: u32,
    /// Mip levels uploaded and the sampler's anisotropy (what `TextureFiltering` decides).
    levels: u32,
    anisotropy: u8,
    /// Which upload this is (bind groups name it, so a re-upload never reuses a stale one).
    upload: u64,
    view: wgpu::TextureView,
    sampler: wgpu::Sampler,
}

/// The textures bound to a material's slots: handle and upload of each, `None` = white.
type GroupKey = [Option<(Handle<Texture>, u64)>; SLOTS];

/// Uploaded textures and the material bind groups made of them.
pub(super) struct MaterialCache {
    /// Layout of group 1: slot `k` binds its texture at `2k` and its sampler at `2k + 1`.
    pub(super) layout: wgpu::BindGroupLayout,
    textures: HashMap<Handle<Texture>, GpuTexture>,
    white: GpuTexture,
    /// Bind groups by the textures they bind, and whether this frame used them.
    groups: HashMap<GroupKey, (wgpu::BindGroup, bool)>,
    /// Uploads made so far.
    uploads: u64,
}

impl MaterialCache {
    /// The bind group layout and the white default texture.
    pub(super) fn new(ctx: &GpuContext) -> Self {
        let mut entries = Vec::with_capacity(2 * SLOTS);
        for k in 0..SLOTS as u32 {
            entries.push(wgpu::BindGroupLayoutEntry {
                binding: 2 * k,
                visibility: wgpu::ShaderStages::FRAGMENT,
                ty: wgpu::BindingType::Texture {
                    sample_type: wgpu::TextureSampleType::Float { filterable: true },
                    view_dimension: wgpu::TextureViewDimension::D2,
                    multisampled: false,
                },
                count: None,
            });
            entries.push(wgpu::BindGroupLayoutEntry {
                binding: 2 * k + 1,
                visibility: wgpu::ShaderStages::FRAGMENT,
                ty: wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Filtering),
                count: None,
            });
        }
        let layout = ctx
            .device
            .create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
                label: Some("limner material"),
                entries: &entries,
            });
        let white = Texture::from_rgba8(1, 1, &[255; 4], ColorSpace::Linear)
            .expect("a 1×1 texture is valid");
        Self {
            layout,
            textures: HashMap::new(),
            white: upload_texture(ctx, &white, 0, &TextureFiltering::default(), 0),
            groups: HashMap::new(),
            uploads: 0,
        }
    }

    /// Packs `material` and returns it with its bind group, uploading stale textures.
    /// Missing or oversized textures are reported in `errors` and their slot left empty.
    pub(super) fn prepare(
        &mut self,
        ctx: &GpuContext,
        material: &Material,
        textures: &Assets<Texture>,
        filtering: &TextureFiltering,
        entity: Entity,
        errors: &mut FrameErrors,
    ) -> (GpuMaterial, wgpu::BindGroup) {
        let key: GroupKey = slots(material)
            .map(|slot| self.texture(ctx, slot?, textures, filtering, entity, errors));
        let packed = pack(material, key.map(|k| k.is_some()));
        let group = match self.groups.get_mut(&key) {
            Some((group, used)) => {
                *used = true;
                group.clone()
            }
            None => {
                let group = self.bind_group(ctx, &key);
                self.groups.insert(key, (group.clone(), true));
                group
            }
        };
        (packed, group)
    }

    /// Drops the bind groups no material used since the last call (their textures changed
    /// or their materials went away).
    pub(super) fn end_frame(&mut self, textures: &Assets<Texture>) {
        self.groups.retain(|_, (_, used)| std::mem::take(used));
        // Textures removed from the store leave the device (a long run that adds and
        // removes textures keeps only the live ones).
        self.textures.retain(|h, _| textures.contains(*h));
    }

    /// Textures and bind groups held on the device.
    pub(super) fn resident(&self) -> (usize, usize) {
        (self.textures.len(), self.groups.len())
    }

    /// Uploads the slot's texture if stale; its handle and upload, or `None` on an error.
    fn texture(
        &mut self,
        ctx: &GpuContext,
        slot: TextureSlot,
        textures: &Assets<Texture>,
        filtering: &TextureFiltering,
        entity: Entity,
        errors: &mut FrameErrors,
    ) -> Option<(Handle<Texture>, u64)> {
        let h = slot.texture;
        let t = textures
            .require(h, "texture", entity)
            .map_err(|e| errors.push(e))
            .ok()?;
        let max_side = ctx.device.limits().max_texture_dimension_2d;
        if t.width() > max_side || t.height() > max_side {
            errors.push(LimnerError::GpuUnsupportedTexture {
                adapter: ctx.adapter_name(),
                message: format!(
                    "texture {} is {}x{}, the device allows {max_side} per side",
                    h.index(),
                    t.width(),
                    t.height()
                ),
            });
            return None;
        }
        let version = textures.version(h).unwrap_or(0);
        let levels = upload_levels(t, filtering);
        let anisotropy = t.sampler.anisotropy(filtering);
        let stale = |g: &GpuTexture| {
            g.version != version || g.levels != levels || g.anisotropy != anisotropy
        };
        if self.textures.get(&h).is_none_or(stale) {
            self.uploads += 1;
            let uploaded = upload_texture(ctx, t, version, filtering, self.uploads);
            self.textures.insert(h, uploaded);
        }
        self.textures.get(&h).map(|g| (h, g.upload))
    }

    fn bind_group(&self, ctx: &GpuContext, key: &GroupKey) -> wgpu::BindGroup {
        let bound: Vec<&GpuTexture> = key
            .iter()
            .map(|k| {
                k.and_then(|(h, _)| self.textures.get(&h))
                    .unwrap_or(&self.white)
            })
            .collect();
        let entries: Vec<wgpu::BindGroupEntry> = bound
            .iter()
            .enumerate()
            .flat_map(|(k, t)| {
                [
                    wgpu::BindGroupEntry {
                        binding: 2 * k as u32,
                        resource: wgpu::BindingResource::TextureView(&t.view),
                    },
                    wgpu::BindGroupEntry {
                        binding: 2 * k as u32 + 1,
                        resource: wgpu::BindingResource::Sampler(&t.sampler),
                    },
                ]
            })
            .collect();
        ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("limner material"),
            layout: &self.layout,
            entries: &entries,
        })
    }
}

fn address_mode(mode: WrapMode) -> wgpu::AddressMode {
    match mode {
        WrapMode::Repeat => wgpu::AddressMode::Repeat,
        WrapMode::ClampToEdge => wgpu::AddressMode::ClampToEdge,
        WrapMode::MirroredRepeat => wgpu::AddressMode::MirrorRepeat,
    }
}

/// How many levels of `texture` are uploaded: its whole chain where its sampler reads mip
/// levels under `filtering`, else the base only.
fn upload_levels(texture: &Texture, filtering: &TextureFiltering) -> u32 {
    if texture.sampler.uses_mipmaps(filtering) {
        texture.level_count()
    } else {
        1
    }
}

fn filter_mode(filter: FilterMode) -> wgpu::FilterMode {
    match filter {
        FilterMode::Nearest => wgpu::FilterMode::Nearest,
        FilterMode::Linear => wgpu::FilterMode::Linear,
    }
}

/// Uploads one texture (sRGB or linear format as its color space says; the levels
/// [`upload_levels`] says, from the CPU's chain) with a sampler as its `Sampler` says.
fn upload_texture(
    ctx: &GpuContext,
    texture: &Texture,
    version: u32,
    filtering: &TextureFiltering,
    upload: u64,
) -> GpuTexture {
    use wgpu::util::DeviceExt;
    let format = match texture.color_space {
        ColorSpace::Srgb => wgpu::TextureFormat::Rgba8UnormSrgb,
        ColorSpace::Linear => wgpu::TextureFormat::Rgba8Unorm,
    };
    let size = wgpu::Extent3d {
        width: texture.width(),
        height: texture.height(),
        depth_or_array_layers: 1,
    };
    let levels = upload_levels(texture, filtering);
    let mut data: Vec<u8> = bytemuck::cast_slice(texture.texels()).to_vec();
    if levels > 1 {
        // wgpu's level sizes are the chain's (each side halved, rounded down, at least 1).
        for level in texture.mip_levels() {
            data.extend_from_slice(bytemuck::cast_slice(level.texels()));
        }
    }
    let gpu = ctx.device.create_texture_with_data(
        &ctx.queue,
        &wgpu::TextureDescriptor {
            label: Some("limner texture"),
            size,
            mip_level_count: levels,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format,
            usage: wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST,
            view_formats: &[],
        },
        wgpu::util::TextureDataOrder::LayerMajor,
        &data,
    );
    let s = texture.sampler;
    let anisotropy = s.anisotropy(filtering);
    let sampler = ctx.device.create_sampler(&wgpu::SamplerDescriptor {
        label: Some("limner sampler"),
        address_mode_u: address_mode(s.wrap_u),
        address_mode_v: address_mode(s.wrap_v),
        mag_filter: filter_mode(s.filter),
        min_filter: filter_mode(s.min()),
        mipmap_filter: match s.mipmap {
            MipmapMode::Linear => wgpu::MipmapFilterMode::Linear,
            MipmapMode::Nearest | MipmapMode::None => wgpu::MipmapFilterMode::Nearest,
        },
        // No mipmaps: λ clamped to 0.25 still minifies (λ > 0) but rounds to level 0, the
        // usual way to get GL's plain NEAREST/LINEAR minification on Vulkan.
        lod_max_clamp: if s.mipmap == MipmapMode::None {
            0.25
        } else {
            32.0
        },
        anisotropy_clamp: u16::from(anisotropy),
        ..Default::default()
    });
    GpuTexture {
        version,
        levels,
        anisotropy,
        upload,
        view: gpu.create_view(&Default::default()),
        sampler,
    }
}
