//! B-splines (book 7.3–7.5): piecewise polynomial curves of degree `p` over a knot vector.
//! Uniform B-splines (knots 0, 1, 2, …) have the book's matrix forms for the linear,
//! quadratic and cubic cases ([`uniform_segment`]); general B-splines take any
//! non-decreasing knot vector and are evaluated by de Boor's algorithm. The basis functions
//! `N_{i,p}` come from the Cox–de Boor recursion ([`basis_function`]) or, stably, from the
//! triangular scheme of Piegl & Tiller's *The NURBS Book*, A2.2 ([`basis_functions`]).
//!
//! The generic [`Spline`] works on any [`Point`], so NURBS reuse it in homogeneous
//! coordinates (`DVec4`).

use super::{Curve, MAX_DEGREE, Point, check_degree, check_points, clamp_param, lift, mix};
use bevy_ecs::prelude::*;
use glam::{DVec3, Vec2, Vec3};
use limner_engine::error::{LimnerError, Result};

/// A spline of degree `degree` (0 allowed here, for derivatives) over `knots`, with
/// `knots.len() == points.len() + degree + 1`. Unchecked: the public types validate.
#[derive(Debug, Clone, PartialEq)]
pub struct Spline<P> {
    /// Polynomial degree of each piece.
    pub degree: usize,
    /// Control points (de Boor points).
    pub points: Vec<P>,
    /// Non-decreasing knots.
    pub knots: Vec<f64>,
}

/// The knot span `s` with `knots[s] <= t < knots[s + 1]` inside the domain
/// `[knots[degree], knots[count]]`; at the domain's end, the last non-empty span (so the
/// curve is closed on the right).
pub fn find_span(knots: &[f64], degree: usize, count: usize, t: f64) -> usize {
    let (lo, hi) = (knots[degree], knots[count]);
    if t >= hi {
        let mut s = count - 1;
        while s > degree && knots[s] >= knots[s + 1] {
            s -= 1;
        }
        return s;
    }
    if t <= lo {
        let mut s = degree;
        while s + 1 < count && knots[s + 1] <= lo {
            s += 1;
        }
        return s;
    }
    // Binary search for knots[s] <= t < knots[s + 1] in [degree, count).
    let (mut a, mut b) = (degree, count);
    while b - a > 1 {
        let m = (a + b) / 2;
        if t < knots[m] { b = m } else { a = m }
    }
    a
}

impl<P: Point> Spline<P> {
    /// The parameter domain `[knots[p], knots[n]]`.
    pub fn domain(&self) -> (f64, f64) {
        (self.knots[self.degree], self.knots[self.points.len()])
    }

    /// The knot span of `t`.
    pub fn span(&self, t: f64) -> usize {
        find_span(&self.knots, self.degree, self.points.len(), t)
    }

    /// De Boor's algorithm in span `span` (also outside it: the span's polynomial piece
    /// continued, which is how one-sided limits at a knot are taken).
    pub fn eval_in_span(&self, span: usize, t: f64) -> P {
        let p = self.degree;
        de_boor_window(p, &self.points[span - p..=span], &self.knots, span, t)
    }

    /// The point at `t` (clamped to the domain).
    pub fn eval(&self, t: f64) -> P {
        let t = clamp_param(t, self.domain());
        self.eval_in_span(self.span(t), t)
    }

    /// The derivative spline: degree `p − 1`, control points
    /// `p (P_{i+1} − P_i) / (u_{i+p+1} − u_{i+1})`, knots without the first and last. Its
    /// spans are those of this spline minus one. A degree-0 spline's derivative is zero.
    pub fn derivative(&self) -> Spline<P> {
        let p = self.degree;
        if p == 0 {
            let zero = self.points[0] * 0.0;
            return Spline {
                degree: 0,
                points: vec![zero; self.points.len()],
                knots: self.knots.clone(),
            };
        }
        let points = (0..self.points.len() - 1)
            .map(|i| {
                let h = self.knots[i + p + 1] - self.knots[i + 1];
                let d = self.points[i + 1] - self.points[i];
                if h > 0.0 { d * (p as f64 / h) } else { d * 0.0 }
            })
            .collect();
        Spline {
            degree: p - 1,
            points,
            knots: self.knots[1..self.knots.len() - 1].to_vec(),
        }
    }

    /// `(C(t), C'(t))`.
    pub fn eval_with_derivative(&self, t: f64) -> (P, P) {
        let t = clamp_param(t, self.domain());
        let span = self.span(t);
        let p = self.degree;
        value_and_slope(p, &self.points[span - p..=span], &self.knots, span, t)
    }
}

