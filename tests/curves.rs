//! Curves from control points (book ch. 7): exact properties of Bézier curves, B-splines and
//! NURBS, and the typed errors for bad control data.

use limner::LimnerError;
use limner::modeling::curves::{
    BSplineCurve, LagrangeCurve, RationalBezierCurve, basis_function, basis_functions,
    uniform_segment,
};
use limner::modeling::{BezierCurve, Curve, NurbsCurve};
use limner::prelude::*;

/// A deterministic generator for test inputs (xorshift).
struct Rng(u64);
impl Rng {
    fn unit(&mut self) -> f32 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 >> 40) as f32 / (1u64 << 24) as f32
    }
    fn vec3(&mut self, r: f32) -> Vec3 {
        Vec3::new(
            (self.unit() * 2.0 - 1.0) * r,
            (self.unit() * 2.0 - 1.0) * r,
            (self.unit() * 2.0 - 1.0) * r,
        )
    }
}

fn close(a: Vec3, b: Vec3, tol: f32) -> bool {
    (a - b).length() <= tol * (1.0 + a.length().max(b.length()))
}

fn random_curves() -> Vec<BezierCurve> {
    let mut rng = Rng(0x5eed);
    (1..=9)
        .map(|degree| BezierCurve::new((0..=degree).map(|_| rng.vec3(5.0)).collect()).unwrap())
        .collect()
}

#[test]
fn bezier_curves_interpolate_their_end_points_exactly() {
    for c in random_curves() {
        let p = c.control_points();
        assert_eq!(c.point(0.0), p[0]);
        assert_eq!(c.point(1.0), *p.last().unwrap());
        // Tangent to the control polygon at the ends: C'(0) = n (P1 − P0).
        let n = c.degree() as f32;
        assert!(close(c.derivative(0.0), (p[1] - p[0]) * n, 1e-5));
        assert!(close(
            c.derivative(1.0),
            (p[p.len() - 1] - p[p.len() - 2]) * n,
            1e-5
        ));
    }
}

/// Whether `x` is a convex combination of `points`: no plane through `x` has every point
/// strictly on one side. Checked against the planes normal to many directions.
fn in_convex_hull(x: Vec3, points: &[Vec3]) -> bool {
    let mut rng = Rng(77);
    (0..2000).all(|_| {
        let d = rng.vec3(1.0).normalize_or(Vec3::X);
        let max = points.iter().map(|p| p.dot(d)).fold(f32::MIN, f32::max);
        x.dot(d) <= max + 1e-5
    })
}

#[test]
fn bezier_curves_lie_in_the_convex_hull_of_their_control_points() {
    for c in random_curves() {
        let p = c.control_points();
        for k in 0..=50 {
            let x = c.point(k as f32 / 50.0);
            assert!(in_convex_hull(x, &p), "degree {}: {x}", c.degree());
        }
    }
}

#[test]
fn de_casteljau_equals_the_bernstein_form() {
    for c in random_curves() {
        for k in 0..=64 {
            let t = k as f32 / 64.0;
            let (a, b) = (c.point(t), c.point_bernstein(t));
            assert!(close(a, b, 1e-6), "degree {} t {t}: {a} vs {b}", c.degree());
        }
    }
}

#[test]
fn a_split_curve_traces_the_same_points() {
    for c in random_curves() {
        for split in [0.25f32, 0.5, 0.7] {
            let (l, r) = c.split(split);
            assert_eq!((l.degree(), r.degree()), (c.degree(), c.degree()));
            // Both halves meet at C(split).
            assert!(close(l.point(1.0), c.point(split), 1e-6));
            assert!(close(r.point(0.0), c.point(split), 1e-6));
            for k in 0..=32 {
                let s = k as f32 / 32.0;
                assert!(close(l.point(s), c.point(split * s), 1e-5));
                assert!(close(r.point(s), c.point(split + (1.0 - split) * s), 1e-5));
            }
        }
    }
}

#[test]
fn degree_elevation_keeps_the_curve() {
    for c in random_curves() {
        let mut e = c.elevated();
        assert_eq!(e.degree(), c.degree() + 1);
        for _ in 0..3 {
            e = e.elevated();
        }
        assert_eq!(e.degree(), c.degree() + 4);
        for k in 0..=40 {
            let t = k as f32 / 40.0;
            assert!(close(e.point(t), c.point(t), 1e-5), "t {t}");
        }
        // The elevated polygon is closer to the curve: its ends are the same points.
        assert_eq!(e.control_points()[0], c.control_points()[0]);
    }
}

