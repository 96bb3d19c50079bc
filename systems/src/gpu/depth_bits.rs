//! The frame's depth read back where the device cannot copy a depth texture into a buffer
//! (WebGPU's downlevel `DEPTH_TEXTURE_AND_BUFFER_COPIES`, which OpenGL lacks): a full-screen
//! pass writes each depth's bits into an `R32Uint` target of the frame's size
//! (`fs_depth_bits` in `resolve.wgsl`), and that target is copied instead, byte for byte the
//! same.

use super::context::GpuContext;

/// The pass's pipeline (made once, where the device needs it).
pub(super) struct DepthBits {
    pipeline: wgpu::RenderPipeline,
}

/// The bits target of one frame size, and the group that reads the frame's depth.
pub(super) struct DepthBitsTarget {
    pub(super) texture: wgpu::Texture,
    view: wgpu::TextureView,
    group: wgpu::BindGroup,
}

impl DepthBits {
    pub(super) fn new(ctx: &GpuContext) -> Self {
        let module = super::full_screen::depth_passes(ctx);
        let entries = (&module, "vs_full", "fs_depth_bits");
        let format = Some(wgpu::TextureFormat::R32Uint);
        let pipeline =
            super::full_screen::pipeline(ctx, "limner depth bits", entries, None, format, None);
        Self { pipeline }
    }

    /// The bits target for `depth`, a frame-sized depth texture's view.
    pub(super) fn target(
        &self,
        ctx: &GpuContext,
        (width, height): (u32, u32),
        depth: &wgpu::TextureView,
    ) -> DepthBitsTarget {
        let texture = ctx.render_target(
            "limner depth bits",
            wgpu::TextureFormat::R32Uint,
            (width, height),
            1,
            wgpu::TextureUsages::COPY_SRC,
        );
        let group = ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("limner depth bits"),
            layout: &self.pipeline.get_bind_group_layout(0),
            entries: &[wgpu::BindGroupEntry {
                binding: 2,
                resource: wgpu::BindingResource::TextureView(depth),
            }],
        });
        DepthBitsTarget {
            view: texture.create_view(&Default::default()),
            texture,
            group,
        }
    }

    /// Records the pass that writes the frame's depth bits into `target`.
    pub(super) fn record(&self, encoder: &mut wgpu::CommandEncoder, target: &DepthBitsTarget) {
        let pass = (&self.pipeline, &target.group);
        let bits = Some(&target.view);
        super::full_screen::record(encoder, "limner depth bits", pass, bits, None);
    }
}
