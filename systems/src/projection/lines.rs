//! Lines and points: each segment is clipped in homogeneous coordinates and projected.
//! A segment of width 1 is then walked with Bresenham's algorithm (`raster::lines`) and
//! each of its pixels emitted as a one-pixel square (two triangles covering exactly that
//! pixel centre), carrying the depth, `1/w` and perspective-correct weights of the point of
//! the segment nearest the pixel centre; so the segment covers exactly Bresenham's pixels,
//! depth-tested and with interpolated vertex attributes like any triangle. Wider segments
//! become a screen-space rectangle (two triangles) of their width. Each point becomes a
//! one-pixel square. The squares and rectangles rasterize under the same top-left rule as
//! any triangle.

use super::clip::ClipPlane;
use super::{Fate, Stream, TriangleKey, emit, to_screen};
use crate::raster::lines::{bresenham, pixel_of};
use glam::{Vec3, Vec4};
use limner_engine::camera::Viewport;
use limner_engine::pipeline::{SUBPIXEL_BITS, SUBPIXEL_ONE};

/// Half the point size in 1/256 pixel.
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
    line_width: f32,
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
    if line_width <= 1.0 {
        return bresenham_segment([sa, sb], [wa, wb], key, viewport, stream, clipped);
    }
    let d = glam::Vec2::new((sb.0[0] - sa.0[0]) as f32, (sb.0[1] - sa.0[1]) as f32);
    let Some(dir) = d.try_normalize() else {
        return Fate::Degenerate;
    };
    let n = glam::Vec2::new(-dir.y, dir.x) * (SUBPIXEL_ONE as f32 * 0.5 * line_width);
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

/// Emits Bresenham's pixels of the screen segment `sa`–`sb` inside the viewport as
/// one-pixel squares. `weights` are the endpoints' weights over the mesh "triangle"
/// `[a, b, b]`; each pixel gets those of the segment point nearest its centre, made
/// perspective-correct with the endpoints' `1/w`.
fn bresenham_segment(
    [sa, sb]: [super::ScreenVertex; 2],
    [wa, wb]: [Vec3; 2],
    key: TriangleKey,
    viewport: &Viewport,
    stream: &mut Stream,
    clipped: bool,
) -> Fate {
    let (x_lo, y_lo) = (viewport.x as i64, viewport.y as i64);
    let (x_hi, y_hi) = (x_lo + viewport.width as i64, y_lo + viewport.height as i64);
    let a = glam::DVec2::new(sa.0[0] as f64, sa.0[1] as f64);
    let d = glam::DVec2::new(sb.0[0] as f64, sb.0[1] as f64) - a;
    let len2 = d.length_squared();
    let half = (SUBPIXEL_ONE / 2) as f64;
    let mut fate = Fate::Outside;
    let pixels = bresenham(
        pixel_of(sa.0[0]),
        pixel_of(sa.0[1]),
        pixel_of(sb.0[0]),
        pixel_of(sb.0[1]),
    );
    for (x, y) in pixels {
        if !(x_lo..x_hi).contains(&(x as i64)) || !(y_lo..y_hi).contains(&(y as i64)) {
            continue;
        }
        // The pixel centre's parameter along the segment on screen, where depth and 1/w
        // are linear; the attributes' (clip-space) parameter follows from the 1/w.
        let centre = glam::DVec2::new(
            ((x as i64) << SUBPIXEL_BITS) as f64 + half,
            ((y as i64) << SUBPIXEL_BITS) as f64 + half,
        );
        let t = if len2 > 0.0 {
            ((centre - a).dot(d) / len2).clamp(0.0, 1.0) as f32
        } else {
            0.0
        };
        let z = sa.1 + (sb.1 - sa.1) * t;
        let inv_w = sa.2 + (sb.2 - sa.2) * t;
        let denominator = (1.0 - t) * sa.2 + t * sb.2;
        let s = if denominator > 0.0 {
            t * sb.2 / denominator
        } else {
            t
        };
        let w = wa.lerp(wb, s);
        let corner = |dx: i32, dy: i32| {
            (
                [
                    x.saturating_add(dx).saturating_mul(SUBPIXEL_ONE),
                    y.saturating_add(dy).saturating_mul(SUBPIXEL_ONE),
                ],
                z,
                inv_w,
            )
        };
        emit(
            [corner(0, 0), corner(1, 0), corner(1, 1)],
            Some([w; 3]),
            key,
            stream,
            clipped,
        );
        emit(
            [corner(0, 0), corner(1, 1), corner(0, 1)],
            Some([w; 3]),
            key,
            stream,
            clipped,
        );
        fate = Fate::Emitted { clipped };
    }
    fate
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
