//! Lines and points: each segment is clipped in homogeneous coordinates, projected, and
//! widened on screen into a one-pixel-wide rectangle (two triangles); each point becomes a
//! one-pixel square. The rectangles then rasterize under the same top-left rule as any
//! triangle, so a segment covers the pixel centers within half a pixel of it.

use super::clip::ClipPlane;
use super::{Fate, Stream, TriangleKey, emit, to_screen};
use glam::{Vec3, Vec4};
use limner_engine::camera::Viewport;
use limner_engine::pipeline::SUBPIXEL_ONE;

/// Half the line width (and half the point size) in 1/256 pixel.
const HALF_WIDTH: f32 = SUBPIXEL_ONE as f32 * 0.5;

/// Clips segment `a`–`b` against every plane; returns the kept part as parameters `t0..t1`.
fn clip_segment(a: Vec4, b: Vec4, planes: &[ClipPlane]) -> Option<(f32, f32)> {
    let (mut t0, mut t1) = (0.0f32, 1.0f32);
    for &plane in planes {
        let (da, db) = (plane.distance(a), plane.distance(b));
        if da < 0.0 && db < 0.0 {
            return None;
        }
        if da < 0.0 {
            t0 = t0.max(da / (da - db));
        } else if db < 0.0 {
            t1 = t1.min(da / (da - db));
        }
    }
    (t0 < t1).then_some((t0, t1))
}

/// Emits the rectangle of segment `a`–`b` (clip space); `weights` are the two endpoints'
/// barycentric weights over the mesh "triangle" `[a, b, b]`.
pub(super) fn project_segment(
    [a, b]: [Vec4; 2],
    key: TriangleKey,
    viewport: &Viewport,
    planes: &[ClipPlane],
    stream: &mut Stream,
) -> Fate {
    if !(a.is_finite() && b.is_finite()) {
        return Fate::Outside;
    }
    let Some((t0, t1)) = clip_segment(a, b, planes) else {
        return Fate::Outside;
    };
    let clipped = t0 > 0.0 || t1 < 1.0;
    let (pa, pb) = (a.lerp(b, t0), a.lerp(b, t1));
    let (wa, wb) = (Vec3::X.lerp(Vec3::Y, t0), Vec3::X.lerp(Vec3::Y, t1));
    let (sa, sb) = (to_screen(pa, viewport), to_screen(pb, viewport));
    let d = glam::Vec2::new((sb.0[0] - sa.0[0]) as f32, (sb.0[1] - sa.0[1]) as f32);
    let Some(dir) = d.try_normalize() else {
        return Fate::Degenerate;
    };
    let n = glam::Vec2::new(-dir.y, dir.x) * HALF_WIDTH;
    let offset = |s: ([i32; 2], f32, f32), k: f32| {
        (
            [
                s.0[0] + super::round_to_i32(n.x * k),
                s.0[1] + super::round_to_i32(n.y * k),
            ],
            s.1,
            s.2,
        )
    };
    let (a0, a1, b0, b1) = (
        offset(sa, 1.0),
        offset(sa, -1.0),
        offset(sb, 1.0),
        offset(sb, -1.0),
    );
    let first = emit([a0, a1, b0], Some([wa, wa, wb]), key, stream, clipped);
    let second = emit([a1, b1, b0], Some([wa, wb, wb]), key, stream, clipped);
    match (first, second) {
        (Fate::Emitted { .. }, _) | (_, Fate::Emitted { .. }) => Fate::Emitted { clipped },
        _ => Fate::Degenerate,
    }
}

/// Emits the one-pixel square of a point (dropped when outside any plane).
pub(super) fn project_point(
    p: Vec4,
    key: TriangleKey,
    viewport: &Viewport,
    planes: &[ClipPlane],
    stream: &mut Stream,
) -> Fate {
    if !p.is_finite() || planes.iter().any(|plane| plane.distance(p) < 0.0) {
        return Fate::Outside;
    }
    let s = to_screen(p, viewport);
    let h = HALF_WIDTH as i32;
    let at = |dx: i32, dy: i32| ([s.0[0] + dx, s.0[1] + dy], s.1, s.2);
    let w = [Vec3::X; 3];
    emit(
        [at(-h, -h), at(h, -h), at(h, h)],
        Some(w),
        key,
        stream,
        false,
    );
    emit(
        [at(-h, -h), at(h, h), at(-h, h)],
        Some(w),
        key,
        stream,
        false,
    );
    Fate::Emitted { clipped: false }
}
