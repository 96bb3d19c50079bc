//! Coverage of one screen triangle: integer edge functions on 24.8 fixed-point vertices,
//! evaluated at pixel centers, with the top-left fill rule (Vulkan's rasterization rules).
//! Watertight: two triangles sharing an edge evaluate the same integer function with
//! opposite signs, and the tie rule gives each pixel center on it to exactly one of them.

use limner_engine::pipeline::{SUBPIXEL_BITS, SUBPIXEL_ONE, ScreenTriangle};

/// A half-open rectangle of pixels `[x0, x1) × [y0, y1)`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct PixelRect {
    /// First column.
    pub x0: u32,
    /// First row.
    pub y0: u32,
    /// One past the last column.
    pub x1: u32,
    /// One past the last row.
    pub y1: u32,
}

/// One edge function `E(p) = (b − a) × (p − a)` in fixed point, stepped per pixel.
#[derive(Debug, Clone, Copy)]
struct Edge {
    /// Change of E per pixel step in x.
    step_x: i64,
    /// Change of E per pixel step in y.
    step_y: i64,
    /// 0 for a top or left edge (E = 0 counts as inside), 1 otherwise (E must be > 0).
    bias: i64,
}

impl Edge {
    fn new(ax: i64, ay: i64, bx: i64, by: i64) -> Self {
        let (dx, dy) = (bx - ax, by - ay);
        // With y down and positive area (clockwise on screen), the top edge runs to the
        // right (dy = 0, dx > 0) and left edges run upwards (dy < 0).
        let top_left = dy < 0 || (dy == 0 && dx > 0);
        Self {
            step_x: -dy * i64::from(SUBPIXEL_ONE),
            step_y: dx * i64::from(SUBPIXEL_ONE),
            bias: i64::from(!top_left),
        }
    }
}

/// Edge function of edge `a → b` at fixed-point point `(px, py)`.
#[inline]
fn edge_at(ax: i64, ay: i64, bx: i64, by: i64, px: i64, py: i64) -> i64 {
    (bx - ax) * (py - ay) - (by - ay) * (px - ax)
}

/// The triangle's pixel bounding box clipped to `rect`, or `None` if they don't meet.
#[inline]
pub fn bounding_rect(tri: &ScreenTriangle, rect: PixelRect) -> Option<PixelRect> {
    let half = i64::from(SUBPIXEL_ONE / 2);
    let one = i64::from(SUBPIXEL_ONE);
    let min = |v: [i32; 3]| i64::from(v[0].min(v[1]).min(v[2]));
    let max = |v: [i32; 3]| i64::from(v[0].max(v[1]).max(v[2]));
    // Pixel x has its center at x·256 + 128; the first center >= min and the last <= max.
    let first = |m: i64| (m - half + one - 1).div_euclid(one);
    let last = |m: i64| (m - half).div_euclid(one);
    let x0 = first(min(tri.x)).max(i64::from(rect.x0));
    let y0 = first(min(tri.y)).max(i64::from(rect.y0));
    let x1 = (last(max(tri.x)) + 1).min(i64::from(rect.x1));
    let y1 = (last(max(tri.y)) + 1).min(i64::from(rect.y1));
    if x0 >= x1 || y0 >= y1 {
        return None;
    }
    Some(PixelRect {
        x0: x0 as u32,
        y0: y0 as u32,
        x1: x1 as u32,
        y1: y1 as u32,
    })
}

/// A triangle's edge functions set up to walk the rows of its bounding box within a
/// rectangle: per edge the step per pixel and the top-left bias, and the exact integer
/// values at the first pixel center.
#[derive(Debug, Clone, Copy)]
pub struct Coverage {
    edges: [Edge; 3],
    /// Edge values at the center of pixel `(rect.x0, rect.y0)`.
    origin: [i64; 3],
    /// The bounding box within the rectangle.
    pub rect: PixelRect,
    /// `1 / (2 · area)` in fixed point, turning edge values into barycentrics.
    pub inv_area: f64,
}

