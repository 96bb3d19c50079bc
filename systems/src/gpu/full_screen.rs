//! Full-screen passes: one triangle from the shader's vertex entry point, its fragment entry
//! point writing every pixel of the pass's targets (the anti-aliasing resolves, tone
//! mapping, the depth bits).

use super::context::GpuContext;

/// The full-screen passes that read depth (`resolve.wgsl`: the anti-aliasing resolves and the
/// depth bits), compiled for `ctx`.
pub(super) fn depth_passes(ctx: &GpuContext) -> wgpu::ShaderModule {
    ctx.device
        .create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("limner depth passes"),
            source: wgpu::ShaderSource::Wgsl(include_str!("resolve.wgsl").into()),
        })
}

/// A full-screen pipeline of `module`'s entry points `(vertex, fragment)`: the layout given
/// or the shader's own, writing a color target of `color` and a depth target as `depth`
/// says (each where given).
pub(super) fn pipeline(
    ctx: &GpuContext,
    label: &str,
    (module, vertex, fragment): (&wgpu::ShaderModule, &str, &str),
    layout: Option<&wgpu::PipelineLayout>,
    color: Option<wgpu::TextureFormat>,
    depth: Option<wgpu::DepthStencilState>,
) -> wgpu::RenderPipeline {
    let targets = [color.map(|format| wgpu::ColorTargetState {
        format,
        blend: None,
        write_mask: wgpu::ColorWrites::ALL,
    })];
    ctx.device
        .create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some(label),
            layout,
            vertex: wgpu::VertexState {
                module,
                entry_point: Some(vertex),
                compilation_options: Default::default(),
                buffers: &[],
            },
            primitive: Default::default(),
            depth_stencil: depth,
            multisample: Default::default(),
            fragment: Some(wgpu::FragmentState {
                module,
                entry_point: Some(fragment),
                compilation_options: Default::default(),
                targets: if color.is_some() { &targets } else { &[] },
            }),
            multiview_mask: None,
            cache: None,
        })
}

/// Records a full-screen pass of `pipeline` reading `group` into the targets given, each
/// cleared first (every pixel is written).
pub(super) fn record(
    encoder: &mut wgpu::CommandEncoder,
    label: &str,
    (pipeline, group): (&wgpu::RenderPipeline, &wgpu::BindGroup),
    color: Option<&wgpu::TextureView>,
    depth: Option<&wgpu::TextureView>,
) {
    let color = color.map(|view| wgpu::RenderPassColorAttachment {
        view,
        depth_slice: None,
        resolve_target: None,
        ops: wgpu::Operations {
            load: wgpu::LoadOp::Clear(wgpu::Color::BLACK),
            store: wgpu::StoreOp::Store,
        },
    });
    let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
        label: Some(label),
        color_attachments: if color.is_some() {
            std::slice::from_ref(&color)
        } else {
            &[]
        },
        depth_stencil_attachment: depth.map(super::cleared_depth),
        timestamp_writes: None,
        occlusion_query_set: None,
        multiview_mask: None,
    });
    pass.set_pipeline(pipeline);
    pass.set_bind_group(0, group, &[]);
    pass.draw(0..3, 0..1);
}
