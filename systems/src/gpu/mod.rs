//! The wgpu backend: the same World rendered on a GPU, or on Mesa's lavapipe where there is
//! none. Modeling, Transform and Visibility run as on the CPU; then
//! - Projection: [`extract`] copies what the frame needs into wgpu buffers. Meshes and
//!   textures upload once and again only when their asset's version changes; per-frame data
//!   (camera, lights, instances, materials) goes to uniform and storage buffers; draws of the
//!   same mesh and material become one instanced draw call;
//! - Rasterization: [`draw`] records and submits the render pass (vertex and fragment
//!   shaders in `shader.wgsl` do projection, rasterization, shading and texturing) and the
//!   copies of color and depth into readback buffers;
//! - Output: [`read_back`] maps them into the same [`Frame`] the CPU path fills.

pub mod context;

use crate::add_scene_stages;
use bevy_ecs::prelude::*;
use bytemuck::{Pod, Zeroable};
pub use context::GpuContext;
use glam::{Mat4, Vec3};
use limner_engine::camera::Viewport;
use limner_engine::pipeline::{ActiveView, FrameErrors, VisibleSet, normal_matrix};
use limner_engine::{
    AmbientLight, Assets, ColorSpace, FilterMode, Frame, GlobalTransform, Handle, Light, LightKind,
    LimnerError, Material, Mesh, OutputEncoding, Plugin, RenderTarget, ShadingModel, SpecularModel,
    Stage, Texture, WrapMode,
};
use std::collections::HashMap;
use wgpu::util::DeviceExt;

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

/// One vertex as the shader reads it.
#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
struct GpuVertex {
    position: [f32; 3],
    normal: [f32; 3],
    uv: [f32; 2],
    color: [f32; 4],
    /// Flat shading: the triangle's centroid (the mesh is uploaded de-indexed).
    centroid: [f32; 3],
}

#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
struct FrameUniform {
    view_proj: [[f32; 4]; 4],
    eye: [f32; 4],
    forward: [f32; 4],
    ambient: [f32; 4],
}

#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
struct GpuLight {
    position: [f32; 4],
    direction: [f32; 4],
    radiance: [f32; 4],
    cone: [f32; 4],
}

#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
struct GpuInstance {
    model: [[f32; 4]; 4],
    normal: [[f32; 4]; 4],
    material: [u32; 4],
}

#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
struct GpuMaterial {
    base_color: [f32; 4],
    coeffs: [f32; 4],
    flags: [u32; 4],
}

struct GpuMesh {
    version: u32,
    vertices: wgpu::Buffer,
    indices: wgpu::Buffer,
    index_count: u32,
}

/// An uploaded texture with its sampler, bound once into a material bind group.
struct GpuTexture {
    version: u32,
    group: wgpu::BindGroup,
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
}

