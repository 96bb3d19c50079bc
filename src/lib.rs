//! **limner**: a data-oriented entity-component rendering engine. A scene is a `bevy_ecs`
//! World; each frame an ordered schedule runs the classic graphics pipeline as systems:
//! Modeling → Transform → Visibility → Projection → Rasterization → Shading → Texturing → Output.
//!
//! ```
//! use limner::prelude::*;
//!
//! let mut app = limner::cpu_app(64, 48)?;
//! let cube = app.add_mesh(shapes::cube(1.0)?);
//! let red = app.add_material(Material::from_color(Vec4::new(0.8, 0.1, 0.1, 1.0)));
//! app.spawn((Mesh3d(cube), MeshMaterial(red), Transform::IDENTITY, Spin { axis: Vec3::Y, speed: 1.0 }));
//! app.spawn((Light::directional(1.0), Transform::IDENTITY.looking_to(Vec3::new(-1.0, -2.0, -1.5), Vec3::Y)));
//! app.spawn((Camera::perspective(0.8, 0.1, 100.0)?, Transform::from_xyz(0.0, 1.0, 4.0).looking_at(Vec3::ZERO, Vec3::Y)));
//! app.update(1.0 / 30.0)?;
//! let frame = app.render()?;
//! assert_eq!(frame.color().len(), 64 * 48 * 4);
//! # Ok::<(), limner::LimnerError>(())
//! ```

// Every `unsafe` block states why it is sound; inside an `unsafe fn` each operation still
// needs its own block (and reason).
#![deny(unsafe_op_in_unsafe_fn)]
#![deny(clippy::undocumented_unsafe_blocks)]
#![warn(missing_docs)]

pub mod farm;
pub mod output;
pub mod scenes;
pub mod testing;

pub use limner_engine as engine;
pub use limner_engine::{LimnerError, Result};
pub use limner_systems as systems;
pub use limner_systems::CpuPipeline;

/// Which renderer draws the frames.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Backend {
    /// The CPU software pipeline: exact, deterministic, runs anywhere.
    #[default]
    Cpu,
    /// The wgpu backend: a GPU, or Mesa's lavapipe where there is none.
    #[cfg(feature = "gpu")]
    Gpu,
}

impl std::fmt::Display for Backend {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Backend::Cpu => "cpu",
            #[cfg(feature = "gpu")]
            Backend::Gpu => "gpu",
        })
    }
}

impl std::str::FromStr for Backend {
    type Err = LimnerError;
    fn from_str(s: &str) -> Result<Self> {
        match s {
            "cpu" => Ok(Backend::Cpu),
            #[cfg(feature = "gpu")]
            "gpu" => Ok(Backend::Gpu),
            _ => Err(LimnerError::InvalidParameter {
                name: "backend",
                value: s.to_string(),
                expected: if cfg!(feature = "gpu") {
                    "cpu or gpu"
                } else {
                    "cpu (built without the gpu feature)"
                },
            }),
        }
    }
}

/// An [`engine::App`] rendering `width × height` frames with the given backend.
/// `Backend::Gpu` fails with a typed error when no adapter can be opened.
pub fn app(width: u32, height: u32, backend: Backend) -> Result<engine::App> {
    let mut app = engine::App::new(width, height)?;
    match backend {
        Backend::Cpu => app.add_plugin(CpuPipeline),
        #[cfg(feature = "gpu")]
        Backend::Gpu => app.add_plugin(systems::gpu::GpuPipeline::new()?),
    };
    Ok(app)
}

/// An [`engine::App`] rendering `width × height` frames with the CPU pipeline.
pub fn cpu_app(width: u32, height: u32) -> Result<engine::App> {
    app(width, height, Backend::Cpu)
}

/// The mesh generators: cube, sphere, ..., and the Utah teapot (`limner::shapes::teapot`).
pub use limner_systems::modeling::shapes;

/// The book's shape descriptions: curves, surfaces, L-systems, noise (see
/// [`limner_systems::modeling`]), as library code and as Modeling-stage components.
///
/// ```
/// use limner::modeling::{BezierCurve, LSystem, NurbsCurve, perlin3};
/// use limner::prelude::*;
///
/// let c = BezierCurve::new(vec![Vec3::ZERO, Vec3::new(1.0, 2.0, 0.0), Vec3::new(2.0, 0.0, 0.0)])?;
/// assert_eq!(c.point(0.0), Vec3::ZERO);
/// let (left, right) = c.split(0.5);
/// assert!((left.point(1.0) - c.point(0.5)).length() < 1e-6);
/// assert!((right.point(0.5) - c.point(0.75)).length() < 1e-6);
/// assert_eq!(c.elevated().degree(), 3);
///
/// let circle = NurbsCurve::circle(1.0)?;
/// let (t0, t1) = circle.domain();
/// assert!((circle.point(0.5 * (t0 + t1)) - Vec3::NEG_X).length() < 1e-6);
///
/// let koch = LSystem::new("F", &[('F', "F+F--F+F")])?;
/// assert_eq!(koch.expand(2).len(), 36);
/// assert_eq!(perlin3(Vec3::new(1.0, 2.0, 3.0), 7), 0.0);
///
/// let teapot = limner::shapes::teapot(4)?;
/// assert_eq!(teapot.triangle_count(), 32 * 2 * 16 - 8 * 4);
/// # Ok::<(), limner::LimnerError>(())
/// ```
pub mod modeling {
    pub use limner_systems::modeling::*;
}

/// Everything a scene needs, in one import.
pub mod prelude {
    pub use limner_engine::prelude::*;
    pub use limner_systems::CpuPipeline;
    pub use limner_systems::modeling::{Orbit, Spin, shapes};
}
