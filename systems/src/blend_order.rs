//! The order in which alpha-blended draws are composited, shared by both backends so that
//! they agree (blending is not commutative).
//!
//! **Rule**: blended draws come after every opaque and alpha-masked draw, sorted by the
//! view-space depth of the center of their world bounding sphere, farthest first; draws at
//! the same depth keep their draw order (the order of `VisibleSet::draws`, i.e. by entity).
//! Within one draw, triangles (or lines, points) are composited in index-buffer order.
//! Draws are not split or sorted per triangle, so intersecting or interleaved transparent
//! meshes can still show order artifacts, identically on both backends.

use glam::{Affine3A, Vec3};
use limner_engine::Mesh;
use limner_engine::pipeline::View;

/// The world-space center of a draw's bounding sphere (the model origin for an empty mesh),
/// as the Transform stage computes `WorldBounds`.
pub fn world_center(mesh: &Mesh, world: &Affine3A) -> Vec3 {
    let local = mesh.bounding_sphere().map_or(Vec3::ZERO, |s| s.center);
    world.transform_point3(local)
}

/// How far in front of the camera `center` lies: minus its view-space z (cameras look down
/// their −Z), so larger is farther.
pub fn view_depth(view: &View, center: Vec3) -> f32 {
    -view.view.transform_point3(center).z
}

/// Sorts `draws` back to front by [`view_depth`] of the center `center` returns; the sort is
/// stable, so equal depths keep the order they arrive in.
pub fn sort_back_to_front<T>(view: &View, draws: &mut [T], center: impl Fn(&T) -> Vec3) {
    draws.sort_by(|a, b| view_depth(view, center(b)).total_cmp(&view_depth(view, center(a))));
}

#[cfg(test)]
mod tests {
    use super::*;

    fn view_at_origin() -> View {
        crate::test_support::view(Vec3::ZERO, Vec3::NEG_Z, false)
    }

    #[test]
    fn farthest_first_and_ties_keep_draw_order() {
        let view = view_at_origin();
        let mut draws = vec![
            ("near", -1.0),
            ("tie a", -5.0),
            ("far", -9.0),
            ("tie b", -5.0),
            ("behind", 2.0),
        ];
        sort_back_to_front(&view, &mut draws, |d| Vec3::new(0.0, 0.0, d.1));
        let names: Vec<_> = draws.iter().map(|d| d.0).collect();
        assert_eq!(names, ["far", "tie a", "tie b", "near", "behind"]);
    }
}
