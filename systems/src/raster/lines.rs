//! Bresenham's line algorithm (book ch. 10): the pixels of a one-pixel-wide segment, by
//! integer arithmetic only. Projection (`projection/lines.rs`) walks it for every visible
//! segment of width 1 and hands each pixel to the rasterizer as a one-pixel square, so a
//! line covers exactly these pixels, depth-tested and interpolated like any triangle.
//!
//! The rule, in every octant: one pixel per step along the major axis (the one with the
//! larger extent), from the first endpoint's pixel to the last's, both included; the minor
//! coordinate is the one nearest the exact line at that step's pixel centre, so it changes
//! by 0 or 1 per step. The decision variable `e` is twice the signed distance (scaled by the
//! major extent) of the midpoint between the two candidates from the line; on an exact tie
//! (`e == 0`) the larger minor coordinate wins (round half up, in y-down screen
//! coordinates), which is what GPUs' line rasterization picks too, and makes a segment and
//! its reverse cover the same pixels.

/// The pixels of the segment from pixel `(x0, y0)` to pixel `(x1, y1)`, in walking order:
/// `max(|x1 − x0|, |y1 − y0|) + 1` of them.
pub fn bresenham(x0: i32, y0: i32, x1: i32, y1: i32) -> Bresenham {
    let (dx, dy) = (i64::from(x1) - i64::from(x0), i64::from(y1) - i64::from(y0));
    let x_major = dx.abs() >= dy.abs();
    let (major, minor) = if x_major { (dx, dy) } else { (dy, dx) };
    Bresenham {
        x: x0,
        y: y0,
        x_major,
        step_major: major.signum() as i32,
        step_minor: minor.signum() as i32,
        d_major: major.abs(),
        d_minor: minor.abs(),
        // The midpoint after the first step lies d_major/2 − d_minor (× 2) from the line.
        error: 2 * minor.abs() - major.abs(),
        remaining: major.abs() + 1,
    }
}

/// The iterator of [`bresenham`].
#[derive(Debug, Clone)]
pub struct Bresenham {
    x: i32,
    y: i32,
    x_major: bool,
    step_major: i32,
    step_minor: i32,
    d_major: i64,
    d_minor: i64,
    error: i64,
    remaining: i64,
}

impl Iterator for Bresenham {
    type Item = (i32, i32);

    fn next(&mut self) -> Option<(i32, i32)> {
        if self.remaining == 0 {
            return None;
        }
        self.remaining -= 1;
        let out = (self.x, self.y);
        // Step along the major axis; step the minor axis when the line passed the midpoint.
        let minor_step = self.error > 0 || (self.error == 0 && self.step_minor > 0);
        if minor_step {
            self.error -= 2 * self.d_major;
        }
        self.error += 2 * self.d_minor;
        let (dm, dn) = (
            self.step_major,
            if minor_step { self.step_minor } else { 0 },
        );
        if self.x_major {
            self.x = self.x.wrapping_add(dm);
            self.y = self.y.wrapping_add(dn);
        } else {
            self.y = self.y.wrapping_add(dm);
            self.x = self.x.wrapping_add(dn);
        }
        Some(out)
    }

    fn size_hint(&self) -> (usize, Option<usize>) {
        let n = self.remaining as usize;
        (n, Some(n))
    }
}

impl ExactSizeIterator for Bresenham {}

/// The pixel containing a 24.8 fixed-point screen position (its floor).
pub fn pixel_of(fixed: i32) -> i32 {
    fixed >> limner_engine::pipeline::SUBPIXEL_BITS
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pixels_of_fixed_point_positions_are_floors() {
        assert_eq!(pixel_of(0), 0);
        assert_eq!(pixel_of(255), 0);
        assert_eq!(pixel_of(256), 1);
        assert_eq!(pixel_of(-1), -1);
        assert_eq!(pixel_of(-256), -1);
        assert_eq!(pixel_of(-257), -2);
    }

    #[test]
    fn a_single_pixel_and_long_lines() {
        assert_eq!(bresenham(3, 4, 3, 4).collect::<Vec<_>>(), [(3, 4)]);
        let long = bresenham(-5000, 7, 5000, -3);
        assert_eq!(long.len(), 10001);
        let px: Vec<_> = long.collect();
        assert_eq!(px[0], (-5000, 7));
        assert_eq!(px[10000], (5000, -3));
    }
}