#[test]
fn subdivision_converges_to_the_curve() {
    let c = BezierCurve::new(vec![
        Vec3::ZERO,
        Vec3::new(1.0, 2.0, 0.0),
        Vec3::new(3.0, 2.0, 0.0),
        Vec3::new(4.0, 0.0, 0.0),
    ])
    .unwrap();
    let poly = c.subdivided(6);
    assert_eq!(poly.len(), 64 * 3 + 1);
    // Every 3rd point is a junction of two pieces, on the curve at t = k / 64.
    for (k, p) in poly.iter().step_by(3).enumerate() {
        assert!(close(*p, c.point(k as f32 / 64.0), 1e-6));
    }
}

#[test]
fn arc_length_of_a_straight_bezier_and_of_the_nurbs_circle() {
    let line = BezierCurve::new(vec![
        Vec3::ZERO,
        Vec3::new(1.0, 1.0, 0.0),
        Vec3::new(3.0, 3.0, 0.0),
    ])
    .unwrap();
    assert!((line.arc_length() - 18f32.sqrt()).abs() < 1e-5);
    let circle = NurbsCurve::circle(2.0).unwrap();
    assert!((circle.arc_length() - 4.0 * std::f32::consts::PI).abs() < 1e-5);
    // Tangents of the circle are perpendicular to the radius.
    for k in 0..100 {
        let t = k as f32 / 100.0;
        let tan = circle.tangent(t).unwrap();
        assert!(tan.dot(circle.point(t)).abs() < 1e-5);
    }
}

#[test]
fn every_point_of_the_nurbs_circle_is_at_the_radius() {
    let c = NurbsCurve::circle(1.0).unwrap();
    let (a, b) = c.domain();
    assert_eq!((a, b), (0.0, 1.0));
    for k in 0..=10_000 {
        let t = a + (b - a) * k as f32 / 10_000.0;
        let p = c.point(t);
        assert!(
            (p.length() - 1.0).abs() <= 1e-6,
            "t {t}: {p} at {}",
            p.length()
        );
        assert_eq!(p.z, 0.0);
    }
    assert_eq!(c.point(0.0), Vec3::X);
    assert!(close(c.point(0.25), Vec3::Y, 1e-7));
    // The rational quadratic arc is the same quarter circle.
    let h = std::f32::consts::FRAC_1_SQRT_2;
    let arc = RationalBezierCurve::new(
        vec![Vec3::X, Vec3::new(1.0, 1.0, 0.0), Vec3::Y],
        &[1.0, h, 1.0],
    )
    .unwrap();
    for k in 0..=100 {
        assert!((arc.point(k as f32 / 100.0).length() - 1.0).abs() <= 1e-6);
    }
    let (l, r) = arc.split(0.5);
    assert!((l.point(0.3).length() - 1.0).abs() <= 1e-6);
    assert!((r.elevated().point(0.6).length() - 1.0).abs() <= 1e-6);
}

fn knots_examples() -> Vec<(usize, Vec<f64>)> {
    vec![
        (1, vec![0.0, 0.0, 1.0, 2.0, 3.0, 3.0]),
        (2, vec![0.0, 0.0, 0.0, 1.0, 2.0, 2.0, 3.0, 4.0, 4.0, 4.0]),
        (3, (0..12).map(|i| i as f64).collect()),
        (
            3,
            vec![0.0, 0.0, 0.0, 0.0, 0.3, 0.3, 0.5, 0.9, 1.0, 1.0, 1.0, 1.0],
        ),
    ]
}

