//! The wgpu backend: the same World rendered on a GPU, or on Mesa's lavapipe where there is
//! none. Modeling, Transform and Visibility run as on the CPU; then
//! - Projection: `extract` copies what the frame needs into wgpu buffers. Meshes
//!   (`meshes.rs`) and textures (`materials.rs`) upload once and again only when their asset's
//!   version changes; per-frame data (camera, lights, instances, materials) goes to uniform
//!   and storage buffers; opaque and alpha-masked draws of the same mesh, material and
//!   pipeline (`pipelines.rs`) become one instanced draw call; alpha-blended draws follow,
//!   back to front (`blend_order.rs`);
//! - Rasterization: `draw` records and submits the render pass (vertex and fragment
//!   shaders in `shader.wgsl` do projection, rasterization, shading and texturing) and the
//!   copies of color and depth into readback buffers;
//! - Output: `read_back` maps them into the same [`Frame`] the CPU path fills.

mod antialiasing;
pub mod context;
mod depth_bits;
mod environment;
mod full_screen;
mod materials;
mod meshes;
mod pipelines;
mod shadows;
mod tonemap;

use crate::add_scene_stages;
use crate::blend_order;
use bevy_ecs::prelude::*;
use bytemuck::{Pod, Zeroable};
pub use context::GpuContext;
use glam::{Mat4, Vec3};
use limner_engine::camera::Viewport;
use limner_engine::pipeline::{
    ActiveView, DeviceShadowStats, DeviceShadowView, Draw, FrameErrors, RenderStats, ShadowViews,
    View, VisibleSet, normal_matrix,
};
use limner_engine::{
    AmbientLight, Assets, Fog, FogFalloff, Frame, GlobalTransform, Handle, Light, LightKind,
    LimnerError, Material, Mesh, OutputEncoding, Plugin, RenderTarget, ShadingModel, Stage,
    Texture, ToneMapping, Topology,
};
use materials::{BASE_COLOR_BIT, GpuMaterial, MaterialCache};
use meshes::{MeshCache, MeshKey};
use pipelines::{PipelineInputs, PipelineKey};
use std::collections::HashMap;

/// The GPU pipeline as a plugin; [`GpuPipeline::new`] opens the device (and fails with a
/// typed error when there is no adapter).
pub struct GpuPipeline {
    context: GpuContext,
}

impl GpuPipeline {
    /// Opens a GPU among the backends `LIMNER_BACKENDS` names (default Vulkan and GL).
    pub fn new() -> limner_engine::Result<Self> {
        Ok(Self {
            context: GpuContext::new()?,
        })
    }

    /// Uses an already opened GPU.
    pub fn with_context(context: GpuContext) -> Self {
        Self { context }
    }

    /// The device in use.
    pub fn context(&self) -> &GpuContext {
        &self.context
    }
}

impl Plugin for GpuPipeline {
    fn build(&self, app: &mut limner_engine::App) {
        let state = GpuState::new(&self.context);
        app.world_mut().insert_resource(self.context.clone());
        app.world_mut().insert_resource(state);
        add_scene_stages(app);
        app.add_builtin_systems(Stage::Projection, extract)
            .add_builtin_systems(Stage::Rasterization, draw)
            .add_builtin_systems(Stage::Output, read_back);
    }
}

#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
struct FrameUniform {
    view_proj: [[f32; 4]; 4],
    eye: [f32; 4],
    forward: [f32; 4],
    ambient: [f32; 4],
    /// The viewport's width and height in pixels (wide lines are expanded in pixels).
    viewport: [f32; 4],
    /// Falloff (0 none, 1 linear, 2 exponential, 3 exponential squared), start or
    /// density, end, unused ([`Fog`]).
    fog: [f32; 4],
    /// The fog color, unused.
    fog_color: [f32; 4],
}

#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
struct GpuLight {
    position: [f32; 4],
    direction: [f32; 4],
    radiance: [f32; 4],
    cone: [f32; 4],
    /// First shadow view (−1: no shadow), kind (0 cascades, 1 spot, 2 cube), depth bias,
    /// normal bias.
    shadow: [f32; 4],
    /// PCF radius, view count, unused, unused.
    shadow_params: [f32; 4],
    /// Cascade split depths.
    splits: [f32; 4],
}

#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
struct GpuInstance {
    model: [[f32; 4]; 4],
    normal: [[f32; 4]; 4],
    /// Material index, 1 when the mesh has tangents, unused, unused.
    material: [u32; 4],
}

struct Targets {
    width: u32,
    height: u32,
    color: wgpu::Texture,
    color_view: wgpu::TextureView,
    depth: wgpu::Texture,
    depth_view: wgpu::TextureView,
    color_readback: wgpu::Buffer,
    depth_readback: wgpu::Buffer,
    padded_row: u32,
    /// The linear target the frame draws into while tone mapping (made on first use).
    hdr: Option<tonemap::HdrTarget>,
    /// Samples per pixel and supersampling they were made for.
    samples: u32,
    scale: u32,
    /// The multisampled and supersampled attachments (none without anti-aliasing).
    aa: Option<antialiasing::AaTargets>,
    /// The depth's bits, copied instead of the depth where the device cannot copy depth.
    depth_bits: Option<depth_bits::DepthBitsTarget>,
}

/// A batch of instances of one mesh with one material and pipeline.
struct Batch {
    mesh: MeshKey,
    material: usize,
    pipeline: PipelineKey,
    first_instance: u32,
    count: u32,
}

/// One visible draw, ready to be sorted into batches.
struct Keyed {
    mesh: MeshKey,
    material: usize,
    pipeline: PipelineKey,
    world: Mat4,
    normal: Mat4,
    has_tangents: bool,
    /// World-space center of the bounding sphere (orders blended draws).
    center: Vec3,
}

