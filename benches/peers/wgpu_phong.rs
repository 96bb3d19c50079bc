//! The peer of `shared/BENCHMARK.md`: the standard scene as a plain wgpu program would draw
//! it, with one specialized pipeline (the benchmark's Phong formula, one directional light,
//! no textures) instead of limner's general GPU shader. On a machine without a GPU this is
//! wgpu → Vulkan → lavapipe, the bar the performance issue measures the CPU pipeline against.
//! Timed per frame: write the camera, draw the 100 spheres, copy the color target into a
//! tightly packed RGBA8 `Vec<u8>` in memory.
//!
//! [`WgpuPhong::with_samples`] with 4 is the same program with 4× MSAA, as a plain wgpu
//! program does it: 4-sample color and depth attachments, the color resolved by the
//! render pass into the one-sample target that is read back (the multisampled attachments
//! are neither stored nor read).

use glam::Vec3;
use limner::scenes::spheres_segments;

const SHADER: &str = r#"
struct Frame { view_proj: mat4x4<f32>, eye: vec4<f32>, albedo: array<vec4<f32>, 100> };
@group(0) @binding(0) var<uniform> frame: Frame;

struct Varyings {
    @builtin(position) clip: vec4<f32>,
    @location(0) world: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) @interpolate(flat) sphere: u32,
};

@vertex
fn vs_main(@location(0) p: vec3<f32>, @location(1) n: vec3<f32>,
           @builtin(instance_index) sphere: u32) -> Varyings {
    return Varyings(frame.view_proj * vec4<f32>(p, 1.0), p, n, sphere);
}

@fragment
fn fs_main(v: Varyings) -> @location(0) vec4<f32> {
    let n = normalize(v.normal);
    let l = normalize(vec3<f32>(0.4, 1.0, 0.3));
    let eye = normalize(frame.eye.xyz - v.world);
    let n_dot_l = max(dot(n, l), 0.0);
    var spec = 0.0;
    if n_dot_l > 0.0 {
        spec = 0.5 * pow(max(dot(n, normalize(l + eye)), 0.0), 32.0);
    }
    let c = frame.albedo[v.sphere].rgb * (0.08 + 0.92 * n_dot_l) + vec3<f32>(spec);
    return vec4<f32>(c, 1.0);
}
"#;

/// One sphere's buffers.
struct Sphere {
    vertices: wgpu::Buffer,
    indices: wgpu::Buffer,
}

/// The scene on one wgpu device, ready to draw frames.
pub struct WgpuPhong {
    device: wgpu::Device,
    queue: wgpu::Queue,
    /// `"name (backend)"` of the adapter.
    pub adapter: String,
    pipeline: wgpu::RenderPipeline,
    uniform: wgpu::Buffer,
    bind_group: wgpu::BindGroup,
    spheres: Vec<Sphere>,
    index_count: u32,
    albedo: [[f32; 4]; 100],
    color_view: wgpu::TextureView,
    /// The 4-sample color attachment resolved into `color_view` (MSAA only).
    ms_color_view: Option<wgpu::TextureView>,
    depth_view: wgpu::TextureView,
    color: wgpu::Texture,
    readback: wgpu::Buffer,
    padded_row: u32,
    size: (u32, u32),
    /// The last frame, tightly packed RGBA8.
    pub pixels: Vec<u8>,
}

impl WgpuPhong {
    /// Opens the first Vulkan adapter (a GPU, or lavapipe) and uploads the scene; `None`
    /// (with the reason on stderr) when there is none.
    pub fn new(triangles: usize, w: u32, h: u32) -> Option<Self> {
        Self::with_samples(triangles, w, h, 1)
    }

