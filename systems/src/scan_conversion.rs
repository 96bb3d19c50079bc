//! The rasterization rules on their own, for tests and teaching: which pixels a triangle
//! covers and which pixels a one-pixel-wide line covers. The Rasterization stage and
//! Projection's line walk run this same code.
//!
//! - Triangles follow Vulkan's rules (and the book's): pixel centers at `(x + ½, y + ½)`,
//!   vertices in 24.8 fixed point ([`ScreenTriangle`], `SUBPIXEL_BITS` = 8), integer edge
//!   functions and the top-left rule, so that triangles sharing an edge cover each pixel
//!   along it exactly once.
//! - Lines are walked by Bresenham's algorithm (book ch. 10), integer arithmetic only:
//!   one pixel per step along the major axis, both endpoints included, ties rounded to
//!   the larger minor coordinate.

use crate::raster::PixelRect;
use limner_engine::pipeline::ScreenTriangle;

pub use crate::raster::lines::{Bresenham, bresenham};

/// Calls `covered(x, y, λ)` for every pixel of a `width × height` target whose center
/// `triangle` covers, row by row from the top, each row left to right, with the
/// screen-space (affine) barycentrics `λ` of the center. The triangle must have positive
/// signed area `(x₁ − x₀)(y₂ − y₀) − (x₂ − x₀)(y₁ − y₀)` (Projection orders the vertices of
/// every triangle it emits so); others cover nothing.
pub fn for_each_covered_pixel(
    triangle: &ScreenTriangle,
    width: u32,
    height: u32,
    covered: impl FnMut(u32, u32, [f32; 3]),
) {
    let rect = PixelRect {
        x0: 0,
        y0: 0,
        x1: width,
        y1: height,
    };
    crate::raster::for_each_covered_pixel(triangle, rect, covered);
}
