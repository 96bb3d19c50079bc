//! Bézier curves of any degree (book 7.2, 7.6): evaluation by de Casteljau's algorithm and
//! by the Bernstein form, subdivision, degree elevation, the hodograph (derivative), and
//! rational Bézier curves (a Bézier curve in homogeneous coordinates, which draws conics
//! exactly).
//!
//! As a component, a [`BezierCurve`] on an entity is tessellated into a polyline mesh by the
//! Modeling stage (`modeling::live`) whenever it changes.

use super::{Curve, MAX_DEGREE, Point, check_points, check_weights, clamp_param, lift, mix};
use bevy_ecs::prelude::*;
use glam::{DVec3, DVec4, Vec2, Vec3};
use limner_engine::error::{LimnerError, Result};

/// De Casteljau's algorithm: repeated linear interpolation of the control polygon at `t`.
/// Numerically the most stable way to evaluate a Bézier curve (every step is a convex
/// combination for `t` in `[0, 1]`, so the result stays in the control points' hull).
pub fn de_casteljau<P: Point>(points: &[P], t: f64) -> P {
    let mut work: Vec<P> = points.to_vec();
    for level in (1..work.len()).rev() {
        for i in 0..level {
            work[i] = mix(work[i], work[i + 1], t);
        }
    }
    work[0]
}

/// De Casteljau on a grid parameter `k / n`, symmetric under reversing the control points:
/// `grid_point(P, k, n) == grid_point(reversed P, n − k, n)` bit for bit. Past the middle
/// it evaluates the reversed polygon at `(n − k) / n`, so both orders compute the same
/// interpolations; shared patch edges traversed in opposite directions then meet exactly.
pub fn de_casteljau_grid<P: Point>(points: &[P], k: u32, n: u32) -> P {
    if 2 * k > n {
        let reversed: Vec<P> = points.iter().rev().copied().collect();
        de_casteljau(&reversed, (n - k) as f64 / n as f64)
    } else {
        de_casteljau(points, k as f64 / n as f64)
    }
}

/// The Bernstein polynomial `B_{n,i}(t) = C(n, i) tⁱ (1 − t)ⁿ⁻ⁱ` (0 for `i > n`).
pub fn bernstein(n: usize, i: usize, t: f64) -> f64 {
    if i > n {
        return 0.0;
    }
    binomial(n, i) * t.powi(i as i32) * (1.0 - t).powi((n - i) as i32)
}

/// `C(n, k)` in `f64` (exact for the degrees accepted here).
fn binomial(n: usize, k: usize) -> f64 {
    let k = k.min(n - k);
    (0..k).fold(1.0, |c, j| c * (n - j) as f64 / (j + 1) as f64)
}

/// The differences `n (P_{i+1} − P_i)`: the control points of the derivative (hodograph).
fn hodograph<P: Point>(points: &[P]) -> Vec<P> {
    let n = (points.len() - 1) as f64;
    points.windows(2).map(|w| (w[1] - w[0]) * n).collect()
}

/// Splits the polygon at `t`: the left and right edges of de Casteljau's triangle.
fn split_points<P: Point>(points: &[P], t: f64) -> (Vec<P>, Vec<P>) {
    let mut work = points.to_vec();
    let n = work.len();
    let mut left = Vec::with_capacity(n);
    let mut right = Vec::with_capacity(n);
    left.push(work[0]);
    right.push(work[n - 1]);
    for level in (1..n).rev() {
        for i in 0..level {
            work[i] = mix(work[i], work[i + 1], t);
        }
        left.push(work[0]);
        right.push(work[level - 1]);
    }
    right.reverse();
    (left, right)
}

/// Degree elevation (book 7.6.1): the `n + 2` points
/// `Q_i = (i / (n+1)) P_{i−1} + (1 − i / (n+1)) P_i` describe the same curve one degree up.
fn elevate_points<P: Point>(points: &[P]) -> Vec<P> {
    let n1 = points.len(); // n + 1
    let mut out = Vec::with_capacity(n1 + 1);
    out.push(points[0]);
    for i in 1..n1 {
        let a = i as f64 / n1 as f64;
        out.push(points[i - 1] * a + points[i] * (1.0 - a));
    }
    out.push(points[n1 - 1]);
    out
}

/// A Bézier curve `C(t) = Σ B_{n,i}(t) P_i`, `t ∈ [0, 1]`, of degree `n = points − 1 ≥ 1`.
/// It starts at the first control point, ends at the last, is tangent to the control
/// polygon there and lies in the convex hull of its control points.
#[derive(Component, Debug, Clone, PartialEq)]
pub struct BezierCurve {
    points: Vec<DVec3>,
}