/// De Boor's algorithm on the `degree + 1` control points `window = P[span − p ..= span]`
/// of knot span `span` (The NURBS Book A3.1 in the triangular form), without allocating
/// for degrees up to 7.
pub fn de_boor_window<P: Point>(p: usize, window: &[P], knots: &[f64], span: usize, t: f64) -> P {
    let mut small = [window[0]; 8];
    let mut large;
    let d: &mut [P] = if p < 8 {
        small[..=p].copy_from_slice(window);
        &mut small[..=p]
    } else {
        large = window.to_vec();
        &mut large
    };
    for r in 1..=p {
        for j in (r..=p).rev() {
            let i = j + span - p;
            let denom = knots[i + p + 1 - r] - knots[i];
            let alpha = if denom > 0.0 {
                (t - knots[i]) / denom
            } else {
                0.0
            };
            d[j] = mix(d[j - 1], d[j], alpha);
        }
    }
    d[p]
}

/// The point and the first derivative on the window of span `span`: the derivative's
/// `p` control points `p (P_{i+1} − P_i) / (u_{i+p+1} − u_{i+1})` are de Boor points of
/// degree `p − 1` over the knots without the first one (so its span is `span − 1`).
pub fn value_and_slope<P: Point>(
    p: usize,
    window: &[P],
    knots: &[f64],
    span: usize,
    t: f64,
) -> (P, P) {
    let value = de_boor_window(p, window, knots, span, t);
    if p == 0 {
        return (value, window[0] * 0.0);
    }
    let mut small = [window[0]; 8];
    let mut large;
    let d: &mut [P] = if p <= 8 {
        &mut small[..p]
    } else {
        large = window[..p].to_vec();
        &mut large
    };
    for j in 0..p {
        let i = span - p + j;
        let h = knots[i + p + 1] - knots[i + 1];
        let diff = window[j + 1] - window[j];
        d[j] = if h > 0.0 {
            diff * (p as f64 / h)
        } else {
            diff * 0.0
        };
    }
    (value, de_boor_window(p - 1, d, &knots[1..], span - 1, t))
}

/// Checks a knot vector for `count` control points of degree `degree`: length
/// `count + degree + 1`, finite, non-decreasing, no knot repeated more than `degree + 1`
/// times, and a non-empty domain `knots[degree] < knots[count]`.
pub(crate) fn check_knots(
    shape: &'static str,
    degree: usize,
    count: usize,
    knots: &[f32],
) -> Result<Vec<f64>> {
    let err = |message: String| LimnerError::InvalidKnotVector { shape, message };
    if knots.len() != count + degree + 1 {
        return Err(err(format!(
            "{} knots for {count} control points of degree {degree} (needs {})",
            knots.len(),
            count + degree + 1
        )));
    }
    if let Some(i) = knots.iter().position(|k| !k.is_finite()) {
        return Err(err(format!("knot {i} = {} is not finite", knots[i])));
    }
    for (i, w) in knots.windows(2).enumerate() {
        if w[1] < w[0] {
            return Err(err(format!(
                "knots must be non-decreasing: knot {i} = {} > knot {} = {}",
                w[0],
                i + 1,
                w[1]
            )));
        }
    }
    let mut run = 1;
    for (i, w) in knots.windows(2).enumerate() {
        run = if w[0] == w[1] { run + 1 } else { 1 };
        if run > degree + 1 {
            return Err(err(format!(
                "knot {} = {} is repeated more than degree + 1 = {} times",
                i + 1,
                w[1],
                degree + 1
            )));
        }
    }
    if knots[degree] >= knots[count] {
        return Err(err(format!(
            "empty domain: knot {degree} = {} is not below knot {count} = {}",
            knots[degree], knots[count]
        )));
    }
    Ok(knots.iter().map(|&k| k as f64).collect())
}

/// The uniform knot vector `0, 1, …, count + degree` (domain `[degree, count]`).
pub fn uniform_knots(degree: usize, count: usize) -> Vec<f32> {
    (0..count + degree + 1).map(|i| i as f32).collect()
}