/// A growable storage buffer.
struct Storage {
    buffer: wgpu::Buffer,
    capacity: u64,
    label: &'static str,
}

impl Storage {
    fn new(device: &wgpu::Device, label: &'static str) -> Self {
        let capacity = 256;
        let buffer = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some(label),
            size: capacity,
            usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        Self {
            buffer,
            capacity,
            label,
        }
    }

    /// Writes `bytes`, growing the buffer if needed; returns whether it was reallocated.
    fn write(&mut self, ctx: &GpuContext, bytes: &[u8]) -> bool {
        let needed = (bytes.len() as u64).max(16).next_multiple_of(16);
        let grown = needed > self.capacity;
        if grown {
            self.capacity = needed.next_power_of_two();
            self.buffer = ctx.device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(self.label),
                size: self.capacity,
                usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            });
        }
        if !bytes.is_empty() {
            ctx.queue.write_buffer(&self.buffer, 0, bytes);
        }
        grown
    }
}

/// Lights the GPU shader takes per frame (a uniform array: lavapipe reads uniforms with a
/// uniform index far faster than storage buffers). More are reported as an error.
pub(crate) const MAX_LIGHTS: usize = 64;

const DEPTH_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;

/// What the GPU backend holds on the device ([`GpuState::resident`]): in a long run these
/// stay bounded by the scene, whatever assets come and go.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct GpuResidency {
    /// Uploaded meshes (one per mesh asset and flat/smooth variant drawn).
    pub meshes: usize,
    /// Uploaded textures.
    pub textures: usize,
    /// Material bind groups kept (those the last frame used).
    pub bind_groups: usize,
    /// Bytes of the growable per-frame storage buffers (instances, materials).
    pub storage_bytes: u64,
}

/// Everything the GPU backend keeps between frames.
#[derive(Resource)]
pub struct GpuState {
    shader: wgpu::ShaderModule,
    frame_layout: wgpu::BindGroupLayout,
    pipeline_layout: wgpu::PipelineLayout,
    pipelines: HashMap<PipelineKey, wgpu::RenderPipeline>,
    meshes: MeshCache,
    material_cache: MaterialCache,
    frame_uniform: wgpu::Buffer,
    lights: wgpu::Buffer,
    instances: Storage,
    materials: Storage,
    frame_group: Option<wgpu::BindGroup>,
    /// This frame's materials' bind groups, by material index.
    material_groups: Vec<wgpu::BindGroup>,
    /// Opaque and masked batches, then blended ones back to front.
    batches: Vec<Batch>,
    targets: Option<Targets>,
    /// Targets of other sizes kept for the other views of the frame (cameras rendering
    /// into textures), so that no view remakes its targets every frame.
    spare_targets: Vec<Targets>,
    viewport: Option<Viewport>,
    clear: wgpu::Color,
    /// Whether the last `draw` submitted work that `read_back` must map.
    pending: bool,
    /// The color target's format: sRGB (encoded by the hardware on write) or linear UNORM,
    /// as `OutputEncoding` says.
    color_format: wgpu::TextureFormat,
    /// The frame's shadow views (a uniform array, [`shadows::MAX_SHADOW_VIEWS`]).
    shadow_views: wgpu::Buffer,
    /// Their sizes in texels, in order (what `draw` renders).
    shadow_sizes: Vec<u32>,
    /// The depth array they render into.
    shadow_targets: Option<shadows::ShadowTargets>,
    shadow_sampler: wgpu::Sampler,
    shadow_layout: wgpu::BindGroupLayout,
    shadow_pipeline: wgpu::RenderPipeline,
    /// The shadow passes' bind group (instances and shadow views).
    shadow_group: Option<wgpu::BindGroup>,
    /// The casters' draws, view by view.
    shadow_draws: Vec<shadows::ShadowDraw>,
    /// The shadow passes' occlusion and timestamp queries (taken while `draw` records).
    shadow_queries: Option<shadows::ShadowQueries>,
    /// Per shadow view: its triangles and preparing time (`extract`), then its texels and
    /// pass time (`read_back`, from the queries), handed to [`DeviceShadowStats`].
    shadow_measures: Vec<DeviceShadowView>,
    /// Output's tone mapping pass.
    tone: tonemap::TonePass,
    /// The format the draw pipelines write: `color_format`, or [`tonemap::HDR_FORMAT`]
    /// while tone mapping.
    draw_format: wgpu::TextureFormat,
    /// The image-based light's tables and uniform, and the background pipeline.
    environment: environment::EnvironmentBuffers,
    /// Whether this frame draws the environment as the background.
    background: bool,
    /// Samples per pixel (1 or 4) and supersampling of the frame's passes.
    samples: u32,
    supersampling: u32,
    /// The anti-aliasing resolve passes (made on first use).
    resolve: Option<antialiasing::Resolve>,
    /// The depth-bits pass, on a device that cannot copy depth into buffers (made on first
    /// use).
    depth_bits: Option<depth_bits::DepthBits>,
}

/// A depth attachment cleared to 1.0 (the far plane) and stored.
fn cleared_depth(view: &wgpu::TextureView) -> wgpu::RenderPassDepthStencilAttachment<'_> {
    wgpu::RenderPassDepthStencilAttachment {
        view,
        depth_ops: Some(wgpu::Operations {
            load: wgpu::LoadOp::Clear(1.0),
            store: wgpu::StoreOp::Store,
        }),
        stencil_ops: None,
    }
}

