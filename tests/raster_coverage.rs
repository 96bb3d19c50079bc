//! Coverage under the Vulkan rasterization rules: pixel centers at (x + ½, y + ½), 8 sub-pixel
//! bits, the top-left rule, watertight shared edges. The reference here decides "inside" by
//! a different route than the rasterizer: it nudges the sample point by an infinitesimal
//! (ε, ε²) (right, then down) and asks whether the nudged point is strictly inside, using
//! exact i128 arithmetic and edge gradients measured by finite differences.

use limner::engine::pipeline::ScreenTriangle;
use limner::systems::scan_conversion::for_each_covered_pixel;
use proptest::prelude::*;

/// Builds a rasterizer triangle from fixed-point vertices, in the winding the rasterizer
/// expects (positive area with y down); `None` if degenerate.
fn tri(v: [(i32, i32); 3]) -> Option<ScreenTriangle> {
    let area = area2(v);
    if area == 0 {
        return None;
    }
    let v = if area > 0 { v } else { [v[0], v[2], v[1]] };
    Some(ScreenTriangle {
        x: v.map(|p| p.0),
        y: v.map(|p| p.1),
        z: [0.5; 3],
        inv_w: [1.0; 3],
    })
}

fn area2(v: [(i32, i32); 3]) -> i128 {
    let [(x0, y0), (x1, y1), (x2, y2)] = v.map(|(x, y)| (i128::from(x), i128::from(y)));
    (x1 - x0) * (y2 - y0) - (x2 - x0) * (y1 - y0)
}

/// Side of point p relative to the directed line a→b (exact, in 1/256 pixel units).
fn side(a: (i32, i32), b: (i32, i32), p: (i128, i128)) -> i128 {
    let (ax, ay, bx, by) = (
        i128::from(a.0),
        i128::from(a.1),
        i128::from(b.0),
        i128::from(b.1),
    );
    (bx - ax) * (p.1 - ay) - (by - ay) * (p.0 - ax)
}

/// Whether the pixel center (px, py) (pixel units) is inside the triangle, ties broken by
/// nudging the point by (ε, ε²).
fn reference_inside(v: [(i32, i32); 3], px: i64, py: i64) -> bool {
    let orient = area2(v).signum();
    if orient == 0 {
        return false;
    }
    let c = (i128::from(px) * 256 + 128, i128::from(py) * 256 + 128);
    (0..3).all(|i| {
        let (a, b) = (v[i], v[(i + 1) % 3]);
        let f = |p: (i128, i128)| side(a, b, p) * orient;
        let value = f(c);
        let grad_x = f((c.0 + 1, c.1)) - value;
        let grad_y = f((c.0, c.1 + 1)) - value;
        // Sign of value + ε·grad_x + ε²·grad_y for infinitesimal ε > 0.
        value > 0 || (value == 0 && (grad_x > 0 || (grad_x == 0 && grad_y > 0)))
    })
}

fn coverage(tris: &[ScreenTriangle], w: u32, h: u32) -> Vec<u32> {
    let mut hits = vec![0u32; (w * h) as usize];
    for t in tris {
        for_each_covered_pixel(t, w, h, |x, y, l| {
            assert!(x < w && y < h);
            assert!((l[0] + l[1] + l[2] - 1.0).abs() < 1e-4);
            hits[(y * w + x) as usize] += 1;
        });
    }
    hits
}

const S: i32 = 256; // one pixel in fixed point

#[test]
fn screen_filling_quad_covers_every_pixel_exactly_once() {
    for (w, h) in [(1, 1), (37, 23), (64, 64), (200, 3)] {
        let (fw, fh) = (w as i32 * S, h as i32 * S);
        let quads = [
            [
                tri([(0, 0), (fw, 0), (fw, fh)]).unwrap(),
                tri([(0, 0), (fw, fh), (0, fh)]).unwrap(),
            ],
            [
                tri([(0, 0), (fw, 0), (0, fh)]).unwrap(),
                tri([(fw, 0), (fw, fh), (0, fh)]).unwrap(),
            ],
        ];
        for quad in quads {
            let hits = coverage(&quad, w, h);
            assert!(
                hits.iter().all(|&n| n == 1),
                "{w}x{h}: {:?}",
                hits.iter().filter(|&&n| n != 1).count()
            );
        }
    }
}