/// The clamped ("open") uniform knot vector on `[0, 1]`: `degree + 1` zeros, equal steps,
/// `degree + 1` ones, so the curve starts and ends at its first and last control points.
pub fn clamped_knots(degree: usize, count: usize) -> Vec<f32> {
    let inner = count.saturating_sub(degree); // number of spans
    (0..count + degree + 1)
        .map(|i| {
            if i <= degree {
                0.0
            } else if i >= count {
                1.0
            } else {
                (i - degree) as f32 / inner as f32
            }
        })
        .collect()
}

/// The Cox–de Boor recursion, the book's definition of the basis:
/// `N_{i,0}(t) = 1` on `[u_i, u_{i+1})`, and
/// `N_{i,p} = (t − u_i)/(u_{i+p} − u_i) N_{i,p−1} + (u_{i+p+1} − t)/(u_{i+p+1} − u_{i+1}) N_{i+1,p−1}`
/// (a term with a zero denominator is 0). At the domain's right end the last non-empty
/// interval is taken as closed, so the basis sums to 1 on the whole domain.
pub fn basis_function(knots: &[f64], degree: usize, i: usize, t: f64) -> f64 {
    let count = knots.len() - degree - 1;
    let last = find_span(knots, degree, count, knots[count]);
    fn rec(k: &[f64], i: usize, p: usize, t: f64, last: usize, end: f64) -> f64 {
        if p == 0 {
            // At the domain's end only the last span counts (an unclamped knot vector
            // has half-open intervals beyond it that would count too).
            let inside = if t == end {
                i == last
            } else {
                k[i] <= t && t < k[i + 1]
            };
            return if inside { 1.0 } else { 0.0 };
        }
        let mut sum = 0.0;
        let d1 = k[i + p] - k[i];
        if d1 > 0.0 {
            sum += (t - k[i]) / d1 * rec(k, i, p - 1, t, last, end);
        }
        let d2 = k[i + p + 1] - k[i + 1];
        if d2 > 0.0 {
            sum += (k[i + p + 1] - t) / d2 * rec(k, i + 1, p - 1, t, last, end);
        }
        sum
    }
    rec(knots, i, degree, t, last, knots[count])
}

/// All basis functions `N_{0,p}(t) … N_{n−1,p}(t)` at `t` (clamped to the domain), by the
/// triangular scheme (The NURBS Book A2.2): only the `p + 1` of the knot span are non-zero.
/// They are non-negative and sum to 1 (partition of unity).
pub fn basis_functions(knots: &[f64], degree: usize, t: f64) -> Vec<f64> {
    let count = knots.len() - degree - 1;
    let t = clamp_param(t, (knots[degree], knots[count]));
    let span = find_span(knots, degree, count, t);
    let p = degree;
    let mut n = vec![0.0; p + 1];
    let (mut left, mut right) = (vec![0.0; p + 1], vec![0.0; p + 1]);
    n[0] = 1.0;
    for j in 1..=p {
        left[j] = t - knots[span + 1 - j];
        right[j] = knots[span + j] - t;
        let mut saved = 0.0;
        for r in 0..j {
            let denom = right[r + 1] + left[j - r];
            let temp = if denom > 0.0 { n[r] / denom } else { 0.0 };
            n[r] = saved + right[r + 1] * temp;
            saved = left[j - r] * temp;
        }
        n[j] = saved;
    }
    let mut all = vec![0.0; count];
    for (j, v) in n.into_iter().enumerate() {
        all[span - p + j] = v;
    }
    all
}

/// One segment of a uniform B-spline in the book's matrix form (7.3), `u ∈ [0, 1]`, from
/// `degree + 1` consecutive control points: linear `(1−u) P0 + u P1`; quadratic
/// `½ [u² u 1] M₂ P`; cubic `⅙ [u³ u² u 1] M₃ P` with
/// `M₃ = [[−1 3 −3 1] [3 −6 3 0] [−3 0 3 0] [1 4 1 0]]`.
pub fn uniform_segment(degree: usize, points: &[Vec3], u: f32) -> Result<Vec3> {
    if !(1..=3).contains(&degree) {
        return Err(LimnerError::InvalidDegree {
            shape: "uniform B-spline segment",
            degree,
            expected: "1, 2 or 3 (the matrix forms)",
        });
    }
    let p = check_points("uniform B-spline segment", points, degree + 1)?;
    let u = u as f64;
    let weights: Vec<f64> = match degree {
        1 => vec![1.0 - u, u],
        2 => vec![
            0.5 * (u * u - 2.0 * u + 1.0),
            0.5 * (-2.0 * u * u + 2.0 * u + 1.0),
            0.5 * u * u,
        ],
        _ => {
            let (u2, u3) = (u * u, u * u * u);
            vec![
                (-u3 + 3.0 * u2 - 3.0 * u + 1.0) / 6.0,
                (3.0 * u3 - 6.0 * u2 + 4.0) / 6.0,
                (-3.0 * u3 + 3.0 * u2 + 3.0 * u + 1.0) / 6.0,
                u3 / 6.0,
            ]
        }
    };
    Ok(weights
        .iter()
        .zip(&p)
        .fold(DVec3::ZERO, |s, (w, q)| s + *q * *w)
        .as_vec3())
}