fn buffer_entry(binding: u32, ty: wgpu::BufferBindingType) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility: wgpu::ShaderStages::VERTEX_FRAGMENT,
        ty: wgpu::BindingType::Buffer {
            ty,
            has_dynamic_offset: false,
            min_binding_size: None,
        },
        count: None,
    }
}

impl GpuState {
    /// What is held on the device now.
    pub fn resident(&self) -> GpuResidency {
        let (textures, bind_groups) = self.material_cache.resident();
        GpuResidency {
            meshes: self.meshes.len(),
            textures,
            bind_groups,
            storage_bytes: self.instances.capacity + self.materials.capacity,
        }
    }

    fn new(ctx: &GpuContext) -> Self {
        let device = &ctx.device;
        let shader = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("limner shader"),
            source: wgpu::ShaderSource::Wgsl(include_str!("shader.wgsl").into()),
        });
        let storage = wgpu::BufferBindingType::Storage { read_only: true };
        let frame_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("limner frame"),
            entries: &[
                buffer_entry(0, wgpu::BufferBindingType::Uniform),
                buffer_entry(1, wgpu::BufferBindingType::Uniform),
                buffer_entry(2, storage),
                buffer_entry(3, storage),
                buffer_entry(4, wgpu::BufferBindingType::Uniform),
                wgpu::BindGroupLayoutEntry {
                    binding: 5,
                    visibility: wgpu::ShaderStages::VERTEX_FRAGMENT,
                    ty: wgpu::BindingType::Texture {
                        sample_type: wgpu::TextureSampleType::Depth,
                        view_dimension: wgpu::TextureViewDimension::D2Array,
                        multisampled: false,
                    },
                    count: None,
                },
                wgpu::BindGroupLayoutEntry {
                    binding: 6,
                    visibility: wgpu::ShaderStages::VERTEX_FRAGMENT,
                    ty: wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Comparison),
                    count: None,
                },
                buffer_entry(7, storage),
                buffer_entry(8, wgpu::BufferBindingType::Uniform),
            ],
        });
        let shadow_layout = shadows::pass_layout(ctx);
        let shadow_pipeline = shadows::pipeline(ctx, &shader, &shadow_layout);
        let material_cache = MaterialCache::new(ctx);
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("limner"),
            bind_group_layouts: &[Some(&frame_layout), Some(&material_cache.layout)],
            immediate_size: 0,
        });
        let frame_uniform = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("limner frame uniform"),
            size: std::mem::size_of::<FrameUniform>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let environment = environment::EnvironmentBuffers::new(ctx, &frame_layout);
        Self {
            environment,
            background: false,
            shader,
            frame_layout,
            pipeline_layout,
            pipelines: HashMap::new(),
            meshes: MeshCache::default(),
            material_cache,
            frame_uniform,
            lights: device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("limner lights"),
                size: (MAX_LIGHTS * std::mem::size_of::<GpuLight>()) as u64,
                usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            }),
            instances: Storage::new(device, "limner instances"),
            materials: Storage::new(device, "limner materials"),
            frame_group: None,
            material_groups: Vec::new(),
            batches: Vec::new(),
            targets: None,
            spare_targets: Vec::new(),
            viewport: None,
            clear: wgpu::Color::BLACK,
            pending: false,
            color_format: wgpu::TextureFormat::Rgba8UnormSrgb,
            shadow_views: device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("limner shadow views"),
                size: (shadows::MAX_SHADOW_VIEWS * std::mem::size_of::<shadows::GpuShadowView>())
                    as u64,
                usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            }),
            shadow_sizes: Vec::new(),
            shadow_targets: None,
            shadow_sampler: shadows::comparison_sampler(ctx),
            shadow_layout,
            shadow_pipeline,
            shadow_group: None,
            shadow_draws: Vec::new(),
            shadow_queries: Some(shadows::ShadowQueries::new(ctx)),
            shadow_measures: Vec::new(),
            tone: tonemap::TonePass::new(ctx),
            draw_format: wgpu::TextureFormat::Rgba8UnormSrgb,
            samples: 1,
            supersampling: 1,
            resolve: None,
            depth_bits: None,
        }
    }

    /// Builds the pipeline for `key` unless it is cached.
    fn pipeline(&mut self, ctx: &GpuContext, key: PipelineKey) {
        if !self.pipelines.contains_key(&key) {
            let inputs = PipelineInputs {
                device: &ctx.device,
                shader: &self.shader,
                layout: &self.pipeline_layout,
                color_format: self.draw_format,
                samples: self.samples,
            };
            self.pipelines.insert(key, pipelines::create(&inputs, key));
        }
    }

    fn ensure_targets(&mut self, ctx: &GpuContext, width: u32, height: u32) {
        let (samples, scale) = (self.samples, self.supersampling);
        let fits = |t: &Targets| {
            t.width == width && t.height == height && t.samples == samples && t.scale == scale
        };
        if self.targets.as_ref().is_some_and(fits) {
            return;
        }
        if let Some(old) = self.targets.take() {
            self.spare_targets.push(old);
        }
        if let Some(i) = self.spare_targets.iter().position(fits) {
            self.targets = Some(self.spare_targets.swap_remove(i));
            return;
        }
        // A few sizes at most are in use at once: one per view.
        if self.spare_targets.len() > 4 {
            self.spare_targets.remove(0);
        }
        let texture = |format, label| {
            ctx.render_target(
                label,
                format,
                (width, height),
                1,
                wgpu::TextureUsages::COPY_SRC,
            )
        };
        let color = texture(self.color_format, "limner color");
        // Bound too by the depth-bits pass where the device cannot copy depth.
        let depth = ctx.render_target(
            "limner depth",
            DEPTH_FORMAT,
            (width, height),
            1,
            wgpu::TextureUsages::COPY_SRC | wgpu::TextureUsages::TEXTURE_BINDING,
        );
        let depth_view = depth.create_view(&Default::default());
        let depth_bits = (!ctx.copies_depth).then(|| {
            self.depth_bits
                .get_or_insert_with(|| depth_bits::DepthBits::new(ctx))
                .target(ctx, (width, height), &depth_view)
        });
        // Rows of a texture-to-buffer copy are padded to 256 bytes.
        let padded_row = (width * 4).next_multiple_of(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT);
        let readback = |label| {
            ctx.device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(label),
                size: u64::from(padded_row) * u64::from(height),
                usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            })
        };
        self.targets = Some(Targets {
            width,
            height,
            color_view: color.create_view(&Default::default()),
            depth_view,
            depth_bits,
            color,
            depth,
            color_readback: readback("limner color readback"),
            depth_readback: readback("limner depth readback"),
            padded_row,
            hdr: None,
            samples,
            scale,
            aa: (samples > 1 || scale > 1).then(|| {
                let format = self.draw_format;
                self.resolve
                    .get_or_insert_with(|| antialiasing::Resolve::new(ctx))
                    .targets(ctx, format, (width, height), samples, scale)
            }),
        });
    }
}

