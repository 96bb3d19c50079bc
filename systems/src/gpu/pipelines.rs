//! Render pipelines, one per variant ([`PipelineKey`]) and cached: the shader is specialized
//! with WGSL override constants for the material kind, alpha mode and topology, so that the
//! branches not taken fold away.

use super::DEPTH_FORMAT;
use super::materials::{alpha_constant, shading_constant, specular_constant};
use super::meshes::vertex_layout;
use limner_engine::{AlphaMode, Material, Topology};

/// A pipeline variant: primitive type, culling and winding, and the material kind, texture
/// and alpha mode its shader is specialized for.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub(super) struct PipelineKey {
    /// 0 triangles, 1 lines, 2 points, 3 lines wider than a pixel (drawn as triangles
    /// the vertex shader expands in screen space).
    topology: u8,
    /// Triangles only: no back-face culling.
    double_sided: bool,
    /// Triangles only: the world matrix mirrors, so front faces wind clockwise.
    mirrored: bool,
    /// The shader's `SHADING` constant (0 flat, 1 Gouraud, 2 Phong, 3 unlit,
    /// 4 metallic-roughness).
    shading: u32,
    /// The shader's `SPECULAR` constant (0 Phong, 1 Blinn-Phong).
    specular: u32,
    /// The shader's `TEXTURED` constant: a base color texture is bound.
    textured: bool,
    /// The shader's `ALPHA_MODE` constant (0 opaque, 1 mask, 2 blend); blended pipelines
    /// also blend and keep the depth buffer unwritten.
    alpha: u32,
}

impl PipelineKey {
    /// The variant drawing `material` on a mesh of `topology` under a world matrix that
    /// mirrors or not; `textured` says whether the base color texture is bound.
    pub(super) fn new(
        material: &Material,
        (topology, wide): (Topology, bool),
        mirrored: bool,
        textured: bool,
    ) -> Self {
        let triangles = topology == Topology::Triangles;
        Self {
            topology: match topology {
                Topology::Triangles => 0,
                Topology::Lines if wide => 3,
                Topology::Lines => 1,
                Topology::Points => 2,
            },
            double_sided: triangles && material.double_sided,
            mirrored: triangles && mirrored,
            shading: shading_constant(material.shading),
            specular: specular_constant(material.specular_model),
            textured,
            alpha: alpha_constant(material.alpha_mode),
        }
    }

    /// Whether draws of this variant blend (and are therefore drawn last, back to front).
    pub(super) fn blends(&self) -> bool {
        self.alpha == alpha_constant(AlphaMode::Blend)
    }
}

/// What every pipeline shares.
pub(super) struct PipelineInputs<'a> {
    /// The device.
    pub(super) device: &'a wgpu::Device,
    /// `shader.wgsl`.
    pub(super) shader: &'a wgpu::ShaderModule,
    /// Frame and material bind group layouts.
    pub(super) layout: &'a wgpu::PipelineLayout,
    /// The color target's format.
    pub(super) color_format: wgpu::TextureFormat,
    /// Samples per pixel of the color and depth attachments.
    pub(super) samples: u32,
}

/// Builds the pipeline for `key`.
pub(super) fn create(inputs: &PipelineInputs, key: PipelineKey) -> wgpu::RenderPipeline {
    let constants = [
        ("SHADING", f64::from(key.shading)),
        ("SPECULAR", f64::from(key.specular)),
        ("TEXTURED", f64::from(u8::from(key.textured))),
        ("ALPHA_MODE", f64::from(key.alpha)),
        ("WIDE_LINES", f64::from(u8::from(key.topology == 3))),
    ];
    let options = wgpu::PipelineCompilationOptions {
        constants: &constants,
        ..Default::default()
    };
    let blend = key.blends();
    let topology = match key.topology {
        0 | 3 => wgpu::PrimitiveTopology::TriangleList,
        1 => wgpu::PrimitiveTopology::LineList,
        _ => wgpu::PrimitiveTopology::PointList,
    };
    inputs
        .device
        .create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some("limner draw"),
            layout: Some(inputs.layout),
            vertex: wgpu::VertexState {
                module: inputs.shader,
                entry_point: Some("vs_main"),
                compilation_options: options.clone(),
                buffers: &[Some(vertex_layout())],
            },
            primitive: wgpu::PrimitiveState {
                topology,
                // A mirroring world matrix reverses the winding (as on the CPU).
                front_face: if key.mirrored {
                    wgpu::FrontFace::Cw
                } else {
                    wgpu::FrontFace::Ccw
                },
                cull_mode: if key.double_sided || key.topology != 0 {
                    None
                } else {
                    Some(wgpu::Face::Back)
                },
                ..Default::default()
            },
            depth_stencil: Some(wgpu::DepthStencilState {
                format: DEPTH_FORMAT,
                // Blended surfaces are depth-tested against opaque ones but hide nothing.
                depth_write_enabled: Some(!blend),
                depth_compare: Some(wgpu::CompareFunction::Less),
                stencil: Default::default(),
                bias: Default::default(),
            }),
            multisample: wgpu::MultisampleState {
                count: inputs.samples,
                ..Default::default()
            },
            fragment: Some(wgpu::FragmentState {
                module: inputs.shader,
                entry_point: Some("fs_main"),
                compilation_options: options,
                targets: &[Some(wgpu::ColorTargetState {
                    format: inputs.color_format,
                    // "Over": rgb = src·a + dst·(1 − a), alpha = a + dst.a·(1 − a).
                    blend: blend.then_some(wgpu::BlendState::ALPHA_BLENDING),
                    write_mask: wgpu::ColorWrites::ALL,
                })],
            }),
            multiview_mask: None,
            cache: None,
        })
}
