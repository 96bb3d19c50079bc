//! limner's pipeline stages as `bevy_ecs` systems, one module per stage (`modeling`,
//! `transform`, `visibility`, `projection`, `raster`, `shading`, `texturing`, `output`).
//! [`CpuPipeline`] adds them all to an `App`; the GPU backend is [`gpu::GpuPipeline`].
//!
//! The stages themselves are crate-private: users add systems of their own to a stage
//! (`StageSystemsExt`) and read the hand-over resources of `limner_engine::pipeline`. What
//! stays public is what a user calls: the book's modeling algorithms and the Modeling
//! components ([`modeling`]), glTF import ([`io`]), planar shadows ([`planar_shadows`]),
//! the rasterization rules on their own ([`scan_conversion`]) and the GPU backend
//! ([`gpu`]). docs/API.md lists it.

// Every `unsafe` block states why it is sound; inside an `unsafe fn` each operation still
// needs its own block (and reason).
#![deny(unsafe_op_in_unsafe_fn)]
#![deny(clippy::undocumented_unsafe_blocks)]
#![warn(missing_docs)]

// The public modules: what users call.
#[cfg(feature = "gpu")]
pub mod gpu;
pub mod io;
pub mod modeling;
pub mod planar_shadows;
pub mod scan_conversion;

// The stages and what they share: crate-private (docs/API.md).
pub(crate) mod blend_order;
pub(crate) mod blending;
pub(crate) mod lane_masks;
pub(crate) mod lighting;
pub(crate) mod morph;
pub(crate) mod output;
pub(crate) mod projection;
pub(crate) mod raster;
pub(crate) mod recycle;
pub(crate) mod sampling;
pub(crate) mod shading;
pub(crate) mod streaming;
pub(crate) mod supersampling;
pub(crate) mod surface;
pub(crate) mod texturing;
pub(crate) mod transform;
pub(crate) mod visibility;

use limner_engine::{App, Plugin, Stage, StageSystemsExt};

/// Rows of the image one parallel work item covers in Shading, Texturing and Output.
pub(crate) const ROWS_PER_TASK: usize = 8;

/// The CPU software pipeline: every stage's systems in their stage.
#[derive(Debug, Clone, Copy, Default)]
pub struct CpuPipeline;

/// The stages every backend shares: Modeling, Transform and Visibility.
pub(crate) fn add_scene_stages(app: &mut App) {
    app.add_builtin_systems(
        Stage::Modeling,
        (
            (
                modeling::spin,
                modeling::orbit,
                modeling::play_animations,
                (modeling::build_models, modeling::live::draw_wireframes).chained(),
            ),
            (
                modeling::tracks::follow_paths,
                modeling::tracks::play_clips,
                modeling::tracks::look_at,
            )
                .chained(),
        )
            .chained(),
    )
    .add_builtin_systems(
        Stage::Transform,
        (
            morph::morph_meshes,
            transform::propagate_transforms,
            transform::skin_meshes,
            planar_shadows::project_planar_shadows,
            transform::update_world_bounds,
        )
            .chained(),
    )
    .add_builtin_systems(
        Stage::Visibility,
        (
            visibility::cull_to_frustum,
            visibility::shadow_views::fit_shadow_views,
        )
            .chained(),
    );
}

impl Plugin for CpuPipeline {
    fn build(&self, app: &mut App) {
        add_scene_stages(app);
        app.world_mut().init_resource::<lighting::LightingInputs>();
        app.add_builtin_systems(
            Stage::Projection,
            (
                projection::project_triangles,
                projection::shadows::project_shadow_casters,
            )
                .chained(),
        )
        .add_builtin_systems(
            Stage::Rasterization,
            (
                raster::rasterize,
                raster::shadow_maps::rasterize_shadow_maps,
            )
                .chained(),
        )
        .add_builtin_systems(
            Stage::Shading,
            (
                lighting::prepare_lighting,
                shading::shade_pixels,
                shading::fog::fog_surfaces,
            )
                .chained(),
        )
        .add_builtin_systems(Stage::Texturing, blending::blend_transparent)
        .add_builtin_systems(Stage::Output, output::encode_frame);
    }
}

/// Helpers for the crate's unit tests.
#[cfg(test)]
pub(crate) mod test_support {
    use bevy_ecs::entity::Entity;
    use glam::{Mat4, Vec3, Vec4};
    use limner_engine::camera::Viewport;
    use limner_engine::pipeline::View;

    /// A view with only the fields shading and sorting read: eye, forward, projection kind.
    pub fn view(eye: Vec3, forward: Vec3, orthographic: bool) -> View {
        View {
            camera: Entity::PLACEHOLDER,
            view: Mat4::IDENTITY,
            projection: Mat4::IDENTITY,
            view_projection: Mat4::IDENTITY,
            eye,
            forward,
            orthographic,
            viewport: Viewport {
                x: 0,
                y: 0,
                width: 1,
                height: 1,
            },
            clear_color: Vec4::ZERO,
        }
    }

    /// Turns a screen triangle to positive signed area (clockwise on screen, as
    /// Projection emits them) by swapping its corners 1 and 2 where it is negative.
    pub fn orient_positive(tri: &mut limner_engine::pipeline::ScreenTriangle) {
        let [x0, x1, x2] = tri.x.map(i64::from);
        let [y0, y1, y2] = tri.y.map(i64::from);
        if (x1 - x0) * (y2 - y0) - (x2 - x0) * (y1 - y0) < 0 {
            tri.x.swap(1, 2);
            tri.y.swap(1, 2);
        }
    }

    /// A small deterministic generator (xorshift) for test inputs.
    pub struct Rng(pub u64);

    impl Rng {
        /// The next state.
        pub fn next(&mut self) -> u64 {
            self.0 ^= self.0 << 13;
            self.0 ^= self.0 >> 7;
            self.0 ^= self.0 << 17;
            self.0
        }

        /// A whole number in `[0, m)`.
        pub fn below(&mut self, m: u64) -> u64 {
            self.next() % m
        }

        /// A value in `[0, 1)`.
        pub fn unit(&mut self) -> f32 {
            (self.next() >> 40) as f32 / (1u64 << 24) as f32
        }

        /// A value in `[lo, hi)`.
        pub fn range(&mut self, lo: f32, hi: f32) -> f32 {
            lo + (hi - lo) * self.unit()
        }

        /// A vector with components in `[-r, r)`.
        pub fn vec3(&mut self, r: f32) -> Vec3 {
            Vec3::new(self.range(-r, r), self.range(-r, r), self.range(-r, r))
        }
    }
}