/// A mesh as uploaded: the handle, and whether it is the de-indexed copy for flat shading.
type MeshKey = (Handle<Mesh>, bool);
/// A pipeline variant: culling and winding, and the material kind its shader is
/// specialized for.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
struct PipelineKey {
    double_sided: bool,
    mirrored: bool,
    /// The shader's `SHADING` constant (0 flat, 1 Gouraud, 2 Phong, 3 unlit).
    shading: u32,
    /// The shader's `SPECULAR` constant (0 Phong, 1 Blinn-Phong).
    specular: u32,
    /// The shader's `TEXTURED` constant.
    textured: bool,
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
pub const MAX_LIGHTS: usize = 64;

const DEPTH_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;

/// Everything the GPU backend keeps between frames.
#[derive(Resource)]
pub struct GpuState {
    shader: wgpu::ShaderModule,
    frame_layout: wgpu::BindGroupLayout,
    material_layout: wgpu::BindGroupLayout,
    pipeline_layout: wgpu::PipelineLayout,
    pipelines: HashMap<PipelineKey, wgpu::RenderPipeline>,
    meshes: HashMap<MeshKey, GpuMesh>,
    textures: HashMap<Handle<Texture>, GpuTexture>,
    white: GpuTexture,
    frame_uniform: wgpu::Buffer,
    lights: wgpu::Buffer,
    instances: Storage,
    materials: Storage,
    frame_group: Option<wgpu::BindGroup>,
    material_groups: Vec<wgpu::BindGroup>,
    batches: Vec<Batch>,
    targets: Option<Targets>,
    viewport: Option<Viewport>,
    clear: wgpu::Color,
    /// Whether the last `draw` submitted work that `read_back` must map.
    pending: bool,
    /// The color target's format: sRGB (encoded by the hardware on write) or linear UNORM,
    /// as `OutputEncoding` says.
    color_format: wgpu::TextureFormat,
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
            ],
        });
        let material_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("limner material"),
            entries: &[
                wgpu::BindGroupLayoutEntry {
                    binding: 0,
                    visibility: wgpu::ShaderStages::FRAGMENT,
                    ty: wgpu::BindingType::Texture {
                        sample_type: wgpu::TextureSampleType::Float { filterable: true },
                        view_dimension: wgpu::TextureViewDimension::D2,
                        multisampled: false,
                    },
                    count: None,
                },
                wgpu::BindGroupLayoutEntry {
                    binding: 1,
                    visibility: wgpu::ShaderStages::FRAGMENT,
                    ty: wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Filtering),
                    count: None,
                },
            ],
        });
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("limner"),
            bind_group_layouts: &[Some(&frame_layout), Some(&material_layout)],
            immediate_size: 0,
        });
        let white_texture = Texture::from_rgba8(1, 1, &[255; 4], ColorSpace::Linear)
            .expect("a 1×1 texture is valid");
        let white = upload_texture(ctx, &material_layout, &white_texture, 0);
        let frame_uniform = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("limner frame uniform"),
            size: std::mem::size_of::<FrameUniform>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        Self {
            shader,
            frame_layout,
            material_layout,
            pipeline_layout,
            pipelines: HashMap::new(),
            meshes: HashMap::new(),
            textures: HashMap::new(),
            white,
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
            viewport: None,
            clear: wgpu::Color::BLACK,
            pending: false,
            color_format: wgpu::TextureFormat::Rgba8UnormSrgb,
        }
    }

    fn pipeline(&mut self, ctx: &GpuContext, key: PipelineKey) {
        if self.pipelines.contains_key(&key) {
            return;
        }
        let PipelineKey {
            double_sided,
            mirrored,
            ..
        } = key;
        let constants = [
            ("SHADING", f64::from(key.shading)),
            ("SPECULAR", f64::from(key.specular)),
            ("TEXTURED", f64::from(u8::from(key.textured))),
        ];
        let options = wgpu::PipelineCompilationOptions {
            constants: &constants,
            ..Default::default()
        };
        let attributes = wgpu::vertex_attr_array![
            0 => Float32x3, 1 => Float32x3, 2 => Float32x2, 3 => Float32x4, 4 => Float32x3
        ];
        let pipeline = ctx
            .device
            .create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                label: Some("limner draw"),
                layout: Some(&self.pipeline_layout),
                vertex: wgpu::VertexState {
                    module: &self.shader,
                    entry_point: Some("vs_main"),
                    compilation_options: options.clone(),
                    buffers: &[Some(wgpu::VertexBufferLayout {
                        array_stride: std::mem::size_of::<GpuVertex>() as u64,
                        step_mode: wgpu::VertexStepMode::Vertex,
                        attributes: &attributes,
                    })],
                },
                primitive: wgpu::PrimitiveState {
                    topology: wgpu::PrimitiveTopology::TriangleList,
                    // A mirroring world matrix reverses the winding (as on the CPU).
                    front_face: if mirrored {
                        wgpu::FrontFace::Cw
                    } else {
                        wgpu::FrontFace::Ccw
                    },
                    cull_mode: if double_sided {
                        None
                    } else {
                        Some(wgpu::Face::Back)
                    },
                    ..Default::default()
                },
                depth_stencil: Some(wgpu::DepthStencilState {
                    format: DEPTH_FORMAT,
                    depth_write_enabled: Some(true),
                    depth_compare: Some(wgpu::CompareFunction::Less),
                    stencil: Default::default(),
                    bias: Default::default(),
                }),
                multisample: Default::default(),
                fragment: Some(wgpu::FragmentState {
                    module: &self.shader,
                    entry_point: Some("fs_main"),
                    compilation_options: options,
                    targets: &[Some(wgpu::ColorTargetState {
                        format: self.color_format,
                        blend: None,
                        write_mask: wgpu::ColorWrites::ALL,
                    })],
                }),
                multiview_mask: None,
                cache: None,
            });
        self.pipelines.insert(key, pipeline);
    }

    fn ensure_targets(&mut self, ctx: &GpuContext, width: u32, height: u32) {
        if self
            .targets
            .as_ref()
            .is_some_and(|t| t.width == width && t.height == height)
        {
            return;
        }
        let texture = |format, label| {
            ctx.device.create_texture(&wgpu::TextureDescriptor {
                label: Some(label),
                size: wgpu::Extent3d {
                    width,
                    height,
                    depth_or_array_layers: 1,
                },
                mip_level_count: 1,
                sample_count: 1,
                dimension: wgpu::TextureDimension::D2,
                format,
                usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC,
                view_formats: &[],
            })
        };
        let color = texture(self.color_format, "limner color");
        let depth = texture(DEPTH_FORMAT, "limner depth");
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
            depth_view: depth.create_view(&Default::default()),
            color,
            depth,
            color_readback: readback("limner color readback"),
            depth_readback: readback("limner depth readback"),
            padded_row,
        });
    }
}

