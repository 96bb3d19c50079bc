//! Stage **Modeling**: making and animating geometry. Reads `Time` and animation components,
//! writes `Transform`s; the book's shape descriptions — curves and surfaces from control
//! points (ch. 7), L-systems and noise (ch. 10) — are components here that the stage turns
//! into `Mesh` assets whenever they change ([`live`]).
//!
//! - [`curves`]: Bézier (de Casteljau, Bernstein, rational, subdivision, degree elevation),
//!   Lagrange, B-splines (uniform and general, de Boor) and NURBS curves.
//! - [`surfaces`]: Bézier patches, NURBS surfaces, revolutions, sweeps and lofts;
//!   [`tessellate`] makes meshes of them; [`teapot`] is Newell's teapot.
//! - [`lsystem`] and [`turtle`]: rewriting systems and the 3D turtle that draws them.
//! - [`noise`], [`terrain`], [`procedural`]: Perlin noise, heightfields, noise textures.
//! - [`shapes`]: the fixed primitives; [`animation`], [`keyframes`]: motion.

pub mod animation;
pub mod curves;
pub mod keyframes;
pub mod live;
pub mod lsystem;
pub mod noise;
pub mod procedural;
pub mod shapes;
pub mod surfaces;
pub mod teapot;
pub mod terrain;
pub mod tessellate;
pub mod tracks;
pub mod turtle;

pub use animation::{Orbit, Spin, orbit, spin};
pub use curves::{
    BSplineCurve, BezierCurve, Curve, LagrangeCurve, NurbsCurve, RationalBezierCurve, follow_curve,
};
pub use keyframes::play_animations;
pub use live::{CurveStyle, LSystemModel, Patches, SurfaceStyle, Wireframe, build_models};
pub use lsystem::LSystem;
pub use noise::{Fractal, Perlin, fbm2, fbm3, perlin2, perlin3, turbulence2, turbulence3};
pub use procedural::{Procedural, procedural_texture};
pub use surfaces::{BezierPatch, Loft, NurbsSurface, Surface, Sweep};
pub use terrain::Terrain;
pub use tessellate::{tessellate, tessellate_to_tolerance};
pub use turtle::{Turtle, TurtleDrawing};