/// The valid lights in entity order (like the CPU pipeline); invalid ones become errors.
fn prepare_lights(
    lights: &Query<(Entity, &Light, &GlobalTransform)>,
    shadow_views: &ShadowViews,
    errors: &mut FrameErrors,
) -> Vec<GpuLight> {
    let mut sorted: Vec<_> = lights.iter().collect();
    sorted.sort_by_key(|(e, _, _)| *e);
    let mut out = Vec::new();
    for (entity, light, global) in sorted {
        if let Err(e) = light.validate() {
            errors.push(e);
            continue;
        }
        if !global.is_finite() {
            errors.push(LimnerError::NonFiniteTransform {
                entity: format!("{entity}"),
            });
            continue;
        }
        let (kind, range, cos_inner, cos_outer) = match light.kind {
            LightKind::Directional => (0.0, 0.0, 0.0, 0.0),
            LightKind::Point { range } => (1.0, range, 0.0, 0.0),
            LightKind::Spot {
                range,
                inner_angle,
                outer_angle,
            } => (2.0, range, inner_angle.cos(), outer_angle.cos()),
        };
        let forward = global.forward();
        let to_light = if kind == 0.0 { -forward } else { Vec3::ZERO };
        let shadow = shadow_views
            .of(entity)
            .map(|i| &shadow_views.lights[i as usize]);
        let [shadow, shadow_params, splits] = shadows::light_params(shadow);
        out.push(GpuLight {
            position: global.translation().extend(kind).to_array(),
            direction: to_light.extend(range).to_array(),
            radiance: (light.color * light.intensity).extend(cos_inner).to_array(),
            cone: [cos_outer, forward.x, forward.y, forward.z],
            shadow,
            shadow_params,
            splits,
        });
    }
    out
}

fn mat(m: Mat4) -> [[f32; 4]; 4] {
    m.to_cols_array_2d()
}

/// This frame's materials: packed for the storage buffer, by material handle.
#[derive(Default)]
struct FrameMaterials {
    index: HashMap<Option<Handle<Material>>, usize>,
    packed: Vec<GpuMaterial>,
}

/// The asset stores `extract` uploads from.
type SceneAssets<'w> = (
    Res<'w, Assets<Mesh>>,
    Res<'w, Assets<Material>>,
    Res<'w, Assets<Texture>>,
);