fn address_mode(mode: WrapMode) -> wgpu::AddressMode {
    match mode {
        WrapMode::Repeat => wgpu::AddressMode::Repeat,
        WrapMode::ClampToEdge => wgpu::AddressMode::ClampToEdge,
        WrapMode::MirroredRepeat => wgpu::AddressMode::MirrorRepeat,
    }
}

fn upload_texture(
    ctx: &GpuContext,
    layout: &wgpu::BindGroupLayout,
    texture: &Texture,
    version: u32,
) -> GpuTexture {
    let format = match texture.color_space {
        ColorSpace::Srgb => wgpu::TextureFormat::Rgba8UnormSrgb,
        ColorSpace::Linear => wgpu::TextureFormat::Rgba8Unorm,
    };
    let size = wgpu::Extent3d {
        width: texture.width(),
        height: texture.height(),
        depth_or_array_layers: 1,
    };
    let gpu = ctx.device.create_texture_with_data(
        &ctx.queue,
        &wgpu::TextureDescriptor {
            label: Some("limner texture"),
            size,
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format,
            usage: wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST,
            view_formats: &[],
        },
        wgpu::util::TextureDataOrder::LayerMajor,
        bytemuck::cast_slice(texture.texels()),
    );
    let filter = match texture.sampler.filter {
        FilterMode::Nearest => wgpu::FilterMode::Nearest,
        FilterMode::Linear => wgpu::FilterMode::Linear,
    };
    let sampler = ctx.device.create_sampler(&wgpu::SamplerDescriptor {
        label: Some("limner sampler"),
        address_mode_u: address_mode(texture.sampler.wrap_u),
        address_mode_v: address_mode(texture.sampler.wrap_v),
        mag_filter: filter,
        min_filter: filter,
        ..Default::default()
    });
    let view = gpu.create_view(&Default::default());
    let group = ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some("limner material"),
        layout,
        entries: &[
            wgpu::BindGroupEntry {
                binding: 0,
                resource: wgpu::BindingResource::TextureView(&view),
            },
            wgpu::BindGroupEntry {
                binding: 1,
                resource: wgpu::BindingResource::Sampler(&sampler),
            },
        ],
    });
    GpuTexture { version, group }
}