#[test]
fn top_left_rule_on_pixel_aligned_edges() {
    // A 4×4-pixel square whose edges run exactly through pixel centers (at 0.5 and 4.5):
    // the top and left edges' centers are included, the bottom and right ones are not,
    // so exactly 4×4 centers are covered: x, y in 0..4.
    let (a, b) = (S / 2, 4 * S + S / 2);
    let sq = [
        tri([(a, a), (b, a), (b, b)]).unwrap(),
        tri([(a, a), (b, b), (a, b)]).unwrap(),
    ];
    let hits = coverage(&sq, 8, 8);
    for y in 0..8 {
        for x in 0..8 {
            let expected = u32::from(x < 4 && y < 4);
            assert_eq!(hits[(y * 8 + x) as usize], expected, "pixel ({x}, {y})");
        }
    }
}

#[test]
fn known_counts() {
    // Right triangle with legs of 10 px on pixel corners: centers (x+½, y+½) with
    // x + y + 1 < 10 strictly, plus the hypotenuse ties, which lie on a right/bottom edge
    // (excluded): 45 centers. Independently: sum over rows y of (9 − y) for y in 0..9.
    let t = tri([(0, 0), (10 * S, 0), (0, 10 * S)]).unwrap();
    let hits = coverage(&[t], 16, 16);
    assert_eq!(hits.iter().sum::<u32>(), (0..9).map(|y| 9 - y).sum::<u32>());
    // A sliver thinner than a pixel between centers covers nothing.
    let sliver = tri([(10, 10), (15 * S, 20), (10, 60)]).unwrap();
    assert_eq!(coverage(&[sliver], 16, 16).iter().sum::<u32>(), 0);
}

/// Fixed-point coordinates, mixing arbitrary sub-pixel positions with positions on pixel
/// centers and corners so that edges often pass exactly through sample points.
fn coord(max_px: i32) -> impl Strategy<Value = i32> {
    prop_oneof![
        (-8 * S..(max_px + 8) * S),
        (-8..max_px + 8).prop_map(|p| p * S + S / 2),
        (-8..max_px + 8).prop_map(|p| p * S),
        (-16..(max_px + 8) * 2).prop_map(|p| p * S / 2),
    ]
}

fn point(max_px: i32) -> impl Strategy<Value = (i32, i32)> {
    (coord(max_px), coord(max_px))
}

const W: u32 = 40;
const H: u32 = 32;

proptest! {
    #![proptest_config(ProptestConfig { cases: 400, ..ProptestConfig::default() })]

    /// A triangle covers exactly the centers the reference says are inside it.
    #[test]
    fn covered_count_equals_reference(a in point(W as i32), b in point(W as i32), c in point(H as i32)) {
        let v = [a, b, c];
        let Some(t) = tri(v) else { return Ok(()) };
        let hits = coverage(&[t], W, H);
        for y in 0..H {
            for x in 0..W {
                let expected = u32::from(reference_inside(v, i64::from(x), i64::from(y)));
                prop_assert_eq!(hits[(y * W + x) as usize], expected, "pixel ({}, {}) of {:?}", x, y, v);
            }
        }
    }

    /// Two triangles sharing an edge a–b, on opposite sides of it, cover every pixel of their
    /// union exactly once: no pixel twice, none of the union's interior (the open shared edge
    /// included) missed.
    #[test]
    fn shared_edges_are_watertight(a in point(W as i32), b in point(H as i32), c in point(W as i32), d in point(H as i32)) {
        let s_c = side(a, b, (i128::from(c.0), i128::from(c.1)));
        let s_d = side(a, b, (i128::from(d.0), i128::from(d.1)));
        prop_assume!(s_c != 0 && s_d != 0 && s_c.signum() != s_d.signum());
        let (v1, v2) = ([a, b, c], [b, a, d]);
        let hits = coverage(&[tri(v1).unwrap(), tri(v2).unwrap()], W, H);
        for y in 0..H {
            for x in 0..W {
                let n = hits[(y * W + x) as usize];
                prop_assert!(n <= 1, "pixel ({}, {}) hit {} times", x, y, n);
                let expected = u32::from(reference_inside(v1, x.into(), y.into())) + u32::from(reference_inside(v2, x.into(), y.into()));
                prop_assert_eq!(n, expected);
                // Centers strictly on the open shared edge, strictly inside the other edges of
                // both triangles, must be drawn once.
                let p = (i128::from(x) * 256 + 128, i128::from(y) * 256 + 128);
                let on_edge = side(a, b, p) == 0;
                let strictly = |v: [(i32, i32); 3]| {
                    let o = area2(v).signum();
                    [(1, 2), (2, 0)].iter().all(|&(i, j)| side(v[i], v[j], p) * o > 0)
                };
                if on_edge && strictly(v1) && strictly(v2) {
                    prop_assert_eq!(n, 1, "center ({}, {}) on the shared edge", x, y);
                }
            }
        }
    }
}
