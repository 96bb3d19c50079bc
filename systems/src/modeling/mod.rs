//! Stage **Modeling**: making and animating geometry. Reads `Time` and animation components,
//! writes `Transform`s (and, with the generators, `Mesh` assets).

pub mod animation;
pub mod keyframes;
pub mod shapes;
pub mod tracks;

pub use animation::{Orbit, Spin, orbit, spin};
pub use keyframes::play_animations;