/// Builds the vertex and index data of a mesh; `flat` de-indexes it so every triangle has
/// its own vertices carrying the face normal and centroid.
fn mesh_data(mesh: &Mesh, flat: bool) -> (Vec<GpuVertex>, Vec<u32>) {
    let colors = mesh.colors();
    let vertex = |i: usize, normal: Vec3, centroid: Vec3| GpuVertex {
        position: mesh.positions()[i].to_array(),
        normal: normal.to_array(),
        uv: mesh.uvs()[i].to_array(),
        color: colors.map_or([1.0; 4], |c| c[i].to_array()),
        centroid: centroid.to_array(),
    };
    if !flat {
        let vertices = (0..mesh.positions().len())
            .map(|i| vertex(i, mesh.normals()[i], Vec3::ZERO))
            .collect();
        return (vertices, mesh.indices().to_vec());
    }
    let p = mesh.positions();
    let mut vertices = Vec::with_capacity(mesh.indices().len());
    for tri in mesh.indices().chunks_exact(3) {
        let [a, b, c] = [tri[0], tri[1], tri[2]].map(|i| i as usize);
        let normal = (p[b] - p[a]).cross(p[c] - p[a]).normalize_or_zero();
        let centroid = (p[a] + p[b] + p[c]) / 3.0;
        vertices.extend([a, b, c].map(|i| vertex(i, normal, centroid)));
    }
    let indices = (0..vertices.len() as u32).collect();
    (vertices, indices)
}

/// The valid lights in entity order (like the CPU pipeline); invalid ones become errors.
fn prepare_lights(
    lights: &Query<(Entity, &Light, &GlobalTransform)>,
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
        out.push(GpuLight {
            position: global.translation().extend(kind).to_array(),
            direction: to_light.extend(range).to_array(),
            radiance: (light.color * light.intensity).extend(cos_inner).to_array(),
            cone: [cos_outer, forward.x, forward.y, forward.z],
        });
    }
    out
}

fn mat(m: Mat4) -> [[f32; 4]; 4] {
    m.to_cols_array_2d()
}

