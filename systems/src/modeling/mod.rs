//! Stage **Modeling**: making and animating geometry. Reads `Time` and animation components,
//! writes `Transform`s; the book's shape descriptions — curves and surfaces from control
//! points (ch. 7), L-systems and noise (ch. 10) — are components here that the stage turns
//! into `Mesh` assets whenever they change ([`live`]).
//!
//! - [`curves`]: Bézier (de Casteljau, Bernstein, rational, subdivision, degree elevation),
//!   Lagrange, B-splines (uniform and general, de Boor) and NURBS curves.
//! - [`surfaces`]: Bézier patches, NURBS surfaces, revolutions, sweeps and lofts;
//!   [`tessellate()`] makes meshes of them; [`teapot`] is Newell's teapot.
//! - [`lsystem`] and [`turtle`]: rewriting systems and the 3D turtle that draws them.
//! - [`noise`], [`terrain`], [`procedural`]: Perlin noise, heightfields, noise textures.
//! - [`shapes`]: the fixed primitives; [`animation`]: motion components ([`Spin`],
//!   [`Orbit`]).
//!
//! The Modeling systems themselves (spinning, orbiting, playing glTF clips and code-authored
//! tracks, rebuilding changed shapes, wireframes) are crate-private: `CpuPipeline` and
//! `GpuPipeline` add them.

pub mod animation;
pub mod curves;
pub(crate) mod keyframes;
pub mod live;
pub mod lsystem;
pub mod noise;
pub mod procedural;
pub mod shapes;
pub mod surfaces;
pub mod teapot;
pub mod terrain;
pub mod tessellate;
pub(crate) mod tracks;
pub mod turtle;

pub use animation::{Orbit, Spin};
pub(crate) use animation::{orbit, spin};
pub use curves::{
    BSplineCurve, BezierCurve, Curve, LagrangeCurve, NurbsCurve, RationalBezierCurve, follow_curve,
};
pub(crate) use keyframes::play_animations;
pub(crate) use live::build_models;
pub use live::{CurveStyle, LSystemModel, Patches, SurfaceStyle, Wireframe};
pub use lsystem::LSystem;
pub use noise::{Fractal, Perlin, fbm2, fbm3, perlin2, perlin3, turbulence2, turbulence3};
pub use procedural::{Procedural, procedural_texture};
pub use surfaces::{BezierPatch, Loft, NurbsSurface, Surface, Sweep};
pub use terrain::Terrain;
pub use tessellate::{tessellate, tessellate_to_tolerance};
pub use turtle::{Turtle, TurtleDrawing};
