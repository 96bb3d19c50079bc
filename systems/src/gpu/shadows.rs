//! Shadow maps on the GPU: the same shadow views as the CPU pipeline (Visibility's
//! `ShadowViews`), each rendered by a depth-only pass (`vs_shadow`, no fragment shader, no
//! culling) into one layer of a `Depth32Float` texture array; the main pass compares
//! against it through a comparison sampler (`shadow_visibility` in `shader.wgsl`, the same
//! taps and biases as `lighting/shadows.rs`).
//!
//! Each pass is measured ([`ShadowQueries`]): an occlusion query counts the texels whose
//! depth test passed (what the CPU rasterizer's `fragments_passed` counts), and, where the
//! device has `TIMESTAMP_QUERY`, the pass's begin and end timestamps time it on the device
//! (else the CPU time recording it is kept). Both are resolved into one buffer after the
//! passes and copied into a mapped buffer that `read_back` maps with the frame's color and
//! depth, so reading them costs no extra wait.

use super::DEPTH_FORMAT;
use super::GpuContext;
use super::meshes::{MeshKey, vertex_layout};
use bytemuck::{Pod, Zeroable};
use limner_engine::pipeline::{
    DeviceShadowView, LightShadow, LightShadowKind, ShadowTiming, ShadowView, ShadowViews,
};

/// Most shadow views (cascades, spot maps, cube faces) a frame may have on the GPU (a
/// uniform array); more are reported as an error.
pub const MAX_SHADOW_VIEWS: usize = 64;

/// One shadow view as the shader reads it.
#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
pub(super) struct GpuShadowView {
    view_proj: [[f32; 4]; 4],
    /// Map size in texels, texel size, 1 for orthographic, unused.
    params: [f32; 4],
    /// Unit viewing direction.
    forward: [f32; 4],
    /// The light's position.
    origin: [f32; 4],
}

impl GpuShadowView {
    pub(super) fn of(view: &ShadowView) -> Self {
        Self {
            view_proj: view.view_projection.to_cols_array_2d(),
            params: [
                view.size as f32,
                view.texel,
                if view.orthographic { 1.0 } else { 0.0 },
                0.0,
            ],
            forward: view.forward.extend(0.0).to_array(),
            origin: view.origin.extend(1.0).to_array(),
        }
    }
}

/// A light's shadow parameters as the shader reads them (three `vec4`s of its light).
pub(super) fn light_params(shadow: Option<&LightShadow>) -> [[f32; 4]; 3] {
    let Some(s) = shadow else {
        return [[-1.0, 0.0, 0.0, 0.0], [0.0; 4], [0.0; 4]];
    };
    let (kind, splits) = match s.kind {
        LightShadowKind::Cascades { splits } => (0.0, splits),
        LightShadowKind::Spot => (1.0, [0.0; 4]),
        LightShadowKind::Cube { .. } => (2.0, [0.0; 4]),
    };
    [
        [
            s.first_view as f32,
            kind,
            s.settings.depth_bias,
            s.settings.normal_bias,
        ],
        [s.settings.pcf_radius as f32, s.view_count as f32, 0.0, 0.0],
        splits,
    ]
}

/// Instances of one mesh drawn into one shadow view.
pub(super) struct ShadowDraw {
    pub(super) view: u32,
    pub(super) mesh: MeshKey,
    pub(super) first_instance: u32,
    pub(super) count: u32,
}

/// The depth texture array the shadow views render into, one layer each.
pub(super) struct ShadowTargets {
    /// Texels per side (the largest map of the frame).
    pub(super) size: u32,
    pub(super) layers: u32,
    /// The whole array, for sampling.
    pub(super) array_view: wgpu::TextureView,
    /// One view per layer, for rendering.
    pub(super) layer_views: Vec<wgpu::TextureView>,
}

impl ShadowTargets {
    /// A `size`² array of `layers` layers (at least one, so the main pass always has a
    /// texture to bind).
    pub(super) fn new(ctx: &GpuContext, size: u32, layers: u32) -> Self {
        let (size, layers) = (size.max(1), layers.max(1));
        let texture = ctx.device.create_texture(&wgpu::TextureDescriptor {
            label: Some("limner shadow maps"),
            size: wgpu::Extent3d {
                width: size,
                height: size,
                depth_or_array_layers: layers,
            },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: DEPTH_FORMAT,
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::TEXTURE_BINDING,
            view_formats: &[],
        });
        let array_view = texture.create_view(&wgpu::TextureViewDescriptor {
            label: Some("limner shadow maps"),
            dimension: Some(wgpu::TextureViewDimension::D2Array),
            ..Default::default()
        });
        let layer_views = (0..layers)
            .map(|layer| {
                texture.create_view(&wgpu::TextureViewDescriptor {
                    label: Some("limner shadow map layer"),
                    dimension: Some(wgpu::TextureViewDimension::D2),
                    base_array_layer: layer,
                    array_layer_count: Some(1),
                    ..Default::default()
                })
            })
            .collect();
        Self {
            size,
            layers,
            array_view,
            layer_views,
        }
    }