/// Stage Projection (GPU): uploads changed meshes and textures, writes the frame's uniform
/// and storage buffers and groups the draws into instanced batches.
#[allow(clippy::too_many_arguments)]
pub(crate) fn extract(
    ctx: Res<GpuContext>,
    mut state: ResMut<GpuState>,
    target: Res<RenderTarget>,
    encoding: Res<OutputEncoding>,
    view: Res<ActiveView>,
    visible: Res<VisibleSet>,
    (meshes, materials, textures): SceneAssets,
    filtering: Res<limner_engine::TextureFiltering>,
    ambient: Res<AmbientLight>,
    lights: Query<(Entity, &Light, &GlobalTransform)>,
    shadow_views: Res<ShadowViews>,
    (fog, tone_mapping, aa): (
        Option<Res<Fog>>,
        Option<Res<ToneMapping>>,
        Res<limner_engine::Antialiasing>,
    ),
    mut stats: ResMut<RenderStats>,
    mut errors: ResMut<FrameErrors>,
    mut environment: crate::lighting::ibl::EnvironmentInputs,
) {
    let state = &mut *state;
    if aa.samples() > 1 && !ctx.renders_bindable_multisampled() {
        errors.push(LimnerError::Gpu {
            adapter: ctx.adapter_name(),
            message: "4x multisampling resolves a multisampled depth that is also bound, which \
                      wgpu's OpenGL backend does not render to (gfx-rs/wgpu#6084): use Vulkan, \
                      or supersampling"
                .into(),
        });
    }
    if (aa.samples(), aa.supersampling()) != (state.samples, state.supersampling) {
        (state.samples, state.supersampling) = (aa.samples(), aa.supersampling());
        state.pipelines.clear();
    }
    let format = match *encoding {
        OutputEncoding::Srgb => wgpu::TextureFormat::Rgba8UnormSrgb,
        OutputEncoding::Linear => wgpu::TextureFormat::Rgba8Unorm,
    };
    if format != state.color_format {
        state.color_format = format;
        state.pipelines.clear();
        state.targets = None;
        state.spare_targets.clear();
    }
    state.tone.prepare(&ctx, tone_mapping.map(|t| *t), format);
    let draw_format = if state.tone.active {
        tonemap::HDR_FORMAT
    } else {
        format
    };
    if draw_format != state.draw_format {
        state.draw_format = draw_format;
        state.pipelines.clear();
        // Anti-aliasing attachments are made in the draw format.
        state.targets = None;
        state.spare_targets.clear();
    }
    state.ensure_targets(&ctx, target.width(), target.height());
    if state.tone.active
        && let Some(targets) = state.targets.as_mut()
        && targets.hdr.is_none()
    {
        targets.hdr = Some(state.tone.target(&ctx, targets.width, targets.height));
    }
    state.batches.clear();
    state.material_groups.clear();
    let Some(view) = view.0 else {
        state.viewport = None;
        return;
    };
    state.viewport = Some(view.viewport);
    let c = view.clear_color;
    state.clear = wgpu::Color {
        r: f64::from(c.x),
        g: f64::from(c.y),
        b: f64::from(c.z),
        a: f64::from(c.w),
    };

    let gpu_lights = prepare_lights(&lights, &shadow_views, &mut errors);
    let mut frame_materials = FrameMaterials::default();
    let default_material = Material::default();
    let mut keyed: Vec<Keyed> = Vec::with_capacity(visible.draws.len());
    for draw in &visible.draws {
        let Some(mesh) = meshes.get(draw.mesh) else {
            continue;
        };
        if !draw.world.is_finite() {
            continue;
        }
        let material = match draw
            .material
            .map(|h| materials.require(h, "material", draw.entity))
            .map(|m| m.and_then(|m| m.validate().map(|()| m)))
        {
            None => &default_material,
            Some(Ok(m)) => m,
            Some(Err(e)) => {
                errors.push(e);
                continue;
            }
        };
        let index = match frame_materials.index.get(&draw.material) {
            Some(&i) => i,
            None => {
                let (packed, group) = state.material_cache.prepare(
                    &ctx,
                    material,
                    &textures,
                    &filtering,
                    draw.entity,
                    &mut errors,
                );
                state.material_groups.push(group);
                frame_materials.packed.push(packed);
                let i = frame_materials.packed.len() - 1;
                frame_materials.index.insert(draw.material, i);
                i
            }
        };
        let textured = frame_materials.packed[index].flags[2] & BASE_COLOR_BIT != 0;
        keyed.push(upload_draw(
            &ctx,
            &mut state.meshes,
            &meshes,
            draw,
            mesh,
            material,
            index,
            textured,
        ));
    }
    state.material_cache.end_frame(&textures);
    state.meshes.evict_removed(&meshes);
    let mut instances = batch(&view, keyed, &mut state.batches);
    let shadows_changed = prepare_shadows(
        &ctx,
        state,
        &shadow_views,
        (&meshes, &materials),
        &mut instances,
        (&mut stats, &mut errors),
    );
    let keys: Vec<_> = state.batches.iter().map(|b| b.pipeline).collect();
    for key in keys {
        state.pipeline(&ctx, key);
    }
    // The same environment lighting as the CPU's Shading (`shade_pixels`).
    let env = environment.lighting().unwrap_or_else(|e| {
        errors.push(e);
        None
    });
    let pbr_ambient = ambient.color * ambient.intensity;
    let classic_ambient = pbr_ambient
        + env
            .as_ref()
            .map_or(Vec3::ZERO, |e| e.map.mean * e.intensity);
    let env_remade = state.environment.prepare(
        &ctx,
        env.as_ref(),
        pbr_ambient,
        view.view_projection,
        view.viewport,
    );
    state.background = env.as_ref().is_some_and(|e| e.background);
    if state.background {
        state
            .environment
            .background_pipeline(&ctx, &state.shader, state.draw_format);
    }
    write_frame_buffers(
        &ctx,
        state,
        (&view, fog.as_deref()),
        classic_ambient,
        gpu_lights,
        &instances,
        &frame_materials.packed,
        shadows_changed || env_remade,
        &mut errors,
    );
}