/// Stage Projection (GPU): uploads changed meshes and textures, writes the frame's uniform
/// and storage buffers and groups the draws into instanced batches.
#[allow(clippy::too_many_arguments)]
pub fn extract(
    ctx: Res<GpuContext>,
    mut state: ResMut<GpuState>,
    target: Res<RenderTarget>,
    encoding: Res<OutputEncoding>,
    view: Res<ActiveView>,
    visible: Res<VisibleSet>,
    meshes: Res<Assets<Mesh>>,
    materials: Res<Assets<Material>>,
    textures: Res<Assets<Texture>>,
    ambient: Res<AmbientLight>,
    lights: Query<(Entity, &Light, &GlobalTransform)>,
    mut errors: ResMut<FrameErrors>,
) {
    let state = &mut *state;
    let format = match *encoding {
        OutputEncoding::Srgb => wgpu::TextureFormat::Rgba8UnormSrgb,
        OutputEncoding::Linear => wgpu::TextureFormat::Rgba8Unorm,
    };
    if format != state.color_format {
        state.color_format = format;
        state.pipelines.clear();
        state.targets = None;
    }
    state.ensure_targets(&ctx, target.width(), target.height());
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

    let mut gpu_lights = prepare_lights(&lights, &mut errors);

    // Materials used this frame, each with its bind group.
    let default_material = Material::default();
    let mut material_index: HashMap<Option<Handle<Material>>, usize> = HashMap::new();
    let mut gpu_materials: Vec<GpuMaterial> = Vec::new();
    let max_side = ctx.device.limits().max_texture_dimension_2d;
    let mut keyed: Vec<Keyed> = Vec::new();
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
        {
            None => &default_material,
            Some(Ok(m)) => m,
            Some(Err(e)) => {
                errors.push(e);
                continue;
            }
        };
        let index = match material_index.get(&draw.material) {
            Some(&i) => i,
            None => {
                let texture = match material.base_color_texture.map(|slot| slot.texture) {
                    None => None,
                    Some(h) => match textures.require(h, "texture", draw.entity) {
                        Err(e) => {
                            errors.push(e);
                            None
                        }
                        Ok(t) if t.width() > max_side || t.height() > max_side => {
                            errors.push(LimnerError::GpuUnsupportedTexture {
                                adapter: ctx.adapter_name(),
                                message: format!(
                                    "texture {} is {}x{}, the device allows {max_side} per side",
                                    h.index(),
                                    t.width(),
                                    t.height()
                                ),
                            });
                            None
                        }
                        Ok(t) => {
                            let version = textures.version(h).unwrap_or(0);
                            let stale = state.textures.get(&h).is_none_or(|g| g.version != version);
                            if stale {
                                state.textures.insert(
                                    h,
                                    upload_texture(&ctx, &state.material_layout, t, version),
                                );
                            }
                            Some(h)
                        }
                    },
                };
                let bound = texture
                    .and_then(|h| state.textures.get(&h))
                    .unwrap_or(&state.white);
                state.material_groups.push(bound.group.clone());
                let shading = match material.shading {
                    ShadingModel::Flat => 0,
                    ShadingModel::Gouraud => 1,
                    ShadingModel::Phong | ShadingModel::MetallicRoughness => 2,
                    ShadingModel::Unlit => 3,
                };
                let specular = match material.specular_model {
                    SpecularModel::Phong => 0,
                    SpecularModel::BlinnPhong => 1,
                };
                gpu_materials.push(GpuMaterial {
                    base_color: material.base_color.to_array(),
                    coeffs: [
                        material.ambient,
                        material.diffuse,
                        material.specular,
                        material.shininess,
                    ],
                    flags: [shading, specular, u32::from(texture.is_some()), 0],
                });
                material_index.insert(draw.material, gpu_materials.len() - 1);
                gpu_materials.len() - 1
            }
        };
        let flat = material.shading == ShadingModel::Flat;
        let key = (draw.mesh, flat);
        let version = meshes.version(draw.mesh).unwrap_or(0);
        if state.meshes.get(&key).is_none_or(|m| m.version != version) {
            let (vertices, indices) = mesh_data(mesh, flat);
            let usage = wgpu::BufferUsages::COPY_DST;
            let vertices_buffer =
                ctx.device
                    .create_buffer_init(&wgpu::util::BufferInitDescriptor {
                        label: Some("limner vertices"),
                        contents: if vertices.is_empty() {
                            &[0; 64]
                        } else {
                            bytemuck::cast_slice(&vertices)
                        },
                        usage: wgpu::BufferUsages::VERTEX | usage,
                    });
            let index_buffer = ctx
                .device
                .create_buffer_init(&wgpu::util::BufferInitDescriptor {
                    label: Some("limner indices"),
                    contents: if indices.is_empty() {
                        &[0; 16]
                    } else {
                        bytemuck::cast_slice(&indices)
                    },
                    usage: wgpu::BufferUsages::INDEX | usage,
                });
            state.meshes.insert(
                key,
                GpuMesh {
                    version,
                    vertices: vertices_buffer,
                    indices: index_buffer,
                    index_count: indices.len() as u32,
                },
            );
        }
        let mirrored = draw.world.matrix3.determinant() < 0.0;
        let world = Mat4::from(draw.world);
        let normal = Mat4::from_mat3a(normal_matrix(&draw.world));
        let [shading, specular, textured, _] = gpu_materials[index].flags;
        let pipeline = PipelineKey {
            double_sided: material.double_sided,
            mirrored,
            shading,
            specular,
            textured: textured == 1,
        };
        keyed.push(Keyed {
            mesh: key,
            material: index,
            pipeline,
            world,
            normal,
        });
    }
    // Group into instanced batches: same mesh, material and pipeline.
    keyed.sort_by_key(|k| (k.mesh.0, k.mesh.1, k.material, k.pipeline));
    let mut instances: Vec<GpuInstance> = Vec::with_capacity(keyed.len());
    for Keyed {
        mesh,
        material,
        pipeline,
        world,
        normal,
    } in keyed
    {
        let i = instances.len() as u32;
        instances.push(GpuInstance {
            model: mat(world),
            normal: mat(normal),
            material: [material as u32, 0, 0, 0],
        });
        match state.batches.last_mut() {
            Some(b) if b.mesh == mesh && b.material == material && b.pipeline == pipeline => {
                b.count += 1
            }
            _ => state.batches.push(Batch {
                mesh,
                material,
                pipeline,
                first_instance: i,
                count: 1,
            }),
        }
    }
    let keys: Vec<_> = state.batches.iter().map(|b| b.pipeline).collect();
    for key in keys {
        state.pipeline(&ctx, key);
    }

    let frame = FrameUniform {
        view_proj: mat(view.view_projection),
        eye: view
            .eye
            .extend(if view.orthographic { 1.0 } else { 0.0 })
            .to_array(),
        forward: view.forward.extend(0.0).to_array(),
        ambient: (ambient.color * ambient.intensity)
            .extend(gpu_lights.len() as f32)
            .to_array(),
    };
    ctx.queue
        .write_buffer(&state.frame_uniform, 0, bytemuck::bytes_of(&frame));
    let mut regrown = state.frame_group.is_none();
    if gpu_lights.len() > MAX_LIGHTS {
        errors.push(ctx.error(format!(
            "{} lights in the scene; the GPU backend draws at most {MAX_LIGHTS} (the CPU pipeline has no limit)",
            gpu_lights.len()
        )));
        gpu_lights.truncate(MAX_LIGHTS);
    }
    if !gpu_lights.is_empty() {
        ctx.queue
            .write_buffer(&state.lights, 0, bytemuck::cast_slice(&gpu_lights));
    }
    regrown |= state
        .instances
        .write(&ctx, bytemuck::cast_slice(&instances));
    regrown |= state
        .materials
        .write(&ctx, bytemuck::cast_slice(&gpu_materials));
    if regrown {
        state.frame_group = Some(ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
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
            ],
        }));
    }
}

