//! Curves described by a few control points (book ch. 7): Bézier curves ([`bezier`]),
//! Lagrange interpolation ([`lagrange`]), B-splines ([`bspline`]) and NURBS ([`nurbs`]).
//!
//! The control points are stored and evaluated in `f64` (`DVec3`): de Casteljau's and de
//! Boor's recurrences subtract nearby values, and rational curves divide by the weight, so
//! doing the arithmetic in double precision keeps an `f32` result exact to its last bits
//! (an `f32` circle of radius 1 stays within 1e-7 of radius 1). 2D curves are curves in the
//! plane z = 0 (`from_2d` constructors).
//!
//! Every curve implements [`Curve`]: a parameter domain, points and first derivatives, from
//! which tangents, arc length and polylines follow.

pub mod bezier;
pub mod bspline;
pub mod lagrange;
pub mod nurbs;

pub use bezier::{BezierCurve, RationalBezierCurve, bernstein};
pub use bspline::{BSplineCurve, basis_function, basis_functions, find_span, uniform_segment};
pub use lagrange::LagrangeCurve;
pub use nurbs::NurbsCurve;

use glam::{DVec3, Vec2, Vec3};
use limner_engine::error::{LimnerError, Result};
use std::ops::{Add, Mul, Sub};

/// What de Casteljau's and de Boor's recurrences need of a point: affine combinations.
/// Implemented for `DVec3` (points) and `DVec4` (homogeneous points of rational curves).
pub trait Point: Copy + Add<Output = Self> + Sub<Output = Self> + Mul<f64, Output = Self> {}
impl<T> Point for T where T: Copy + Add<Output = T> + Sub<Output = T> + Mul<f64, Output = T> {}

/// `a (1 − t) + b t`, written so that it is symmetric: `mix(a, b, ½) == mix(b, a, ½)` bit for
/// bit (float addition commutes), `mix(a, b, 0) == a` and `mix(a, b, 1) == b` exactly. The
/// surface tessellator relies on this for crack-free shared patch edges.
#[inline]
pub fn mix<P: Point>(a: P, b: P, t: f64) -> P {
    a * (1.0 - t) + b * t
}

/// A parametric curve `C(t)` on a closed domain.
pub trait Curve {
    /// The parameter interval `[t0, t1]`.
    fn domain_f64(&self) -> (f64, f64);
    /// The point at `t` (clamped to the domain).
    fn point_f64(&self, t: f64) -> DVec3;
    /// The first derivative `C'(t)` (clamped to the domain).
    fn derivative_f64(&self, t: f64) -> DVec3;

    /// The unit tangent at `t`, or `None` where the derivative vanishes (a cusp or a
    /// degenerate curve).
    fn tangent(&self, t: f32) -> Option<Vec3> {
        self.derivative_f64(t as f64)
            .try_normalize()
            .map(|d| d.as_vec3())
    }

    /// The length of the curve between parameters `a` and `b` (`a <= b`, both clamped to
    /// the domain): `∫ |C'(t)| dt` by adaptive 5-point Gauss–Legendre quadrature, refined
    /// until two levels agree to 1e-10 relative.
    fn arc_length_between(&self, a: f64, b: f64) -> f64 {
        let (t0, t1) = self.domain_f64();
        let (a, b) = (clamp(a, t0, t1), clamp(b, t0, t1));
        if b <= a {
            return 0.0;
        }
        let speed = |t: f64| self.derivative_f64(t).length();
        // Start from 16 pieces so that a wiggly curve is not mistaken for a flat one.
        let n = 16;
        (0..n)
            .map(|i| {
                let (x0, x1) = (
                    a + (b - a) * i as f64 / n as f64,
                    a + (b - a) * (i + 1) as f64 / n as f64,
                );
                adaptive_gauss(&speed, x0, x1, gauss5(&speed, x0, x1), 24)
            })
            .sum()
    }

    /// The length of the whole curve.
    fn arc_length(&self) -> f32 {
        let (t0, t1) = self.domain_f64();
        self.arc_length_between(t0, t1) as f32
    }

    /// `segments + 1` points at equal parameter steps over the domain (ends included);
    /// `segments` is clamped to `1..=2^20`.
    fn polyline(&self, segments: u32) -> Vec<Vec3> {
        let (t0, t1) = self.domain_f64();
        let n = segments.clamp(1, 1 << 20);
        (0..=n)
            .map(|i| {
                let t = if i == n {
                    t1
                } else {
                    t0 + (t1 - t0) * i as f64 / n as f64
                };
                self.point_f64(t).as_vec3()
            })
            .collect()
    }
}

fn clamp(t: f64, lo: f64, hi: f64) -> f64 {
    if t.is_nan() { lo } else { t.clamp(lo, hi) }
}