/// Sizes the shadow maps for the frame's views, writes the views' uniform array and appends
/// the casters' instances (each tagged with its view) and draws. Returns whether the shadow
/// texture was remade (the frame's bind group then is too).
fn prepare_shadows(
    ctx: &GpuContext,
    state: &mut GpuState,
    views: &ShadowViews,
    (meshes, materials): (&Assets<Mesh>, &Assets<Material>),
    instances: &mut Vec<GpuInstance>,
    (stats, errors): (&mut RenderStats, &mut FrameErrors),
) -> bool {
    state.shadow_draws.clear();
    state.shadow_sizes.clear();
    state.shadow_measures.clear();
    let mut count = views.views.len();
    if count > shadows::MAX_SHADOW_VIEWS {
        errors.push(ctx.error(format!(
            "{count} shadow views in the scene; the GPU backend renders at most {} (the CPU pipeline has no limit)",
            shadows::MAX_SHADOW_VIEWS
        )));
        count = shadows::MAX_SHADOW_VIEWS;
    }
    let views_of_frame = &views.views[..count];
    let remade = !state.shadow_targets.as_ref().is_some_and(|t| t.fits(views));
    if remade {
        let size = views_of_frame.iter().map(|v| v.size).max().unwrap_or(1);
        state.shadow_targets = Some(shadows::ShadowTargets::new(ctx, size, count as u32));
    }
    let packed: Vec<_> = views_of_frame
        .iter()
        .map(shadows::GpuShadowView::of)
        .collect();
    if !packed.is_empty() {
        ctx.queue
            .write_buffer(&state.shadow_views, 0, bytemuck::cast_slice(&packed));
    }
    for (v, view) in views_of_frame.iter().enumerate() {
        let start = std::time::Instant::now();
        let mut triangles = 0;
        state.shadow_sizes.push(view.size);
        for caster in &view.casters {
            let Some(mesh) = meshes.get(caster.mesh) else {
                continue;
            };
            let blended = caster
                .material
                .and_then(|h| materials.get(h))
                .is_some_and(|m| m.alpha_mode == limner_engine::AlphaMode::Blend);
            if blended || mesh.topology() != Topology::Triangles || !caster.world.is_finite() {
                continue;
            }
            // The GPU clips and rasterizes them; their texels are counted by the pass's
            // occlusion query (`read_back`).
            triangles += mesh.triangle_count() as u64;
            let key = (caster.mesh, false);
            state
                .meshes
                .ensure(ctx, key, mesh, meshes.version(caster.mesh).unwrap_or(0));
            let first_instance = instances.len() as u32;
            instances.push(GpuInstance {
                model: mat(Mat4::from(caster.world)),
                normal: mat(Mat4::IDENTITY),
                material: [0, 0, v as u32, 0],
            });
            match state.shadow_draws.last_mut() {
                Some(d) if d.view == v as u32 && d.mesh == key => d.count += 1,
                _ => state.shadow_draws.push(shadows::ShadowDraw {
                    view: v as u32,
                    mesh: key,
                    first_instance,
                    count: 1,
                }),
            }
        }
        stats.shadow_triangles += triangles;
        state.shadow_measures.push(DeviceShadowView {
            triangles,
            prepare_ns: start.elapsed().as_nanos() as u64,
            ..Default::default()
        });
    }
    remade
}

/// Uploads the draw's mesh if stale and keys the draw for batching.
#[allow(clippy::too_many_arguments)]
fn upload_draw(
    ctx: &GpuContext,
    cache: &mut MeshCache,
    meshes: &Assets<Mesh>,
    draw: &Draw,
    mesh: &Mesh,
    material: &Material,
    material_index: usize,
    textured: bool,
) -> Keyed {
    // Flat shading needs the de-indexed copy of a triangle mesh (lines and points shade with
    // their vertex normals).
    let flat = material.shading == ShadingModel::Flat && mesh.topology() == Topology::Triangles;
    let key = (draw.mesh, flat);
    cache.ensure(ctx, key, mesh, meshes.version(draw.mesh).unwrap_or(0));
    let mirrored = draw.world.matrix3.determinant() < 0.0;
    Keyed {
        mesh: key,
        material: material_index,
        pipeline: PipelineKey::new(
            material,
            (mesh.topology(), mesh.line_width() > 1.0),
            mirrored,
            textured,
        ),
        world: Mat4::from(draw.world),
        normal: Mat4::from_mat3a(normal_matrix(&draw.world)),
        has_tangents: mesh.tangents().is_some(),
        center: blend_order::world_center(mesh, &draw.world),
    }
}

/// Orders the draws into `batches` and returns their instances: opaque and masked draws
/// grouped by mesh, material and pipeline (one instanced call each), then blended draws back
/// to front (`blend_order.rs`), consecutive ones sharing mesh, material and pipeline merged.
fn batch(view: &View, keyed: Vec<Keyed>, batches: &mut Vec<Batch>) -> Vec<GpuInstance> {
    let (mut opaque, mut blended): (Vec<Keyed>, Vec<Keyed>) =
        keyed.into_iter().partition(|k| !k.pipeline.blends());
    opaque.sort_by_key(|k| (k.mesh.0, k.mesh.1, k.material, k.pipeline));
    blend_order::sort_back_to_front(view, &mut blended, |k| k.center);
    let mut instances: Vec<GpuInstance> = Vec::with_capacity(opaque.len() + blended.len());
    for k in opaque.into_iter().chain(blended) {
        let i = instances.len() as u32;
        instances.push(GpuInstance {
            model: mat(k.world),
            normal: mat(k.normal),
            material: [k.material as u32, u32::from(k.has_tangents), 0, 0],
        });
        match batches.last_mut() {
            Some(b) if b.mesh == k.mesh && b.material == k.material && b.pipeline == k.pipeline => {
                b.count += 1
            }
            _ => batches.push(Batch {
                mesh: k.mesh,
                material: k.material,
                pipeline: k.pipeline,
                first_instance: i,
                count: 1,
            }),
        }
    }
    instances
}