#[test]
fn bspline_basis_functions_are_non_negative_and_sum_to_one() {
    for (p, knots) in knots_examples() {
        let count = knots.len() - p - 1;
        let (lo, hi) = (knots[p], knots[count]);
        for k in 0..=500 {
            let t = lo + (hi - lo) * k as f64 / 500.0;
            let n = basis_functions(&knots, p, t);
            assert_eq!(n.len(), count);
            assert!(n.iter().all(|&v| v >= 0.0), "{n:?}");
            let sum: f64 = n.iter().sum();
            assert!((sum - 1.0).abs() < 1e-12, "degree {p} t {t}: {sum}");
            // The stable triangle equals the book's Cox–de Boor recursion.
            for (i, &v) in n.iter().enumerate() {
                let r = basis_function(&knots, p, i, t);
                assert!(
                    (v - r).abs() < 1e-12,
                    "p {p} {knots:?} t {t} i {i}: {v} vs {r}"
                );
            }
            // At most p + 1 are non-zero (local support).
            assert!(n.iter().filter(|&&v| v > 0.0).count() <= p + 1);
        }
    }
}

#[test]
fn uniform_bspline_matrix_forms_equal_de_boor() {
    let mut rng = Rng(3);
    let points: Vec<Vec3> = (0..8).map(|_| rng.vec3(2.0)).collect();
    for degree in 1..=3 {
        let curve = BSplineCurve::uniform(degree, points.clone()).unwrap();
        let (a, b) = curve.domain();
        assert_eq!((a, b), (degree as f32, points.len() as f32));
        for seg in 0..points.len() - degree {
            for k in 0..=10 {
                let u = k as f32 / 10.0;
                let m = uniform_segment(degree, &points[seg..=seg + degree], u).unwrap();
                let d = curve.point(a + seg as f32 + u);
                assert!(close(m, d, 1e-6), "degree {degree} segment {seg} u {u}");
            }
        }
    }
}

#[test]
fn a_cubic_uniform_bspline_is_c2_at_its_knots() {
    let mut rng = Rng(11);
    let points: Vec<Vec3> = (0..9).map(|_| rng.vec3(3.0)).collect();
    let c = BSplineCurve::uniform(3, points).unwrap();
    let (a, b) = c.domain();
    // Interior knots a+1 .. b−1: the pieces of spans k−1 and k meet with equal value, first
    // and second derivatives; the third derivative jumps (it is piecewise constant).
    let mut third_jumps = 0;
    for knot in (a as usize + 1)..(b as usize) {
        let t = knot as f32;
        for order in 0..=2 {
            let left = c.derivative_in_span(order, knot - 1, t);
            let right = c.derivative_in_span(order, knot, t);
            assert!(
                close(left, right, 1e-5),
                "order {order} at {t}: {left} vs {right}"
            );
        }
        if !close(
            c.derivative_in_span(3, knot - 1, t),
            c.derivative_in_span(3, knot, t),
            1e-3,
        ) {
            third_jumps += 1;
        }
    }
    assert!(
        third_jumps > 0,
        "random control points should make C''' jump"
    );
}

#[test]
fn a_clamped_bspline_interpolates_its_ends() {
    let pts = vec![
        Vec3::ZERO,
        Vec3::X,
        Vec3::new(2.0, 1.0, 0.0),
        Vec3::new(3.0, -1.0, 1.0),
        Vec3::Y,
    ];
    let c = BSplineCurve::clamped(3, pts.clone()).unwrap();
    assert_eq!(c.domain(), (0.0, 1.0));
    assert!(close(c.point(0.0), pts[0], 1e-7));
    assert!(close(c.point(1.0), pts[4], 1e-7));
    // With 4 points and degree 3 the clamped B-spline is the Bézier curve.
    let c4 = BSplineCurve::clamped(3, pts[..4].to_vec()).unwrap();
    let bz = BezierCurve::new(pts[..4].to_vec()).unwrap();
    let nurbs = NurbsCurve::from_bezier(&bz);
    for k in 0..=20 {
        let t = k as f32 / 20.0;
        assert!(close(c4.point(t), bz.point(t), 1e-6));
        assert!(close(nurbs.point(t), bz.point(t), 1e-6));
    }
}