impl Coverage {
    /// Sets up a triangle with positive signed area (as Projection emits them) over its
    /// bounding box within `rect`; `None` if it covers nothing there.
    #[inline(always)]
    pub fn new(tri: &ScreenTriangle, rect: PixelRect) -> Option<Self> {
        let [x0, x1, x2] = tri.x.map(i64::from);
        let [y0, y1, y2] = tri.y.map(i64::from);
        let area = (x1 - x0) * (y2 - y0) - (x2 - x0) * (y1 - y0);
        if area <= 0 {
            return None;
        }
        let r = bounding_rect(tri, rect)?;
        let half = i64::from(SUBPIXEL_ONE / 2);
        let (px, py) = (
            (i64::from(r.x0) << SUBPIXEL_BITS) + half,
            (i64::from(r.y0) << SUBPIXEL_BITS) + half,
        );
        // Edge i is opposite vertex i, so E_i / area is vertex i's barycentric.
        Some(Self {
            edges: [
                Edge::new(x1, y1, x2, y2),
                Edge::new(x2, y2, x0, y0),
                Edge::new(x0, y0, x1, y1),
            ],
            origin: [
                edge_at(x1, y1, x2, y2, px, py),
                edge_at(x2, y2, x0, y0, px, py),
                edge_at(x0, y0, x1, y1, px, py),
            ],
            rect: r,
            inv_area: 1.0 / area as f64,
        })
    }

    /// Edge values at the center of the bounding box's first pixel `(rect.x0, rect.y0)`.
    pub fn origin(&self) -> [i64; 3] {
        self.origin
    }

    /// Change of each edge function per pixel step in y.
    pub fn steps_y(&self) -> [i64; 3] {
        self.edges.map(|e| e.step_y)
    }

    /// Change of each edge function per pixel step in x.
    pub fn steps(&self) -> [i64; 3] {
        self.edges.map(|e| e.step_x)
    }

    /// The least value of each edge function that counts as inside (0 on top and left
    /// edges, 1 on the others: the top-left rule).
    pub fn biases(&self) -> [i64; 3] {
        self.edges.map(|e| e.bias)
    }

    /// Whether `e` (edge values at one pixel center) is inside the triangle.
    #[inline]
    pub fn inside(&self, e: &[i64; 3]) -> bool {
        e[0] >= self.edges[0].bias && e[1] >= self.edges[1].bias && e[2] >= self.edges[2].bias
    }

    /// Screen-space barycentrics `λ` from edge values.
    #[inline]
    pub fn lambda(&self, e: &[i64; 3]) -> [f32; 3] {
        let l1 = (e[1] as f64 * self.inv_area) as f32;
        let l2 = (e[2] as f64 * self.inv_area) as f32;
        [1.0 - l1 - l2, l1, l2]
    }

    /// Calls `row(y, x0..x1, e)` for every row the triangle covers: `x0..x1` are the covered
    /// columns (one run: a triangle is convex), `e` the edge values at `x0`'s center.
    /// The run's ends are exact: per edge, the first column where an edge that rises to
    /// the right passes and the last where one that falls still does (integer division),
    /// so no pixel inside the run needs an edge test and none outside is visited.
    #[inline]
    pub fn rows(&self, mut row: impl FnMut(u32, std::ops::Range<u32>, [i64; 3])) {
        let (edges, r) = (&self.edges, self.rect);
        let width = i64::from(r.x1 - r.x0);
        let mut start = self.origin;
        for y in r.y0..r.y1 {
            let (mut first, mut end) = (0i64, width);
            for i in 0..3 {
                // How far the row's first pixel is inside the edge (negative: outside).
                let inside = start[i] - edges[i].bias;
                let step = edges[i].step_x;
                if inside < 0 {
                    // Passes from the first column where it has risen enough; an edge that
                    // does not rise never passes.
                    first = match step {
                        step if step > 0 => first.max((step - 1 - inside) / step),
                        _ => width,
                    };
                } else if step < 0 {
                    // Passes up to the last column before it has fallen below.
                    end = end.min(inside / -step + 1);
                }
            }
            if first < end {
                let e = std::array::from_fn(|i| start[i] + edges[i].step_x * first);
                debug_assert!(self.inside(&e));
                row(y, r.x0 + first as u32..r.x0 + end as u32, e);
            }
            for i in 0..3 {
                start[i] += edges[i].step_y;
            }
        }
    }
}

/// Calls `covered(x, y, λ)` for every pixel of `rect` whose center the triangle covers,
/// row by row, with the screen-space (affine) barycentrics `λ` of the center.
/// The triangle must have positive signed area (as Projection emits them); others cover nothing.
#[inline]
pub fn for_each_covered_pixel(
    tri: &ScreenTriangle,
    rect: PixelRect,
    mut covered: impl FnMut(u32, u32, [f32; 3]),
) {
    let Some(coverage) = Coverage::new(tri, rect) else {
        return;
    };
    let steps = coverage.steps();
    coverage.rows(|y, run, mut e| {
        for x in run {
            covered(x, y, coverage.lambda(&e));
            for i in 0..3 {
                e[i] += steps[i];
            }
        }
    });
}
