//! Image-based lighting on the GPU: the CPU's prefiltered tables
//! ([`crate::lighting::ibl`]: specular levels, then the BRDF table) in one storage buffer,
//! uploaded when the environment's map changes, and a uniform with the level table, the
//! harmonics and the frame's settings; `shader.wgsl` evaluates the same lookups. The
//! background is a full-screen triangle drawn first, depth untouched.

use super::{DEPTH_FORMAT, GpuContext};
use crate::lighting::ibl::{
    self, EnvironmentLighting, LUT_SIZE, PrefilteredEnvironment, SPECULAR_LEVELS,
};
use bytemuck::{Pod, Zeroable};
use glam::{Mat4, Vec3};
use limner_engine::Viewport;
use std::sync::Arc;

/// `shader.wgsl`'s `EnvironmentUniform`.
#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
pub(super) struct GpuEnvironment {
    /// Per specular level: width, height, first texel, unused.
    levels: [[u32; 4]; SPECULAR_LEVELS],
    /// x: the BRDF table's first texel.
    lut: [u32; 4],
    sh: [[f32; 4]; 9],
    /// x: intensity, y: 1 when lit by an environment, z: 1 when drawn as the background.
    params: [f32; 4],
    /// The metallic-roughness model's ambient light (`LightingInputs::pbr_ambient`).
    pbr_ambient: [f32; 4],
    /// x, y, width, height of the viewport (the background's rays).
    viewport: [f32; 4],
    inverse_view_proj: [[f32; 4]; 4],
}

/// The environment's buffers.
pub(super) struct EnvironmentBuffers {
    pub(super) uniform: wgpu::Buffer,
    pub(super) texels: wgpu::Buffer,
    /// The tables uploaded (`None`: the one-texel placeholder).
    uploaded: Option<Arc<PrefilteredEnvironment>>,
    /// Where the BRDF table starts in `texels`.
    lut_offset: u32,
    /// The background pipeline and the color format it was built for.
    background: Option<(wgpu::TextureFormat, wgpu::RenderPipeline)>,
    layout: wgpu::PipelineLayout,
}

impl EnvironmentBuffers {
    pub(super) fn new(ctx: &GpuContext, frame_layout: &wgpu::BindGroupLayout) -> Self {
        let uniform = ctx.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("limner environment uniform"),
            size: std::mem::size_of::<GpuEnvironment>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let layout = ctx
            .device
            .create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
                label: Some("limner background"),
                bind_group_layouts: &[Some(frame_layout)],
                immediate_size: 0,
            });
        Self {
            uniform,
            texels: placeholder(ctx),
            uploaded: None,
            lut_offset: 0,
            background: None,
            layout,
        }
    }

    /// Uploads the frame's tables if they changed and writes the uniform; returns whether
    /// the texel buffer was remade (the frame's bind group must be too).
    pub(super) fn prepare(
        &mut self,
        ctx: &GpuContext,
        env: Option<&EnvironmentLighting>,
        pbr_ambient: Vec3,
        view_projection: Mat4,
        viewport: Viewport,
    ) -> bool {
        let mut remade = false;
        let wanted = env.map(|e| &e.map);
        let same = match (&self.uploaded, wanted) {
            (None, None) => true,
            (Some(a), Some(b)) => Arc::ptr_eq(a, b),
            _ => false,
        };
        if !same {
            remade = true;
            match wanted {
                None => {
                    self.texels = placeholder(ctx);
                    self.uploaded = None;
                }
                Some(map) => {
                    let lut = ibl::brdf_lut();
                    let mut data: Vec<[f32; 4]> = Vec::with_capacity(map.texels.len() + lut.len());
                    data.extend(map.texels.iter().map(|t| t.to_array()));
                    self.lut_offset = data.len() as u32;
                    data.extend(lut.iter().map(|&[a, b]| [a, b, 0.0, 0.0]));
                    self.texels = ctx.device.create_buffer(&wgpu::BufferDescriptor {
                        label: Some("limner environment texels"),
                        size: (data.len() * 16) as u64,
                        usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST,
                        mapped_at_creation: false,
                    });
                    ctx.queue
                        .write_buffer(&self.texels, 0, bytemuck::cast_slice(&data));
                    self.uploaded = Some(map.clone());
                }
            }
        }
        let mut uniform = GpuEnvironment::zeroed();
        if let Some(env) = env {
            for (out, level) in uniform.levels.iter_mut().zip(&env.map.levels) {
                *out = [level.width, level.height, level.offset, 0];
            }
            uniform.lut = [self.lut_offset, LUT_SIZE as u32, 0, 0];
            for (out, c) in uniform.sh.iter_mut().zip(&env.map.sh) {
                *out = c.extend(0.0).to_array();
            }
            uniform.params = [env.intensity, 1.0, f32::from(u8::from(env.background)), 0.0];
        }
        uniform.pbr_ambient = pbr_ambient.extend(0.0).to_array();
        uniform.viewport = [
            viewport.x as f32,
            viewport.y as f32,
            viewport.width as f32,
            viewport.height as f32,
        ];
        uniform.inverse_view_proj = view_projection.inverse().to_cols_array_2d();
        ctx.queue
            .write_buffer(&self.uniform, 0, bytemuck::bytes_of(&uniform));
        remade
    }

    /// The background pipeline last built.
    pub(super) fn background(&self) -> Option<&wgpu::RenderPipeline> {
        self.background.as_ref().map(|(_, p)| p)
    }

    /// The background pipeline for `format` (built on first use and for a new format).
    pub(super) fn background_pipeline(
        &mut self,
        ctx: &GpuContext,
        shader: &wgpu::ShaderModule,
        format: wgpu::TextureFormat,
    ) -> &wgpu::RenderPipeline {
        if self.background.as_ref().is_none_or(|(f, _)| *f != format) {
            let pipeline = ctx
                .device
                .create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                    label: Some("limner background"),
                    layout: Some(&self.layout),
                    vertex: wgpu::VertexState {
                        module: shader,
                        entry_point: Some("vs_background"),
                        compilation_options: Default::default(),
                        buffers: &[],
                    },
                    primitive: Default::default(),
                    // Behind everything, and leaves the depth buffer cleared (as on the CPU).
                    depth_stencil: Some(wgpu::DepthStencilState {
                        format: DEPTH_FORMAT,
                        depth_write_enabled: Some(false),
                        depth_compare: Some(wgpu::CompareFunction::Always),
                        stencil: Default::default(),
                        bias: Default::default(),
                    }),
                    multisample: Default::default(),
                    fragment: Some(wgpu::FragmentState {
                        module: shader,
                        entry_point: Some("fs_background"),
                        compilation_options: Default::default(),
                        targets: &[Some(wgpu::ColorTargetState {
                            format,
                            blend: None,
                            write_mask: wgpu::ColorWrites::ALL,
                        })],
                    }),
                    multiview_mask: None,
                    cache: None,
                });
            self.background = Some((format, pipeline));
        }
        &self.background.as_ref().expect("built above").1
    }
}

/// A one-texel buffer bound when there is no environment (a binding cannot be empty).
fn placeholder(ctx: &GpuContext) -> wgpu::Buffer {
    ctx.device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("limner environment placeholder"),
        size: 16,
        usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    })
}