#[test]
fn lagrange_interpolation_passes_through_its_points() {
    let pts = vec![
        Vec3::ZERO,
        Vec3::new(1.0, 2.0, 0.0),
        Vec3::new(2.0, -1.0, 0.5),
        Vec3::new(4.0, 0.0, 0.0),
    ];
    let c = LagrangeCurve::new(pts.clone(), vec![0.0, 0.5, 1.5, 2.0]).unwrap();
    for (p, t) in pts.iter().zip([0.0, 0.5, 1.5, 2.0]) {
        assert!(close(c.point(t), *p, 1e-6));
    }
    // Through points on a parabola y = x², it is the parabola.
    let para: Vec<Vec3> = (0..3)
        .map(|i| Vec3::new(i as f32, (i * i) as f32, 0.0))
        .collect();
    let c = LagrangeCurve::new(para, vec![0.0, 1.0, 2.0]).unwrap();
    for k in 0..=20 {
        let x = k as f32 / 10.0;
        assert!(close(c.point(x), Vec3::new(x, x * x, 0.0), 1e-6));
        assert!(close(
            c.derivative_f64(x as f64).as_vec3(),
            Vec3::new(1.0, 2.0 * x, 0.0),
            1e-6
        ));
    }
}

#[test]
fn bad_control_data_gets_typed_errors() {
    // Too few control points (a single point is degree 0).
    assert!(matches!(
        BezierCurve::new(vec![Vec3::ONE]),
        Err(LimnerError::TooFewControlPoints { got: 1, min: 2, .. })
    ));
    assert!(matches!(
        BSplineCurve::uniform(3, vec![Vec3::ZERO; 3]),
        Err(LimnerError::TooFewControlPoints { got: 3, min: 4, .. })
    ));
    // NaN control points.
    assert!(matches!(
        BezierCurve::new(vec![Vec3::ZERO, Vec3::new(f32::NAN, 0.0, 0.0)]),
        Err(LimnerError::NonFiniteControlPoint { index: 1, .. })
    ));
    let mut c = BezierCurve::new(vec![Vec3::ZERO, Vec3::X]).unwrap();
    assert!(matches!(
        c.set_control_point(0, Vec3::splat(f32::INFINITY)),
        Err(LimnerError::NonFiniteControlPoint { .. })
    ));
    // Degree 0.
    assert!(matches!(
        BSplineCurve::uniform(0, vec![Vec3::ZERO; 4]),
        Err(LimnerError::InvalidDegree { degree: 0, .. })
    ));
    // Knots not non-decreasing, wrong count, empty domain.
    let pts = vec![Vec3::ZERO, Vec3::X, Vec3::Y, Vec3::Z];
    let e = BSplineCurve::new(2, pts.clone(), vec![0.0, 0.0, 0.0, 2.0, 1.0, 3.0, 3.0]).unwrap_err();
    assert!(matches!(e, LimnerError::InvalidKnotVector { .. }));
    assert!(e.to_string().contains("non-decreasing"), "{e}");
    assert!(matches!(
        BSplineCurve::new(2, pts.clone(), vec![0.0; 6]),
        Err(LimnerError::InvalidKnotVector { .. })
    ));
    assert!(matches!(
        BSplineCurve::new(1, pts.clone(), vec![0.0, 1.0, 1.0, 1.0, 2.0, 3.0]),
        Err(LimnerError::InvalidKnotVector { .. })
    ));
    // Weights ≤ 0 or NaN.
    let knots = vec![0.0, 0.0, 0.0, 0.5, 1.0, 1.0, 1.0];
    for w in [0.0, -1.0, f32::NAN] {
        assert!(matches!(
            NurbsCurve::new(2, pts.clone(), &[1.0, w, 1.0, 1.0], knots.clone()),
            Err(LimnerError::InvalidWeight { index: 1, .. })
        ));
    }
    assert!(matches!(
        RationalBezierCurve::new(vec![Vec3::ZERO, Vec3::X], &[1.0, 0.0]),
        Err(LimnerError::InvalidWeight { .. })
    ));
    assert!(NurbsCurve::circle(0.0).is_err());
    assert!(NurbsCurve::circle(f32::NAN).is_err());
    // Lagrange parameters must increase strictly.
    assert!(matches!(
        LagrangeCurve::new(vec![Vec3::ZERO, Vec3::X], vec![1.0, 1.0]),
        Err(LimnerError::InvalidKnotVector { .. })
    ));
    // Out-of-range parameters are clamped, never a panic.
    let c = BezierCurve::new(vec![Vec3::ZERO, Vec3::X]).unwrap();
    assert_eq!(c.point(f32::NAN), Vec3::ZERO);
    assert_eq!(c.point(7.0), Vec3::X);
    let (l, _) = c.split(f32::NAN);
    assert_eq!(l.point(1.0), Vec3::ZERO);
}
