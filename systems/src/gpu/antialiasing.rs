//! The GPU backend's anti-aliasing: 4× multisampled color and depth attachments (the color
//! resolved by the render pass into a one-sample target, the depth by a small pass that keeps
//! each pixel's nearest sample, as the CPU backend does), and supersampling's larger
//! targets, box-filtered into the frame-sized ones (`resolve.wgsl`). Shadow passes stay
//! one-sample.

use super::DEPTH_FORMAT;
use super::context::GpuContext;

/// The extra targets of one frame size under anti-aliasing.
pub(super) struct AaTargets {
    /// The 4-sample color and depth attachments (multisampling).
    pub(super) ms: Option<(wgpu::TextureView, wgpu::TextureView)>,
    /// The one-sample color and depth at N× size (supersampling).
    pub(super) big: Option<(wgpu::TextureView, wgpu::TextureView)>,
    /// Reads the multisampled depth.
    pub(super) depth_group: Option<wgpu::BindGroup>,
    /// Reads the supersampled color and depth.
    pub(super) downsample_group: Option<wgpu::BindGroup>,
}

/// The two resolve pipelines for one color format.
pub(super) struct Resolve {
    module: wgpu::ShaderModule,
    depth_pipeline: wgpu::RenderPipeline,
    downsample: Option<(wgpu::TextureFormat, wgpu::RenderPipeline)>,
}

fn depth_state() -> wgpu::DepthStencilState {
    wgpu::DepthStencilState {
        format: DEPTH_FORMAT,
        depth_write_enabled: Some(true),
        depth_compare: Some(wgpu::CompareFunction::Always),
        stencil: Default::default(),
        bias: Default::default(),
    }
}

fn pipeline(
    ctx: &GpuContext,
    module: &wgpu::ShaderModule,
    entry: &str,
    color: Option<wgpu::TextureFormat>,
) -> wgpu::RenderPipeline {
    let entries = (module, "vs_full", entry);
    super::full_screen::pipeline(
        ctx,
        "limner resolve",
        entries,
        None,
        color,
        Some(depth_state()),
    )
}

impl Resolve {
    pub(super) fn new(ctx: &GpuContext) -> Self {
        let module = super::full_screen::depth_passes(ctx);
        let depth_pipeline = pipeline(ctx, &module, "fs_depth_resolve", None);
        Self {
            module,
            depth_pipeline,
            downsample: None,
        }
    }

    fn downsample(
        &mut self,
        ctx: &GpuContext,
        format: wgpu::TextureFormat,
    ) -> &wgpu::RenderPipeline {
        if self.downsample.as_ref().is_none_or(|(f, _)| *f != format) {
            let p = pipeline(ctx, &self.module, "fs_downsample", Some(format));
            self.downsample = Some((format, p));
        }
        &self.downsample.as_ref().expect("just made").1
    }

    /// Makes the extra targets for a frame of `width × height` rendered with `samples` per
    /// pixel at `n`× size.
    pub(super) fn targets(
        &mut self,
        ctx: &GpuContext,
        color_format: wgpu::TextureFormat,
        (width, height): (u32, u32),
        samples: u32,
        n: u32,
    ) -> AaTargets {
        let texture = |format, samples, label, usage| {
            let size = (width * n, height * n);
            ctx.render_target(label, format, size, samples, usage)
                .create_view(&Default::default())
        };
        let read = wgpu::TextureUsages::TEXTURE_BINDING;
        let ms = (samples > 1).then(|| {
            (
                // Resolved by the pass, never bound: a multisampled target that may also be
                // bound is not rendered to by wgpu's OpenGL backend (gfx-rs/wgpu#6084).
                texture(
                    color_format,
                    samples,
                    "limner color (multisampled)",
                    wgpu::TextureUsages::empty(),
                ),
                texture(DEPTH_FORMAT, samples, "limner depth (multisampled)", read),
            )
        });
        let big = (n > 1).then(|| {
            (
                texture(color_format, 1, "limner color (supersampled)", read),
                texture(DEPTH_FORMAT, 1, "limner depth (supersampled)", read),
            )
        });
        let depth_group = ms.as_ref().map(|(_, depth)| {
            ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("limner depth resolve"),
                layout: &self.depth_pipeline.get_bind_group_layout(0),
                entries: &[wgpu::BindGroupEntry {
                    binding: 0,
                    resource: wgpu::BindingResource::TextureView(depth),
                }],
            })
        });
        let downsample_group = big.as_ref().map(|(color, depth)| {
            let params = ctx.device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("limner downsample"),
                size: 16,
                usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            });
            ctx.queue
                .write_buffer(&params, 0, bytemuck::cast_slice(&[n, 0, 0, 0]));
            let layout = self.downsample(ctx, color_format).get_bind_group_layout(0);
            ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("limner downsample"),
                layout: &layout,
                entries: &[
                    wgpu::BindGroupEntry {
                        binding: 1,
                        resource: wgpu::BindingResource::TextureView(color),
                    },
                    wgpu::BindGroupEntry {
                        binding: 2,
                        resource: wgpu::BindingResource::TextureView(depth),
                    },
                    wgpu::BindGroupEntry {
                        binding: 3,
                        resource: params.as_entire_binding(),
                    },
                ],
            })
        });
        AaTargets {
            ms,
            big,
            depth_group,
            downsample_group,
        }
    }

    /// Records the resolves after the main pass: the multisampled depth into `depth_out` (the
    /// supersampled depth, or the frame's), then the supersampled color and depth into the
    /// frame's targets.
    pub(super) fn record(
        &mut self,
        ctx: &GpuContext,
        encoder: &mut wgpu::CommandEncoder,
        aa: &AaTargets,
        color_format: wgpu::TextureFormat,
        (color, depth): (&wgpu::TextureView, &wgpu::TextureView),
    ) {
        if let Some(group) = &aa.depth_group {
            let out = aa.big.as_ref().map_or(depth, |(_, d)| d);
            let pass = (&self.depth_pipeline, group);
            super::full_screen::record(encoder, "limner depth resolve", pass, None, Some(out));
        }
        if let Some(group) = &aa.downsample_group {
            let pass = (self.downsample(ctx, color_format), group);
            super::full_screen::record(
                encoder,
                "limner downsample",
                pass,
                Some(color),
                Some(depth),
            );
        }
    }
}