    /// Whether these targets hold the frame's views.
    pub(super) fn fits(&self, views: &ShadowViews) -> bool {
        let size = views.views.iter().map(|v| v.size).max().unwrap_or(1);
        self.size == size && self.layers == (views.views.len() as u32).max(1)
    }
}

/// The comparison sampler: nearest texel, "lit where the point's depth ≤ the map's".
pub(super) fn comparison_sampler(ctx: &GpuContext) -> wgpu::Sampler {
    ctx.device.create_sampler(&wgpu::SamplerDescriptor {
        label: Some("limner shadow comparison"),
        compare: Some(wgpu::CompareFunction::LessEqual),
        ..Default::default()
    })
}

/// The depth-only pipeline of the shadow passes: both faces drawn, depth "less".
pub(super) fn pipeline(
    ctx: &GpuContext,
    shader: &wgpu::ShaderModule,
    layout: &wgpu::BindGroupLayout,
) -> wgpu::RenderPipeline {
    let layout = ctx
        .device
        .create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("limner shadow"),
            bind_group_layouts: &[Some(layout)],
            immediate_size: 0,
        });
    ctx.device
        .create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some("limner shadow"),
            layout: Some(&layout),
            vertex: wgpu::VertexState {
                module: shader,
                entry_point: Some("vs_shadow"),
                compilation_options: Default::default(),
                buffers: &[Some(vertex_layout())],
            },
            primitive: wgpu::PrimitiveState {
                topology: wgpu::PrimitiveTopology::TriangleList,
                cull_mode: None,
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
            fragment: None,
            multiview_mask: None,
            cache: None,
        })
}

/// The bind group layout of the shadow passes: the instances and the shadow views (the
/// frame group's bindings 2 and 4, without the shadow maps they render into).
pub(super) fn pass_layout(ctx: &GpuContext) -> wgpu::BindGroupLayout {
    let entry = |binding, ty| wgpu::BindGroupLayoutEntry {
        binding,
        visibility: wgpu::ShaderStages::VERTEX,
        ty: wgpu::BindingType::Buffer {
            ty,
            has_dynamic_offset: false,
            min_binding_size: None,
        },
        count: None,
    };
    ctx.device
        .create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("limner shadow pass"),
            entries: &[
                entry(2, wgpu::BufferBindingType::Storage { read_only: true }),
                entry(4, wgpu::BufferBindingType::Uniform),
            ],
        })
}

/// Bytes of the query results: the occlusion counts, then (at an aligned offset) the
/// begin and end timestamps, 8 bytes each.
const OCCLUSION_BYTES: u64 = MAX_SHADOW_VIEWS as u64 * wgpu::QUERY_SIZE as u64;
const RESULT_BYTES: u64 = OCCLUSION_BYTES * 3;
const _: () = assert!(OCCLUSION_BYTES.is_multiple_of(wgpu::QUERY_RESOLVE_BUFFER_ALIGNMENT));

/// The shadow passes' queries and the buffers their results come back in, made once and
/// used by every frame (sized for [`MAX_SHADOW_VIEWS`]).
pub(super) struct ShadowQueries {
    /// One occlusion query per view; `None` on wgpu's GL backend, whose occlusion queries
    /// only say whether any sample passed.
    occlusion: Option<wgpu::QuerySet>,
    /// Two timestamps per view (begin, end of its pass); `None` without `TIMESTAMP_QUERY`.
    timestamps: Option<wgpu::QuerySet>,
    /// Nanoseconds per timestamp tick.
    period_ns: f64,
    resolve: wgpu::Buffer,
    readback: wgpu::Buffer,
    /// Views the last frame's passes measured (0: nothing to read back).
    recorded: usize,
    /// The CPU time recording each of those passes, nanoseconds.
    encode_ns: Vec<u64>,
}