/// Stage Rasterization (GPU): records the render pass (clear, then one instanced draw per
/// batch) and the copies of color and depth into the readback buffers, and submits them.
pub fn draw(ctx: Res<GpuContext>, mut state: ResMut<GpuState>) {
    let state = &mut *state;
    let Some(targets) = state.targets.as_ref() else {
        return;
    };
    let mut encoder = ctx
        .device
        .create_command_encoder(&wgpu::CommandEncoderDescriptor {
            label: Some("limner frame"),
        });
    {
        let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("limner draw"),
            color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                view: &targets.color_view,
                depth_slice: None,
                resolve_target: None,
                ops: wgpu::Operations {
                    load: wgpu::LoadOp::Clear(state.clear),
                    store: wgpu::StoreOp::Store,
                },
            })],
            depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                view: &targets.depth_view,
                depth_ops: Some(wgpu::Operations {
                    load: wgpu::LoadOp::Clear(1.0),
                    store: wgpu::StoreOp::Store,
                }),
                stencil_ops: None,
            }),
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
    let size = wgpu::Extent3d {
        width: targets.width,
        height: targets.height,
        depth_or_array_layers: 1,
    };
    for (texture, buffer, aspect) in [
        (
            &targets.color,
            &targets.color_readback,
            wgpu::TextureAspect::All,
        ),
        (
            &targets.depth,
            &targets.depth_readback,
            wgpu::TextureAspect::DepthOnly,
        ),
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
/// depth into the [`Frame`], dropping the row padding. Errors wgpu reported become frame errors.
pub fn read_back(
    ctx: Res<GpuContext>,
    mut state: ResMut<GpuState>,
    target: Res<RenderTarget>,
    mut frame: ResMut<Frame>,
    mut errors: ResMut<FrameErrors>,
) {
    frame.resize(target.width(), target.height());
    let state = &mut *state;
    let Some(targets) = state.targets.as_ref().filter(|_| state.pending) else {
        return;
    };
    state.pending = false;
    for buffer in [&targets.color_readback, &targets.depth_readback] {
        buffer.map_async(wgpu::MapMode::Read, .., |_| {});
    }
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
    for e in ctx.take_errors() {
        errors.push(e);
    }
}