/// Clamps a parameter to `[lo, hi]`; NaN becomes `lo`, so evaluation never panics.
pub(crate) fn clamp_param(t: f64, (lo, hi): (f64, f64)) -> f64 {
    clamp(t, lo, hi)
}

/// 5-point Gauss–Legendre quadrature of `f` over `[a, b]` (exact for polynomials of degree 9).
fn gauss5(f: &impl Fn(f64) -> f64, a: f64, b: f64) -> f64 {
    const X: [f64; 5] = [
        0.0,
        -0.538_469_310_105_683_1,
        0.538_469_310_105_683_1,
        -0.906_179_845_938_664,
        0.906_179_845_938_664,
    ];
    const W: [f64; 5] = [
        0.568_888_888_888_888_9,
        0.478_628_670_499_366_5,
        0.478_628_670_499_366_5,
        0.236_926_885_056_189_1,
        0.236_926_885_056_189_1,
    ];
    let (m, h) = ((a + b) * 0.5, (b - a) * 0.5);
    h * X.iter().zip(W).map(|(x, w)| w * f(m + h * x)).sum::<f64>()
}

fn adaptive_gauss(f: &impl Fn(f64) -> f64, a: f64, b: f64, whole: f64, depth: u32) -> f64 {
    let m = (a + b) * 0.5;
    let (left, right) = (gauss5(f, a, m), gauss5(f, m, b));
    if depth == 0 || (left + right - whole).abs() <= 1e-10 * (left + right).abs().max(1e-300) {
        left + right
    } else {
        adaptive_gauss(f, a, m, left, depth - 1) + adaptive_gauss(f, m, b, right, depth - 1)
    }
}

/// Control points as `DVec3`, checked: at least `min` of them, all finite.
pub(crate) fn check_points(shape: &'static str, points: &[Vec3], min: usize) -> Result<Vec<DVec3>> {
    if points.len() < min {
        return Err(LimnerError::TooFewControlPoints {
            shape,
            got: points.len(),
            min,
        });
    }
    points
        .iter()
        .enumerate()
        .map(|(index, p)| {
            if p.is_finite() {
                Ok(p.as_dvec3())
            } else {
                Err(LimnerError::NonFiniteControlPoint {
                    shape,
                    index,
                    value: format!("{p}"),
                })
            }
        })
        .collect()
}

/// Weights as `f64`, checked finite and > 0, one per control point.
pub(crate) fn check_weights(
    shape: &'static str,
    weights: &[f32],
    count: usize,
) -> Result<Vec<f64>> {
    if weights.len() != count {
        return Err(LimnerError::AttributeLength {
            attribute: "weights",
            len: weights.len(),
            vertex_count: count,
        });
    }
    weights
        .iter()
        .enumerate()
        .map(|(index, &w)| {
            if w.is_finite() && w > 0.0 {
                Ok(w as f64)
            } else {
                Err(LimnerError::InvalidWeight {
                    shape,
                    index,
                    value: w,
                })
            }
        })
        .collect()
}

/// A degree in `1..=max`.
pub(crate) fn check_degree(shape: &'static str, degree: usize, max: usize) -> Result<usize> {
    if degree == 0 {
        return Err(LimnerError::InvalidDegree {
            shape,
            degree,
            expected: "a degree >= 1 (degree 0 is a set of points, not a curve)",
        });
    }
    if degree > max {
        return Err(LimnerError::InvalidDegree {
            shape,
            degree,
            expected: "at most 32",
        });
    }
    Ok(degree)
}

/// The largest degree accepted (higher degrees only amplify rounding; nobody needs them).
pub(crate) const MAX_DEGREE: usize = 32;

/// Lifts 2D points into the plane z = 0.
pub(crate) fn lift(points: &[Vec2]) -> Vec<Vec3> {
    points.iter().map(|p| p.extend(0.0)).collect()
}

/// A [`FollowPath`](limner_engine::FollowPath) along `curve`: the curve as a polyline of
/// `segments` equal parameter steps, travelled at constant speed (by arc length) in
/// `duration` seconds. The animation helpers move along polylines; this is how a curve of
/// the Modeling stage becomes one.
pub fn follow_curve(
    curve: &impl Curve,
    segments: u32,
    duration: f32,
    repeat: limner_engine::Repeat,
) -> Result<limner_engine::FollowPath> {
    if !(duration > 0.0 && duration.is_finite()) {
        return Err(LimnerError::InvalidParameter {
            name: "follow_curve.duration",
            value: duration.to_string(),
            expected: "finite and > 0",
        });
    }
    Ok(limner_engine::FollowPath {
        points: curve.polyline(segments),
        duration,
        repeat,
    })
}