impl BezierCurve {
    /// A curve through its first and last control points; at least 2 points (degree ≥ 1),
    /// all finite, at most 33 (degree 32).
    pub fn new(points: Vec<Vec3>) -> Result<Self> {
        let points = check_points("Bezier curve", &points, 2)?;
        if points.len() > MAX_DEGREE + 1 {
            return Err(LimnerError::InvalidDegree {
                shape: "Bezier curve",
                degree: points.len() - 1,
                expected: "at most 32",
            });
        }
        Ok(Self { points })
    }

    /// A curve in the plane z = 0.
    pub fn from_2d(points: &[Vec2]) -> Result<Self> {
        Self::new(lift(points))
    }

    /// The degree `n` (one less than the number of control points).
    pub fn degree(&self) -> usize {
        self.points.len() - 1
    }

    /// The control points.
    pub fn control_points(&self) -> Vec<Vec3> {
        self.points.iter().map(|p| p.as_vec3()).collect()
    }

    /// Moves control point `index` (checked like [`BezierCurve::new`]); through `Mut` on a
    /// component this marks the curve changed, so the Modeling stage re-tessellates it.
    pub fn set_control_point(&mut self, index: usize, p: Vec3) -> Result<()> {
        if index >= self.points.len() {
            return Err(LimnerError::InvalidParameter {
                name: "index",
                value: index.to_string(),
                expected: "less than the number of control points",
            });
        }
        self.points[index] = check_points("Bezier curve", &[p], 1)?[0];
        Ok(())
    }

    /// The point at `t ∈ [0, 1]` (clamped) by de Casteljau's algorithm.
    pub fn point(&self, t: f32) -> Vec3 {
        self.point_f64(t as f64).as_vec3()
    }

    /// The point at `t` from the Bernstein form `Σ B_{n,i}(t) P_i` (the same curve as
    /// [`BezierCurve::point`], less stable for high degrees; here to compare).
    pub fn point_bernstein(&self, t: f32) -> Vec3 {
        let t = clamp_param(t as f64, (0.0, 1.0));
        let n = self.degree();
        self.points
            .iter()
            .enumerate()
            .fold(DVec3::ZERO, |sum, (i, &p)| sum + p * bernstein(n, i, t))
            .as_vec3()
    }

    /// The two halves at `t` (clamped to `[0, 1]`; NaN splits at 0): `left` traces `C` on
    /// `[0, t]` and `right` on `[t, 1]`, each reparametrized to `[0, 1]`, both of the same
    /// degree. Their control points are the edges of de Casteljau's triangle.
    pub fn split(&self, t: f32) -> (BezierCurve, BezierCurve) {
        let (l, r) = split_points(&self.points, clamp_param(t as f64, (0.0, 1.0)));
        (Self { points: l }, Self { points: r })
    }

    /// The same curve one degree up (book 7.6.1). The new control polygon lies closer to
    /// the curve; elevating repeatedly makes it converge to the curve.
    pub fn elevated(&self) -> BezierCurve {
        Self {
            points: elevate_points(&self.points),
        }
    }

    /// The control polygon after `depth` rounds of halving (2^depth pieces joined): as
    /// depth grows it converges to the curve quadratically, which is how the book draws
    /// Bézier curves by subdivision.
    pub fn subdivided(&self, depth: u32) -> Vec<Vec3> {
        let mut pieces = vec![self.points.clone()];
        for _ in 0..depth.min(16) {
            pieces = pieces
                .iter()
                .flat_map(|p| {
                    let (l, r) = split_points(p, 0.5);
                    [l, r]
                })
                .collect();
        }
        let mut out: Vec<Vec3> = vec![self.points[0].as_vec3()];
        for piece in &pieces {
            out.extend(piece[1..].iter().map(|p| p.as_vec3()));
        }
        out
    }

    /// The derivative curve (hodograph) `C'(t) = n Σ B_{n−1,i}(t) (P_{i+1} − P_i)`, or
    /// `None` for a straight line (its derivative is a constant, not a curve of degree ≥ 1).
    pub fn hodograph(&self) -> Option<BezierCurve> {
        (self.degree() >= 2).then(|| Self {
            points: hodograph(&self.points),
        })
    }

    /// The derivative `C'(t)`.
    pub fn derivative(&self, t: f32) -> Vec3 {
        self.derivative_f64(t as f64).as_vec3()
    }
}

impl Curve for BezierCurve {
    fn domain_f64(&self) -> (f64, f64) {
        (0.0, 1.0)
    }
    fn point_f64(&self, t: f64) -> DVec3 {
        de_casteljau(&self.points, clamp_param(t, (0.0, 1.0)))
    }
    fn derivative_f64(&self, t: f64) -> DVec3 {
        de_casteljau(&hodograph(&self.points), clamp_param(t, (0.0, 1.0)))
    }
}