impl ShadowQueries {
    pub(super) fn new(ctx: &GpuContext) -> Self {
        let set = |ty, count, label| {
            ctx.device.create_query_set(&wgpu::QuerySetDescriptor {
                label: Some(label),
                ty,
                count,
            })
        };
        let n = MAX_SHADOW_VIEWS as u32;
        let occlusion = (ctx.info.backend != wgpu::Backend::Gl)
            .then(|| set(wgpu::QueryType::Occlusion, n, "limner shadow texels"));
        let timestamps = ctx
            .device
            .features()
            .contains(wgpu::Features::TIMESTAMP_QUERY)
            .then(|| set(wgpu::QueryType::Timestamp, 2 * n, "limner shadow times"));
        let buffer = |usage, label| {
            ctx.device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(label),
                size: RESULT_BYTES,
                usage,
                mapped_at_creation: false,
            })
        };
        Self {
            occlusion,
            timestamps,
            period_ns: f64::from(ctx.queue.get_timestamp_period()),
            resolve: buffer(
                wgpu::BufferUsages::QUERY_RESOLVE | wgpu::BufferUsages::COPY_SRC,
                "limner shadow queries",
            ),
            readback: buffer(
                wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
                "limner shadow queries readback",
            ),
            recorded: 0,
            encode_ns: Vec::with_capacity(MAX_SHADOW_VIEWS),
        }
    }

    /// Whether the passes are timed by the device.
    pub(super) fn timing(&self) -> ShadowTiming {
        match self.timestamps {
            Some(_) => ShadowTiming::DeviceTimestamps,
            None => ShadowTiming::Encoding,
        }
    }

    /// Resolves the queries of the `views` passes just recorded and copies them into the
    /// readback buffer.
    fn resolve(&mut self, encoder: &mut wgpu::CommandEncoder, views: usize) {
        self.recorded = views;
        if views == 0 {
            return;
        }
        let n = views as u32;
        if let Some(set) = &self.occlusion {
            encoder.resolve_query_set(set, 0..n, &self.resolve, 0);
        }
        if let Some(set) = &self.timestamps {
            encoder.resolve_query_set(set, 0..2 * n, &self.resolve, OCCLUSION_BYTES);
        }
        encoder.copy_buffer_to_buffer(&self.resolve, 0, &self.readback, 0, RESULT_BYTES);
    }

    /// The readback buffer to map with the frame's, if the last frame measured any pass.
    pub(super) fn pending(&self) -> Option<&wgpu::Buffer> {
        (self.recorded > 0).then_some(&self.readback)
    }

    /// Reads the mapped results into `views` (one entry per pass, triangles and preparing
    /// time already filled in) and unmaps the buffer.
    pub(super) fn read(&mut self, views: &mut [DeviceShadowView]) -> Result<(), String> {
        let recorded = std::mem::take(&mut self.recorded);
        let result = self.readback.get_mapped_range(..).map(|bytes| {
            let value = |i: usize| {
                let mut le = [0u8; 8];
                le.copy_from_slice(&bytes[8 * i..8 * i + 8]);
                u64::from_le_bytes(le)
            };
            let timing = self.timing();
            for (v, view) in views.iter_mut().enumerate().take(recorded) {
                view.fragments_passed = self.occlusion.as_ref().map(|_| value(v));
                view.timing = timing;
                view.pass_ns = match timing {
                    ShadowTiming::DeviceTimestamps => {
                        let at = MAX_SHADOW_VIEWS + 2 * v;
                        let ticks = value(at + 1).saturating_sub(value(at));
                        (ticks as f64 * self.period_ns) as u64
                    }
                    _ => self.encode_ns.get(v).copied().unwrap_or(0),
                };
            }
        });
        self.readback.unmap();
        result.map_err(|e| e.to_string())
    }
}

/// Records one depth-only pass per shadow view, each measured by `queries`.
pub(super) fn record_passes(
    encoder: &mut wgpu::CommandEncoder,
    state: &super::GpuState,
    views: &[u32],
    queries: &mut ShadowQueries,
) {
    queries.encode_ns.clear();
    let (Some(targets), Some(group)) = (state.shadow_targets.as_ref(), state.shadow_group.as_ref())
    else {
        queries.resolve(encoder, 0);
        return;
    };
    for (v, &size) in views.iter().enumerate() {
        let start = std::time::Instant::now();
        let timestamp_writes =
            queries
                .timestamps
                .as_ref()
                .map(|query_set| wgpu::RenderPassTimestampWrites {
                    query_set,
                    beginning_of_pass_write_index: Some(2 * v as u32),
                    end_of_pass_write_index: Some(2 * v as u32 + 1),
                });
        let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("limner shadow pass"),
            color_attachments: &[],
            depth_stencil_attachment: Some(super::cleared_depth(&targets.layer_views[v])),
            timestamp_writes,
            occlusion_query_set: queries.occlusion.as_ref(),
            multiview_mask: None,
        });
        pass.set_viewport(0.0, 0.0, size as f32, size as f32, 0.0, 1.0);
        pass.set_scissor_rect(0, 0, size, size);
        pass.set_pipeline(&state.shadow_pipeline);
        pass.set_bind_group(0, group, &[]);
        if queries.occlusion.is_some() {
            pass.begin_occlusion_query(v as u32);
        }
        for draw in state.shadow_draws.iter().filter(|d| d.view as usize == v) {
            let Some(mesh) = state.meshes.get(&draw.mesh) else {
                continue;
            };
            if mesh.index_count == 0 {
                continue;
            }
            pass.set_vertex_buffer(0, mesh.vertices.slice(..));
            pass.set_index_buffer(mesh.indices.slice(..), wgpu::IndexFormat::Uint32);
            pass.draw_indexed(
                0..mesh.index_count,
                0,
                draw.first_instance..draw.first_instance + draw.count,
            );
        }
        if queries.occlusion.is_some() {
            pass.end_occlusion_query();
        }
        drop(pass);
        queries.encode_ns.push(start.elapsed().as_nanos() as u64);
    }
    queries.resolve(encoder, views.len());
}
