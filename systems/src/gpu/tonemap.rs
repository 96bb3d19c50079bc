//! Output's exposure and tone curve on the GPU ([`ToneMapping`]). Tone mapping is not
//! linear, so it must follow the blend of transparent surfaces, as on the CPU: while a
//! `ToneMapping` that changes anything is set, the frame's pass draws into a linear
//! `Rgba16Float` target ([`HdrTarget`], one per size of [`super::Targets`]), and a
//! full-screen pass (`tonemap.wgsl`) writes the exposed, tone-mapped color into the usual
//! 8-bit target, which the hardware sRGB-encodes and `read_back` copies as before. Without
//! one, nothing of this runs and the frame draws straight into the 8-bit target.
//!
//! Half floats hold 11 significant bits: after the curve and the 8-bit encode, a channel
//! can differ from the CPU's (which keeps `f32` throughout) by one step where it falls on
//! a rounding boundary.

use super::GpuContext;
use limner_engine::{ToneMapper, ToneMapping};

/// The format the frame is drawn in while tone mapping.
pub(super) const HDR_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba16Float;

/// The full-screen pass: its shader, layout, uniform and pipeline (one, for the current
/// output format).
pub(super) struct TonePass {
    shader: wgpu::ShaderModule,
    layout: wgpu::BindGroupLayout,
    pipeline_layout: wgpu::PipelineLayout,
    uniform: wgpu::Buffer,
    pipeline: Option<(wgpu::TextureFormat, wgpu::RenderPipeline)>,
    /// This frame tone maps.
    pub(super) active: bool,
}

/// A frame-sized linear target and the bind group that reads it.
pub(super) struct HdrTarget {
    /// Where the frame's pass draws.
    pub(super) view: wgpu::TextureView,
    group: wgpu::BindGroup,
}

/// The shader's operator index (`Tone.params.x` in `tonemap.wgsl`).
fn operator_constant(op: ToneMapper) -> f32 {
    match op {
        ToneMapper::None => 0.0,
        ToneMapper::Reinhard => 1.0,
        ToneMapper::Aces => 2.0,
        ToneMapper::Neutral => 3.0,
    }
}

impl TonePass {
    pub(super) fn new(ctx: &GpuContext) -> Self {
        let device = &ctx.device;
        let shader = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("limner tone mapping"),
            source: wgpu::ShaderSource::Wgsl(include_str!("tonemap.wgsl").into()),
        });
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("limner tone mapping"),
            entries: &[
                wgpu::BindGroupLayoutEntry {
                    binding: 0,
                    visibility: wgpu::ShaderStages::FRAGMENT,
                    ty: wgpu::BindingType::Texture {
                        sample_type: wgpu::TextureSampleType::Float { filterable: false },
                        view_dimension: wgpu::TextureViewDimension::D2,
                        multisampled: false,
                    },
                    count: None,
                },
                wgpu::BindGroupLayoutEntry {
                    binding: 1,
                    visibility: wgpu::ShaderStages::FRAGMENT,
                    ty: wgpu::BindingType::Buffer {
                        ty: wgpu::BufferBindingType::Uniform,
                        has_dynamic_offset: false,
                        min_binding_size: None,
                    },
                    count: None,
                },
            ],
        });
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("limner tone mapping"),
            bind_group_layouts: &[Some(&layout)],
            immediate_size: 0,
        });
        let uniform = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("limner tone mapping"),
            size: 16,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        Self {
            shader,
            layout,
            pipeline_layout,
            uniform,
            pipeline: None,
            active: false,
        }
    }

    /// Sets up this frame: active when `tone` changes anything, its parameters written and
    /// its pipeline made for `output` (the 8-bit target's format).
    pub(super) fn prepare(
        &mut self,
        ctx: &GpuContext,
        tone: Option<ToneMapping>,
        output: wgpu::TextureFormat,
    ) {
        let tone = tone.filter(|t| !t.is_identity());
        self.active = tone.is_some();
        let Some(tone) = tone else {
            return;
        };
        let params = [operator_constant(tone.operator()), tone.scale(), 0.0, 0.0];
        ctx.queue
            .write_buffer(&self.uniform, 0, bytemuck::cast_slice(&params));
        if self.pipeline.as_ref().is_some_and(|(f, _)| *f == output) {
            return;
        }
        let pipeline = super::full_screen::pipeline(
            ctx,
            "limner tone mapping",
            (&self.shader, "vs_tonemap", "fs_tonemap"),
            Some(&self.pipeline_layout),
            Some(output),
            None,
        );
        self.pipeline = Some((output, pipeline));
    }

    /// A linear target of `width × height` that this pass reads.
    pub(super) fn target(&self, ctx: &GpuContext, width: u32, height: u32) -> HdrTarget {
        let texture = ctx.render_target(
            "limner hdr color",
            HDR_FORMAT,
            (width, height),
            1,
            wgpu::TextureUsages::TEXTURE_BINDING,
        );
        let view = texture.create_view(&Default::default());
        let group = ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("limner tone mapping"),
            layout: &self.layout,
            entries: &[
                wgpu::BindGroupEntry {
                    binding: 0,
                    resource: wgpu::BindingResource::TextureView(&view),
                },
                wgpu::BindGroupEntry {
                    binding: 1,
                    resource: self.uniform.as_entire_binding(),
                },
            ],
        });
        HdrTarget { view, group }
    }

    /// Records the full-screen pass from `hdr` into `output`.
    pub(super) fn record(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        hdr: &HdrTarget,
        output: &wgpu::TextureView,
    ) {
        let Some((_, pipeline)) = &self.pipeline else {
            return;
        };
        let pass = (pipeline, &hdr.group);
        super::full_screen::record(encoder, "limner tone mapping", pass, Some(output), None);
    }
}