    /// [`new`](Self::new) drawing with `samples` samples per pixel (1 or 4).
    pub fn with_samples(triangles: usize, w: u32, h: u32, samples: u32) -> Option<Self> {
        let mut desc = wgpu::InstanceDescriptor::new_without_display_handle_from_env();
        desc.backends = wgpu::Backends::VULKAN;
        let instance = wgpu::Instance::new(desc);
        let adapter = match pollster::block_on(instance.request_adapter(&Default::default())) {
            Ok(adapter) => adapter,
            Err(e) => {
                eprintln!("wgpu-phong peer unavailable: {e}");
                return None;
            }
        };
        let info = adapter.get_info();
        let (device, queue) =
            pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor::default())).ok()?;
        let seg = spheres_segments(triangles);
        let mesh = limner::prelude::shapes::uv_sphere(0.42, seg, seg / 2 + 1).ok()?;
        let mut albedo = [[0.0; 4]; 100];
        let mut spheres = Vec::new();
        for i in 0..10u32 {
            for j in 0..10u32 {
                albedo[(i * 10 + j) as usize] = [
                    0.25 + 0.7 * i as f32 / 9.0,
                    0.35 + 0.3 * ((i + j) % 3) as f32 / 2.0,
                    0.25 + 0.7 * j as f32 / 9.0,
                    1.0,
                ];
                let center = Vec3::new(i as f32 - 4.5, 0.42, j as f32 - 4.5);
                let vertices: Vec<f32> = mesh
                    .positions()
                    .iter()
                    .zip(mesh.normals())
                    .flat_map(|(p, n)| {
                        let p = *p + center;
                        [p.x, p.y, p.z, n.x, n.y, n.z]
                    })
                    .collect();
                spheres.push(Sphere {
                    vertices: buffer(
                        &device,
                        &queue,
                        bytemuck::cast_slice(&vertices),
                        wgpu::BufferUsages::VERTEX,
                    ),
                    indices: buffer(
                        &device,
                        &queue,
                        bytemuck::cast_slice(mesh.indices()),
                        wgpu::BufferUsages::INDEX,
                    ),
                });
            }
        }
        let shader = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("wgpu-phong"),
            source: wgpu::ShaderSource::Wgsl(SHADER.into()),
        });
        let uniform_size = (16 + 4 + 400) * 4;
        let uniform = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("wgpu-phong frame"),
            size: uniform_size,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: None,
            entries: &[wgpu::BindGroupLayoutEntry {
                binding: 0,
                visibility: wgpu::ShaderStages::VERTEX_FRAGMENT,
                ty: wgpu::BindingType::Buffer {
                    ty: wgpu::BufferBindingType::Uniform,
                    has_dynamic_offset: false,
                    min_binding_size: None,
                },
                count: None,
            }],
        });
        let bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: None,
            layout: &layout,
            entries: &[wgpu::BindGroupEntry {
                binding: 0,
                resource: uniform.as_entire_binding(),
            }],
        });
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: None,
            bind_group_layouts: &[Some(&layout)],
            immediate_size: 0,
        });
        let attributes = wgpu::vertex_attr_array![0 => Float32x3, 1 => Float32x3];
        let pipeline = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some("wgpu-phong"),
            layout: Some(&pipeline_layout),
            vertex: wgpu::VertexState {
                module: &shader,
                entry_point: Some("vs_main"),
                compilation_options: Default::default(),
                buffers: &[Some(wgpu::VertexBufferLayout {
                    array_stride: 24,
                    step_mode: wgpu::VertexStepMode::Vertex,
                    attributes: &attributes,
                })],
            },
            primitive: wgpu::PrimitiveState {
                front_face: wgpu::FrontFace::Ccw,
                cull_mode: Some(wgpu::Face::Back),
                ..Default::default()
            },
            depth_stencil: Some(wgpu::DepthStencilState {
                format: wgpu::TextureFormat::Depth32Float,
                depth_write_enabled: Some(true),
                depth_compare: Some(wgpu::CompareFunction::Less),
                stencil: Default::default(),
                bias: Default::default(),
            }),
            multisample: wgpu::MultisampleState {
                count: samples,
                ..Default::default()
            },
            fragment: Some(wgpu::FragmentState {
                module: &shader,
                entry_point: Some("fs_main"),
                compilation_options: Default::default(),
                targets: &[Some(wgpu::ColorTargetState {
                    format: wgpu::TextureFormat::Rgba8Unorm,
                    blend: None,
                    write_mask: wgpu::ColorWrites::ALL,
                })],
            }),
            multiview_mask: None,
            cache: None,
        });
        let target = |format, usage, sample_count| {
            device.create_texture(&wgpu::TextureDescriptor {
                label: None,
                size: wgpu::Extent3d {
                    width: w,
                    height: h,
                    depth_or_array_layers: 1,
                },
                mip_level_count: 1,
                sample_count,
                dimension: wgpu::TextureDimension::D2,
                format,
                usage,
                view_formats: &[],
            })
        };
        let color = target(
            wgpu::TextureFormat::Rgba8Unorm,
            wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC,
            1,
        );
        let ms_color = (samples > 1).then(|| {
            target(
                wgpu::TextureFormat::Rgba8Unorm,
                wgpu::TextureUsages::RENDER_ATTACHMENT,
                samples,
            )
        });
        let depth = target(
            wgpu::TextureFormat::Depth32Float,
            wgpu::TextureUsages::RENDER_ATTACHMENT,
            samples,
        );
        let padded_row = (w * 4).next_multiple_of(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT);
        let readback = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("wgpu-phong readback"),
            size: u64::from(padded_row) * u64::from(h),
            usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        Some(Self {
            adapter: format!("{} ({:?})", info.name, info.backend),
            index_count: mesh.indices().len() as u32,
            color_view: color.create_view(&Default::default()),
            ms_color_view: ms_color.map(|t| t.create_view(&Default::default())),
            depth_view: depth.create_view(&Default::default()),
            device,
            queue,
            pipeline,
            uniform,
            bind_group,
            spheres,
            albedo,
            color,
            readback,
            padded_row,
            size: (w, h),
            pixels: vec![0; (w * h * 4) as usize],
        })
    }

    /// Draws frame `f` and reads it back; returns the byte count.
    pub fn frame(&mut self, f: u64) -> usize {
        let (w, h) = self.size;
        let (view_proj, eye) = super::spheres_view(f, w, h);
        let mut uniform: Vec<f32> = view_proj.to_cols_array().to_vec();
        uniform.extend(eye.extend(1.0).to_array());
        uniform.extend(self.albedo.iter().flatten());
        self.queue
            .write_buffer(&self.uniform, 0, bytemuck::cast_slice(&uniform));
        let mut encoder = self.device.create_command_encoder(&Default::default());
        // Under MSAA the pass draws into the 4-sample attachment and resolves it into the
        // one-sample target (the samples themselves are not kept).
        let (view, resolve_target, store) = match &self.ms_color_view {
            Some(ms) => (ms, Some(&self.color_view), wgpu::StoreOp::Discard),
            None => (&self.color_view, None, wgpu::StoreOp::Store),
        };
        {
            let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: None,
                color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                    view,
                    depth_slice: None,
                    resolve_target,
                    ops: wgpu::Operations {
                        load: wgpu::LoadOp::Clear(wgpu::Color {
                            r: 0.05,
                            g: 0.05,
                            b: 0.08,
                            a: 1.0,
                        }),
                        store,
                    },
                })],
                depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                    view: &self.depth_view,
                    depth_ops: Some(wgpu::Operations {
                        load: wgpu::LoadOp::Clear(1.0),
                        store: wgpu::StoreOp::Discard,
                    }),
                    stencil_ops: None,
                }),
                timestamp_writes: None,
                occlusion_query_set: None,
                multiview_mask: None,
            });
            pass.set_pipeline(&self.pipeline);
            pass.set_bind_group(0, &self.bind_group, &[]);
            for (k, sphere) in self.spheres.iter().enumerate() {
                pass.set_vertex_buffer(0, sphere.vertices.slice(..));
                pass.set_index_buffer(sphere.indices.slice(..), wgpu::IndexFormat::Uint32);
                pass.draw_indexed(0..self.index_count, 0, k as u32..k as u32 + 1);
            }
        }
        encoder.copy_texture_to_buffer(
            wgpu::TexelCopyTextureInfo {
                texture: &self.color,
                mip_level: 0,
                origin: wgpu::Origin3d::ZERO,
                aspect: wgpu::TextureAspect::All,
            },
            wgpu::TexelCopyBufferInfo {
                buffer: &self.readback,
                layout: wgpu::TexelCopyBufferLayout {
                    offset: 0,
                    bytes_per_row: Some(self.padded_row),
                    rows_per_image: Some(h),
                },
            },
            wgpu::Extent3d {
                width: w,
                height: h,
                depth_or_array_layers: 1,
            },
        );
        self.queue.submit([encoder.finish()]);
        self.readback.map_async(wgpu::MapMode::Read, .., |_| {});
        self.device
            .poll(wgpu::PollType::Wait {
                submission_index: None,
                timeout: Some(std::time::Duration::from_secs(60)),
            })
            .expect("the peer's frame finishes");
        {
            let view = self.readback.get_mapped_range(..).expect("mapped readback");
            let (row, padded) = (w as usize * 4, self.padded_row as usize);
            for (y, dst) in self.pixels.chunks_exact_mut(row).enumerate() {
                dst.copy_from_slice(&view[y * padded..y * padded + row]);
            }
        }
        self.readback.unmap();
        self.pixels.len()
    }
}

/// A buffer initialized with `bytes`.
fn buffer(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    bytes: &[u8],
    usage: wgpu::BufferUsages,
) -> wgpu::Buffer {
    let buffer = device.create_buffer(&wgpu::BufferDescriptor {
        label: None,
        size: bytes.len() as u64,
        usage: usage | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    });
    queue.write_buffer(&buffer, 0, bytes);
    buffer
}