/// Writes the frame uniform, lights, instances and materials, and remakes the frame bind
/// group when a storage buffer grew.
#[allow(clippy::too_many_arguments)]
fn write_frame_buffers(
    ctx: &GpuContext,
    state: &mut GpuState,
    (view, fog): (&View, Option<&Fog>),
    ambient: Vec3,
    mut gpu_lights: Vec<GpuLight>,
    instances: &[GpuInstance],
    gpu_materials: &[GpuMaterial],
    shadows_changed: bool,
    errors: &mut FrameErrors,
) {
    if gpu_lights.len() > MAX_LIGHTS {
        errors.push(ctx.error(format!(
            "{} lights in the scene; the GPU backend draws at most {MAX_LIGHTS} (the CPU pipeline has no limit)",
            gpu_lights.len()
        )));
        gpu_lights.truncate(MAX_LIGHTS);
    }
    let frame = FrameUniform {
        view_proj: mat(view.view_projection),
        eye: view
            .eye
            .extend(if view.orthographic { 1.0 } else { 0.0 })
            .to_array(),
        forward: view.forward.extend(0.0).to_array(),
        ambient: ambient.extend(gpu_lights.len() as f32).to_array(),
        viewport: [
            view.viewport.width as f32,
            view.viewport.height as f32,
            0.0,
            0.0,
        ],
        fog: match fog.map(Fog::falloff) {
            None => [0.0; 4],
            Some(FogFalloff::Linear { start, end }) => [1.0, start, end, 0.0],
            Some(FogFalloff::Exponential { density }) => [2.0, density, 0.0, 0.0],
            Some(FogFalloff::ExponentialSquared { density }) => [3.0, density, 0.0, 0.0],
        },
        fog_color: fog.map_or([0.0; 4], |f| f.color().extend(0.0).to_array()),
    };
    ctx.queue
        .write_buffer(&state.frame_uniform, 0, bytemuck::bytes_of(&frame));
    if !gpu_lights.is_empty() {
        ctx.queue
            .write_buffer(&state.lights, 0, bytemuck::cast_slice(&gpu_lights));
    }
    let mut regrown = state.frame_group.is_none() || shadows_changed;
    regrown |= state.instances.write(ctx, bytemuck::cast_slice(instances));
    regrown |= state
        .materials
        .write(ctx, bytemuck::cast_slice(gpu_materials));
    if regrown {
        state.frame_group = Some(
            ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("limner frame"),
                layout: &state.frame_layout,
                entries: &[
                    wgpu::BindGroupEntry {
                        binding: 0,
                        resource: state.frame_uniform.as_entire_binding(),
                    },
                    wgpu::BindGroupEntry {
                        binding: 1,
                        resource: state.lights.as_entire_binding(),
                    },
                    wgpu::BindGroupEntry {
                        binding: 2,
                        resource: state.instances.buffer.as_entire_binding(),
                    },
                    wgpu::BindGroupEntry {
                        binding: 3,
                        resource: state.materials.buffer.as_entire_binding(),
                    },
                    wgpu::BindGroupEntry {
                        binding: 4,
                        resource: state.shadow_views.as_entire_binding(),
                    },
                    wgpu::BindGroupEntry {
                        binding: 5,
                        resource: wgpu::BindingResource::TextureView(
                            &state
                                .shadow_targets
                                .as_ref()
                                .expect("made by prepare_shadows")
                                .array_view,
                        ),
                    },
                    wgpu::BindGroupEntry {
                        binding: 6,
                        resource: wgpu::BindingResource::Sampler(&state.shadow_sampler),
                    },
                    wgpu::BindGroupEntry {
                        binding: 7,
                        resource: state.environment.texels.as_entire_binding(),
                    },
                    wgpu::BindGroupEntry {
                        binding: 8,
                        resource: state.environment.uniform.as_entire_binding(),
                    },
                ],
            }),
        );
        state.shadow_group = Some(ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("limner shadow pass"),
            layout: &state.shadow_layout,
            entries: &[
                wgpu::BindGroupEntry {
                    binding: 2,
                    resource: state.instances.buffer.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 4,
                    resource: state.shadow_views.as_entire_binding(),
                },
            ],
        }));
    }
}

