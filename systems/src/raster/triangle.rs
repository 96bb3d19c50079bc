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
pub(super) fn edge_at(ax: i64, ay: i64, bx: i64, by: i64, px: i64, py: i64) -> i64 {
    (bx - ax) * (py - ay) - (by - ay) * (px - ax)
}

/// The triangle's pixel bounding box clipped to `rect`, or `None` if they don't meet.
#[inline]
pub fn bounding_rect(tri: &ScreenTriangle, rect: PixelRect) -> Option<PixelRect> {
    // Pixel x has its center at x·256 + 128.
    let center = i64::from(SUBPIXEL_ONE / 2);
    pixels_whose_points_may_be_inside(tri, rect, center, center)
}

/// The pixels of `rect` with a point at `lo..=hi` (in 1/256 of a pixel, on both axes) that
/// the triangle's bounding box may contain: for pixel x, the first point at x·256 + lo, the
/// last at x·256 + hi.
#[inline]
fn pixels_whose_points_may_be_inside(
    tri: &ScreenTriangle,
    rect: PixelRect,
    lo: i64,
    hi: i64,
) -> Option<PixelRect> {
    let one = i64::from(SUBPIXEL_ONE);
    let min = |v: [i32; 3]| i64::from(v[0].min(v[1]).min(v[2]));
    let max = |v: [i32; 3]| i64::from(v[0].max(v[1]).max(v[2]));
    // The first pixel whose last point is >= min, and the last whose first point is <= max.
    let first = |m: i64| (m - hi + one - 1).div_euclid(one);
    let last = |m: i64| (m - lo).div_euclid(one);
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
        Self::over(tri, |tri| bounding_rect(tri, rect))
    }

    /// Sets up a triangle (positive signed area) for the standard 4× samples: over the
    /// pixels of `rect` whose samples its bounding box may contain, with every edge
    /// function raised at each pixel center to that edge's greatest value at the pixel's
    /// four samples. Its rows (see [`Self::rows`]) are then the pixels where some sample
    /// may be inside (a sample inside is inside each edge); the second value gives, per
    /// edge and sample, what to add to a raised value for the sample's exact edge value
    /// (whole numbers below 2⁵³, exact in `f64`, as the walk adds them).
    #[inline(always)]
    pub fn of_samples(tri: &ScreenTriangle, rect: PixelRect) -> Option<(Self, [[f64; 4]; 3])> {
        let mut cov = Self::over(tri, |tri| sample_bounding_rect(tri, rect))?;
        // An edge function moves by `(step_x·ox + step_y·oy) / 256` from a pixel center to
        // the sample at offset `(ox, oy)` (in 1/256 pixel): whole numbers, as the steps are
        // multiples of 256 (so the shifts below divide exactly), well below 2⁵³.
        let moves: [[f64; 4]; 3] = cov.edges.map(|e| {
            let (sx, sy) = (e.step_x >> SUBPIXEL_BITS, e.step_y >> SUBPIXEL_BITS);
            SAMPLE_OFFSETS_4_F64.map(|(ox, oy)| sx as f64 * ox + sy as f64 * oy)
        });
        // Never NaN: the plain comparison (one `maxsd`).
        let greater = |a: f64, b: f64| if a > b { a } else { b };
        let most = moves.map(|m| greater(greater(m[0], m[1]), greater(m[2], m[3])));
        for (origin, most) in cov.origin.iter_mut().zip(most) {
            *origin += most as i64;
        }
        Some((cov, std::array::from_fn(|i| moves[i].map(|m| m - most[i]))))
    }

    /// The triangle's edge functions over the rectangle `bounds` gives it (`None`: it
    /// covers nothing there, or has no positive area).
    #[inline(always)]
    fn over(
        tri: &ScreenTriangle,
        bounds: impl FnOnce(&ScreenTriangle) -> Option<PixelRect>,
    ) -> Option<Self> {
        let [x0, x1, x2] = tri.x.map(i64::from);
        let [y0, y1, y2] = tri.y.map(i64::from);
        let area = (x1 - x0) * (y2 - y0) - (x2 - x0) * (y1 - y0);
        if area <= 0 {
            return None;
        }
        let r = bounds(tri)?;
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

/// A triangle's depth at the 4× sample points, as a plane over its exact edge functions:
/// `z₀ + E₁·(z₁ − z₀)/A + E₂·(z₂ − z₀)/A` in `f64`, rounded once to `f32`. Every path that
/// tests or writes a sample's depth (multisampling's SIMD walk over four samples at a time,
/// [`for_each_sampled_pixel`] for masked and blended triangles) evaluates this, so they agree
/// bit for bit; it needs fewer operations per sample than the pixel centers' barycentric
/// form, whose `f32` weights the visibility buffer also stores.
#[derive(Debug, Clone, Copy)]
pub struct DepthPlane {
    /// Depth at vertex 0.
    pub z0: f64,
    /// Change of depth per unit of edge function 1 (opposite vertex 1).
    pub a1: f64,
    /// Change of depth per unit of edge function 2.
    pub a2: f64,
}

impl DepthPlane {
    /// The plane of `tri`, whose doubled fixed-point area is `1 / inv_area`.
    #[inline]
    pub fn new(tri: &ScreenTriangle, inv_area: f64) -> Self {
        let z = tri.z.map(f64::from);
        Self {
            z0: z[0],
            a1: (z[1] - z[0]) * inv_area,
            a2: (z[2] - z[0]) * inv_area,
        }
    }

    /// The depth where edge functions 1 and 2 are `e1` and `e2`.
    #[inline(always)]
    pub fn at(&self, e1: i64, e2: i64) -> f32 {
        (self.z0 + e1 as f64 * self.a1 + e2 as f64 * self.a2) as f32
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

/// Vulkan's standard 4× sample locations as offsets from the pixel center, in 1/256 pixel.
pub const SAMPLE_OFFSETS_4: [(i64, i64); 4] = {
    let s = limner_engine::antialiasing::STANDARD_SAMPLES_4;
    let half = (SUBPIXEL_ONE / 2) as i64;
    let mut o = [(0, 0); 4];
    let mut k = 0;
    while k < 4 {
        o[k] = (s[k].0 as i64 - half, s[k].1 as i64 - half);
        k += 1;
    }
    o
};

/// [`SAMPLE_OFFSETS_4`] in `f64` (exact).
const SAMPLE_OFFSETS_4_F64: [(f64, f64); 4] = {
    let mut o = [(0.0, 0.0); 4];
    let mut k = 0;
    while k < 4 {
        o[k] = (SAMPLE_OFFSETS_4[k].0 as f64, SAMPLE_OFFSETS_4[k].1 as f64);
        k += 1;
    }
    o
};

/// Perspective-correct barycentrics `(b1, b2)` of screen vertices 1 and 2 at the center of
/// pixel `(x, y)`, from the triangle's fixed-point vertices and `1/w`: exactly what the
/// rasterizer stores for a pixel it covers, and extrapolated (weights outside `[0, 1]`) for
/// one it does not, as a GPU interpolates at the pixel center without centroid sampling.
#[inline]
pub fn barycentrics_at_pixel(tri: &ScreenTriangle, x: u32, y: u32) -> [f32; 2] {
    let [x0, x1, x2] = tri.x.map(i64::from);
    let [y0, y1, y2] = tri.y.map(i64::from);
    let area = (x1 - x0) * (y2 - y0) - (x2 - x0) * (y1 - y0);
    if area <= 0 {
        return [0.0; 2];
    }
    let half = i64::from(SUBPIXEL_ONE / 2);
    let (px, py) = (
        (i64::from(x) << SUBPIXEL_BITS) + half,
        (i64::from(y) << SUBPIXEL_BITS) + half,
    );
    let inv_area = 1.0 / area as f64;
    // The same operations as `Coverage::lambda` on the same exact edge values.
    let l1 = (edge_at(x2, y2, x0, y0, px, py) as f64 * inv_area) as f32;
    let l2 = (edge_at(x0, y0, x1, y1, px, py) as f64 * inv_area) as f32;
    super::perspective_correct([1.0 - l1 - l2, l1, l2], tri.inv_w)
}

/// The pixels of `rect` whose standard 4× sample points the triangle's bounding box may
/// contain (the samples lie from 32/256 to 224/256 of a pixel on each axis), or `None`.
#[inline]
pub fn sample_bounding_rect(tri: &ScreenTriangle, rect: PixelRect) -> Option<PixelRect> {
    pixels_whose_points_may_be_inside(tri, rect, 32, 224)
}

/// Calls `covered(x, y, mask, z)` for every pixel of `rect` where the triangle covers at
/// least one of the four standard sample points (bit `s` of `mask` for sample `s`, by the
/// same exact edge functions and top-left rule as pixel centers), with the depth `z` at each
/// sample ([`DepthPlane`]; meaningful where its bit is set).
#[inline]
pub fn for_each_sampled_pixel(
    tri: &ScreenTriangle,
    rect: PixelRect,
    mut covered: impl FnMut(u32, u32, u32, [f32; 4]),
) {
    let [x0, x1, x2] = tri.x.map(i64::from);
    let [y0, y1, y2] = tri.y.map(i64::from);
    let area = (x1 - x0) * (y2 - y0) - (x2 - x0) * (y1 - y0);
    if area <= 0 {
        return;
    }
    let Some(PixelRect {
        x0: bx0,
        y0: by0,
        x1: bx1,
        y1: by1,
    }) = sample_bounding_rect(tri, rect)
    else {
        return;
    };
    let (bx0, by0, bx1, by1) = (
        i64::from(bx0),
        i64::from(by0),
        i64::from(bx1),
        i64::from(by1),
    );
    let one = i64::from(SUBPIXEL_ONE);
    let edges = [
        Edge::new(x1, y1, x2, y2),
        Edge::new(x2, y2, x0, y0),
        Edge::new(x0, y0, x1, y1),
    ];
    let verts = [(x1, y1, x2, y2), (x2, y2, x0, y0), (x0, y0, x1, y1)];
    let plane = DepthPlane::new(tri, 1.0 / area as f64);
    let half = one / 2;
    // Edge values at each sample of the first pixel.
    let origin: [[i64; 3]; 4] = std::array::from_fn(|s| {
        let (ox, oy) = SAMPLE_OFFSETS_4[s];
        let (px, py) = (
            (bx0 << SUBPIXEL_BITS) + half + ox,
            (by0 << SUBPIXEL_BITS) + half + oy,
        );
        std::array::from_fn(|i| {
            let (ax, ay, bx, by) = verts[i];
            edge_at(ax, ay, bx, by, px, py)
        })
    });
    for (row, y) in (by0..by1).enumerate() {
        for (col, x) in (bx0..bx1).enumerate() {
            let (mut mask, mut z) = (0u32, [1.0f32; 4]);
            for s in 0..4 {
                let e: [i64; 3] = std::array::from_fn(|i| {
                    origin[s][i] + edges[i].step_x * col as i64 + edges[i].step_y * row as i64
                });
                if (0..3).all(|i| e[i] >= edges[i].bias) {
                    mask |= 1 << s;
                    z[s] = plane.at(e[1], e[2]);
                }
            }
            if mask != 0 {
                covered(x as u32, y as u32, mask, z);
            }
        }
    }
}
