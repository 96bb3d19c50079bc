//! Fog ([`Fog`], the book's 9.5.1) over a lit color: Shading's [`fog_surfaces`] applies it
//! to the pixels it shaded, the blend pass to each transparent fragment before composing it.
//!
//! [`fog_surfaces`]: crate::shading::fog::fog_surfaces

use crate::surface::Surface;
use glam::{Vec3, Vec4};
use limner_engine::Fog;
use limner_engine::pipeline::ProjectedGeometry;

/// The world-space position of a surface point (its draw's vertices are stored from
/// `first_vertex` on in the frame's world positions).
#[inline]
pub fn world_position(geometry: &ProjectedGeometry, surface: &Surface) -> Vec3 {
    let first = geometry.draws[surface.draw].first_vertex;
    Surface {
        vertices: surface.vertices.map(|i| i + first),
        ..*surface
    }
    .interpolate(&geometry.world_positions)
}

/// A shaded fragment's color at `surface`, seen from `eye` through `fog`.
#[inline]
pub fn fog_fragment(
    fog: &Fog,
    geometry: &ProjectedGeometry,
    surface: &Surface,
    eye: Vec3,
    color: Vec4,
) -> Vec4 {
    fog.apply(color, (world_position(geometry, surface) - eye).length())
}