/// A rational Bézier curve `C(t) = Σ B_{n,i}(t) w_i P_i / Σ B_{n,i}(t) w_i`: de Casteljau on
/// the homogeneous points `(w P, w)`, then the division. With three points and weights
/// `1, cos θ, 1` it is an exact circular arc of angle 2θ.
#[derive(Component, Debug, Clone, PartialEq)]
pub struct RationalBezierCurve {
    homogeneous: Vec<DVec4>,
}

impl RationalBezierCurve {
    /// At least 2 finite control points and as many weights, each finite and > 0.
    pub fn new(points: Vec<Vec3>, weights: &[f32]) -> Result<Self> {
        let shape = "rational Bezier curve";
        let p = check_points(shape, &points, 2)?;
        if p.len() > MAX_DEGREE + 1 {
            return Err(LimnerError::InvalidDegree {
                shape,
                degree: p.len() - 1,
                expected: "at most 32",
            });
        }
        let w = check_weights(shape, weights, p.len())?;
        Ok(Self {
            homogeneous: p.iter().zip(w).map(|(p, w)| (*p * w).extend(w)).collect(),
        })
    }

    /// The degree.
    pub fn degree(&self) -> usize {
        self.homogeneous.len() - 1
    }

    /// The control points (the homogeneous ones divided by their weights).
    pub fn control_points(&self) -> Vec<Vec3> {
        self.homogeneous
            .iter()
            .map(|h| (h.truncate() / h.w).as_vec3())
            .collect()
    }

    /// The weights.
    pub fn weights(&self) -> Vec<f32> {
        self.homogeneous.iter().map(|h| h.w as f32).collect()
    }

    /// The point at `t ∈ [0, 1]` (clamped).
    pub fn point(&self, t: f32) -> Vec3 {
        self.point_f64(t as f64).as_vec3()
    }

    /// The two halves at `t`, as [`BezierCurve::split`] (rational curves split in
    /// homogeneous coordinates).
    pub fn split(&self, t: f32) -> (RationalBezierCurve, RationalBezierCurve) {
        let (l, r) = split_points(&self.homogeneous, clamp_param(t as f64, (0.0, 1.0)));
        (Self { homogeneous: l }, Self { homogeneous: r })
    }

    /// The same curve one degree up.
    pub fn elevated(&self) -> RationalBezierCurve {
        Self {
            homogeneous: elevate_points(&self.homogeneous),
        }
    }
}

impl Curve for RationalBezierCurve {
    fn domain_f64(&self) -> (f64, f64) {
        (0.0, 1.0)
    }
    fn point_f64(&self, t: f64) -> DVec3 {
        let h = de_casteljau(&self.homogeneous, clamp_param(t, (0.0, 1.0)));
        h.truncate() / h.w
    }
    fn derivative_f64(&self, t: f64) -> DVec3 {
        // C = A / w, so C' = (A' − w' C) / w.
        let t = clamp_param(t, (0.0, 1.0));
        let h = de_casteljau(&self.homogeneous, t);
        let d = de_casteljau(&hodograph(&self.homogeneous), t);
        let c = h.truncate() / h.w;
        (d.truncate() - c * d.w) / h.w
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_support::Rng;

    #[test]
    fn grid_evaluation_is_symmetric_under_reversal_bit_for_bit() {
        let mut rng = Rng(99);
        for degree in 1..=6 {
            let p: Vec<DVec3> = (0..=degree).map(|_| rng.vec3(10.0).as_dvec3()).collect();
            let r: Vec<DVec3> = p.iter().rev().copied().collect();
            for n in [1u32, 2, 7, 8, 33] {
                for k in 0..=n {
                    assert_eq!(
                        de_casteljau_grid(&p, k, n).to_array().map(f64::to_bits),
                        de_casteljau_grid(&r, n - k, n).to_array().map(f64::to_bits),
                        "degree {degree} k {k}/{n}"
                    );
                }
                assert_eq!(de_casteljau_grid(&p, 0, n), p[0]);
                assert_eq!(de_casteljau_grid(&p, n, n), p[degree]);
            }
        }
    }

    #[test]
    fn the_hodograph_is_the_derivative() {
        let c = BezierCurve::new(vec![
            Vec3::ZERO,
            Vec3::new(1.0, 2.0, 0.0),
            Vec3::new(3.0, 0.0, 1.0),
            Vec3::X,
        ])
        .unwrap();
        for k in 1..10 {
            let t = k as f64 / 10.0;
            let h = 1e-6;
            let numeric = (c.point_f64(t + h) - c.point_f64(t - h)) / (2.0 * h);
            assert!((numeric - c.derivative_f64(t)).length() < 1e-6);
        }
        assert!(
            BezierCurve::new(vec![Vec3::ZERO, Vec3::X])
                .unwrap()
                .hodograph()
                .is_none()
        );
    }
}
