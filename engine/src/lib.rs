//! limner's data model and frame schedule: components, assets, resources, the stage
//! `SystemSet`s and the [`App`]. No stage algorithms live here (they are in `limner-systems`).

// Every `unsafe` block states why it is sound; inside an `unsafe fn` each operation still
// needs its own block (and reason).
#![deny(unsafe_op_in_unsafe_fn)]
#![deny(clippy::undocumented_unsafe_blocks)]
#![warn(missing_docs)]

pub mod animation;
pub mod antialiasing;
pub mod app;
pub mod assets;
pub mod authoring;
pub mod camera;
pub mod color;
pub mod easing;
pub mod environment;
pub mod error;
pub mod fog;
pub mod frame;
pub mod geometry;
pub mod light;
pub mod limits;
pub mod material;
pub mod mesh;
pub mod mipmap;
pub mod morph;
pub mod pipeline;
pub mod profiler;
pub mod stage;
pub mod texture;
pub mod threads;
pub mod time;
pub mod tone_mapping;
pub mod tracks;
pub mod transform;

pub use animation::{
    AnimationClip, AnimationPlayer, Channel, ChannelValue, Interpolation, Keyframes, Skin,
    SkinnedMesh,
};
pub use antialiasing::Antialiasing;
pub use app::{App, Plugin, SystemExecution};
pub use assets::{Assets, Handle};
pub use camera::{Camera, CameraTarget, Projection, Viewport};
pub use color::{hsv_to_rgb, rgb_to_hsv};
pub use easing::Ease;
pub use environment::{Environment, EnvironmentMap};
pub use error::{LimnerError, Result};
pub use fog::{Fog, FogFalloff};
pub use frame::{Frame, GifWriter, OutputEncoding, RedrawRow, RedrawRows, RenderTarget};
pub use light::{AmbientLight, Light, LightKind, ShadowSettings};
pub use material::{
    AlphaMode, Material, MeshMaterial, ShadingModel, SpecularModel, TextureSlot, UvTransform,
};
pub use mesh::{Aabb, BoundingSphere, Mesh, Mesh3d, SkinWeights, Topology, WorldBounds};
pub use mipmap::MipLevel;
pub use morph::{MorphTarget, MorphTargets, MorphWeights};
pub use profiler::{FrameStats, ProfileSummary, Profiler, StageSystemsExt, Summary};
pub use stage::{BuiltIn, FrameSchedule, Stage};
pub use texture::{
    ColorSpace, FilterMode, MipmapMode, Sampler, Texture, TextureFiltering, WrapMode,
};
pub use threads::WorkerPool;
pub use time::Time;
pub use tone_mapping::{ToneMapper, ToneMapping};
pub use tracks::{
    Animatable, Animator, Clip, FollowPath, Interp, Layer, LookAt, Property, Repeat, Track,
};
pub use transform::{GlobalTransform, Transform};

/// Everything a scene needs, in one import.
pub mod prelude {
    pub use crate::{
        AlphaMode, AmbientLight, AnimationClip, AnimationPlayer, App, Assets, Camera, CameraTarget,
        ColorSpace, Environment, EnvironmentMap, FilterMode, Fog, FogFalloff, Frame,
        GlobalTransform, Handle, Light, LightKind, LimnerError, Material, Mesh, Mesh3d,
        MeshMaterial, OutputEncoding, Plugin, Projection, RenderTarget, Sampler, ShadingModel,
        ShadowSettings, SpecularModel, Stage, StageSystemsExt, SystemExecution, Texture, Time,
        ToneMapper, ToneMapping, Transform, Viewport, WrapMode,
    };
    pub use crate::{
        Animator, Clip, Ease, FollowPath, Interp, Layer, LookAt, MorphTarget, MorphWeights, Repeat,
        Track,
    };
    pub use crate::{MipmapMode, TextureFiltering};
    pub use bevy_ecs::prelude::{
        ChildOf, Children, Commands, Component, Entity, Query, Res, ResMut, Resource, With, Without,
    };
    pub use glam::{EulerRot, Quat, Vec2, Vec3, Vec4};
}