/// Stage Rasterization (GPU): records the render pass (clear, then one instanced draw per
/// batch: opaque and masked first, blended last, back to front) and the copies of color and depth into the readback buffers, and submits them.
pub(crate) fn draw(ctx: Res<GpuContext>, mut state: ResMut<GpuState>) {
    let state = &mut *state;
    let Some(targets) = state.targets.as_ref() else {
        return;
    };
    let mut encoder = ctx
        .device
        .create_command_encoder(&wgpu::CommandEncoderDescriptor {
            label: Some("limner frame"),
        });
    // The shadow maps first: the main pass samples them.
    if let Some(mut queries) = state.shadow_queries.take() {
        let views = match state.viewport {
            Some(_) => &state.shadow_sizes[..],
            None => &[],
        };
        shadows::record_passes(&mut encoder, state, views, &mut queries);
        state.shadow_queries = Some(queries);
    }
    // While tone mapping, the frame is drawn in linear HDR and tone mapped into the target.
    let hdr = targets.hdr.as_ref().filter(|_| state.tone.active);
    let final_color = hdr.map_or(&targets.color_view, |h| &h.view);
    // Under anti-aliasing the pass draws into the multisampled attachments (color resolved
    // into the one-sample target of its size) or the supersampled ones.
    let aa = targets.aa.as_ref();
    let (resolved_color, one_sample_depth) = aa
        .and_then(|aa| aa.big.as_ref())
        .map_or((final_color, &targets.depth_view), |(c, d)| (c, d));
    let (color_view, resolve_target, depth_view) = match aa.and_then(|aa| aa.ms.as_ref()) {
        Some((c, d)) => (c, Some(resolved_color), d),
        None => (resolved_color, None, one_sample_depth),
    };
    {
        let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("limner draw"),
            color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                view: color_view,
                depth_slice: None,
                resolve_target,
                ops: wgpu::Operations {
                    load: wgpu::LoadOp::Clear(state.clear),
                    store: wgpu::StoreOp::Store,
                },
            })],
            depth_stencil_attachment: Some(cleared_depth(depth_view)),
            timestamp_writes: None,
            occlusion_query_set: None,
            multiview_mask: None,
        });
        if let (Some(vp), Some(frame_group)) = (state.viewport, state.frame_group.as_ref()) {
            pass.set_viewport(
                vp.x as f32,
                vp.y as f32,
                vp.width as f32,
                vp.height as f32,
                0.0,
                1.0,
            );
            pass.set_scissor_rect(vp.x, vp.y, vp.width, vp.height);
            pass.set_bind_group(0, frame_group, &[]);
            if state.background
                && let Some(background) = state.environment.background()
            {
                pass.set_pipeline(background);
                pass.draw(0..3, 0..1);
            }
            for batch in &state.batches {
                let (Some(mesh), Some(pipeline)) = (
                    state.meshes.get(&batch.mesh),
                    state.pipelines.get(&batch.pipeline),
                ) else {
                    continue;
                };
                if mesh.index_count == 0 {
                    continue;
                }
                pass.set_pipeline(pipeline);
                pass.set_bind_group(1, &state.material_groups[batch.material], &[]);
                pass.set_vertex_buffer(0, mesh.vertices.slice(..));
                pass.set_index_buffer(mesh.indices.slice(..), wgpu::IndexFormat::Uint32);
                pass.draw_indexed(
                    0..mesh.index_count,
                    0,
                    batch.first_instance..batch.first_instance + batch.count,
                );
            }
        }
    }
    if let (Some(aa), Some(resolve)) = (aa, state.resolve.as_mut()) {
        let views = (final_color, &targets.depth_view);
        resolve.record(&ctx, &mut encoder, aa, state.draw_format, views);
    }
    if let Some(hdr) = hdr {
        state.tone.record(&mut encoder, hdr, &targets.color_view);
    }
    let size = wgpu::Extent3d {
        width: targets.width,
        height: targets.height,
        depth_or_array_layers: 1,
    };
    // The depth itself, or where the device cannot copy depth, its bits in a color target.
    let depth_source = match (&targets.depth_bits, &state.depth_bits) {
        (Some(target), Some(pass)) => {
            pass.record(&mut encoder, target);
            (&target.texture, wgpu::TextureAspect::All)
        }
        _ => (&targets.depth, wgpu::TextureAspect::DepthOnly),
    };
    for (texture, buffer, aspect) in [
        (
            &targets.color,
            &targets.color_readback,
            wgpu::TextureAspect::All,
        ),
        (depth_source.0, &targets.depth_readback, depth_source.1),
    ] {
        encoder.copy_texture_to_buffer(
            wgpu::TexelCopyTextureInfo {
                texture,
                mip_level: 0,
                origin: wgpu::Origin3d::ZERO,
                aspect,
            },
            wgpu::TexelCopyBufferInfo {
                buffer,
                layout: wgpu::TexelCopyBufferLayout {
                    offset: 0,
                    bytes_per_row: Some(targets.padded_row),
                    rows_per_image: Some(targets.height),
                },
            },
            size,
        );
    }
    ctx.queue.submit([encoder.finish()]);
    state.pending = true;
}

/// Stage Output (GPU): waits for the frame, maps the readback buffers and copies color and
/// depth into the [`Frame`], dropping the row padding, and the shadow passes' query
/// results (mapped in the same wait) into [`DeviceShadowStats`] and the texel counter.
/// Errors wgpu reported become frame errors.
pub(crate) fn read_back(
    ctx: Res<GpuContext>,
    mut state: ResMut<GpuState>,
    target: Res<RenderTarget>,
    mut frame: ResMut<Frame>,
    (mut shadow_stats, mut stats): (ResMut<DeviceShadowStats>, ResMut<RenderStats>),
    mut errors: ResMut<FrameErrors>,
) {
    frame.resize(target.width(), target.height());
    shadow_stats.views.clear();
    let state = &mut *state;
    let Some(targets) = state.targets.as_ref().filter(|_| state.pending) else {
        return;
    };
    state.pending = false;
    let queries = state.shadow_queries.as_mut();
    let query_buffer = queries.as_ref().and_then(|q| q.pending());
    for buffer in [&targets.color_readback, &targets.depth_readback]
        .into_iter()
        .chain(query_buffer)
    {
        buffer.map_async(wgpu::MapMode::Read, .., |_| {});
    }
    let measured = query_buffer.is_some();
    let wait = wgpu::PollType::Wait {
        submission_index: None,
        timeout: Some(std::time::Duration::from_secs(60)),
    };
    if let Err(e) = ctx.device.poll(wait) {
        errors.push(ctx.error(format!("waiting for the frame: {e}")));
        return;
    }
    let (w, h, row) = (
        targets.width as usize,
        targets.height as usize,
        targets.padded_row as usize,
    );
    let copy = |buffer: &wgpu::Buffer, out: &mut [u8]| -> Result<(), String> {
        let view = buffer.get_mapped_range(..).map_err(|e| e.to_string())?;
        for (y, dst) in out.chunks_exact_mut(w * 4).enumerate().take(h) {
            dst.copy_from_slice(&view[y * row..y * row + w * 4]);
        }
        Ok(())
    };
    let mut result = copy(&targets.color_readback, frame.color_mut());
    if result.is_ok() {
        result = copy(
            &targets.depth_readback,
            bytemuck::cast_slice_mut(frame.depth_mut()),
        );
    }
    for buffer in [&targets.color_readback, &targets.depth_readback] {
        buffer.unmap();
    }
    if let Err(e) = result {
        errors.push(ctx.error(format!("reading the frame back: {e}")));
    }
    if let Some(queries) = queries.filter(|_| measured) {
        let views = &mut state.shadow_measures;
        match queries.read(views) {
            Ok(()) => {
                stats.shadow_fragments_passed +=
                    views.iter().filter_map(|v| v.fragments_passed).sum::<u64>();
                shadow_stats.views.extend_from_slice(views);
            }
            Err(e) => errors.push(ctx.error(format!("reading the shadow queries back: {e}"))),
        }
    }
    for e in ctx.take_errors() {
        errors.push(e);
    }
}