/// A B-spline curve `C(t) = Σ N_{i,p}(t) P_i` over a non-decreasing knot vector.
#[derive(Component, Debug, Clone, PartialEq)]
pub struct BSplineCurve {
    spline: Spline<DVec3>,
}

impl BSplineCurve {
    /// Degree `degree` in `1..=32`, at least `degree + 1` finite control points, and
    /// `points + degree + 1` knots (finite, non-decreasing, none repeated more than
    /// `degree + 1` times, a non-empty domain).
    pub fn new(degree: usize, points: Vec<Vec3>, knots: Vec<f32>) -> Result<Self> {
        let shape = "B-spline curve";
        let degree = check_degree(shape, degree, MAX_DEGREE)?;
        let points = check_points(shape, &points, degree + 1)?;
        let knots = check_knots(shape, degree, points.len(), &knots)?;
        Ok(Self {
            spline: Spline {
                degree,
                points,
                knots,
            },
        })
    }

    /// A uniform B-spline (book 7.3): knots `0, 1, 2, …`, domain `[degree, points]`; it does
    /// not reach its end control points (each segment is `uniform_segment` of `degree + 1`
    /// consecutive points).
    pub fn uniform(degree: usize, points: Vec<Vec3>) -> Result<Self> {
        let knots = uniform_knots(degree, points.len());
        Self::new(degree, points, knots)
    }

    /// A clamped uniform B-spline on `[0, 1]` that starts and ends at its end points.
    pub fn clamped(degree: usize, points: Vec<Vec3>) -> Result<Self> {
        let knots = clamped_knots(degree, points.len());
        Self::new(degree, points, knots)
    }

    /// A uniform B-spline in the plane z = 0.
    pub fn uniform_2d(degree: usize, points: &[Vec2]) -> Result<Self> {
        Self::uniform(degree, lift(points))
    }

    /// The degree.
    pub fn degree(&self) -> usize {
        self.spline.degree
    }

    /// The knots.
    pub fn knots(&self) -> Vec<f32> {
        self.spline.knots.iter().map(|&k| k as f32).collect()
    }

    /// The control points.
    pub fn control_points(&self) -> Vec<Vec3> {
        self.spline.points.iter().map(|p| p.as_vec3()).collect()
    }

    /// The parameter domain.
    pub fn domain(&self) -> (f32, f32) {
        let (a, b) = self.spline.domain();
        (a as f32, b as f32)
    }

    /// The point at `t` (clamped to the domain), by de Boor's algorithm.
    pub fn point(&self, t: f32) -> Vec3 {
        self.spline.eval(t as f64).as_vec3()
    }

    /// The `order`-th derivative at `t`, evaluated on the polynomial piece of knot span
    /// `span` (so `span − 1` and `span` give the left and right limits at knot `span`).
    /// `order` 0 is the point itself; spans outside the curve's are clamped.
    pub fn derivative_in_span(&self, order: usize, span: usize, t: f32) -> Vec3 {
        let s = &self.spline;
        let span = span.clamp(s.degree, s.points.len() - 1);
        let mut d = s.clone();
        for _ in 0..order {
            d = d.derivative();
        }
        // Each derivative drops the first knot, shifting the span index down by one.
        let shifted = span.saturating_sub(order.min(s.degree));
        if order > s.degree {
            return Vec3::ZERO;
        }
        d.eval_in_span(shifted, t as f64).as_vec3()
    }

    /// The underlying spline (for the surfaces built from curves).
    pub fn spline(&self) -> &Spline<DVec3> {
        &self.spline
    }
}

impl Curve for BSplineCurve {
    fn domain_f64(&self) -> (f64, f64) {
        self.spline.domain()
    }
    fn point_f64(&self, t: f64) -> DVec3 {
        self.spline.eval(t)
    }
    fn derivative_f64(&self, t: f64) -> DVec3 {
        self.spline.eval_with_derivative(t).1
    }
}
