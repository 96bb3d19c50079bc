//! NURBS curves (book 7.5): B-splines in homogeneous coordinates, `C(t) = Σ N_{i,p} w_i P_i
//! / Σ N_{i,p} w_i`. The rational form draws conics exactly: [`NurbsCurve::circle`] is the
//! classic circle of four rational quadratic arcs (nine control points, corner weights
//! `√2 / 2`), every point of which is at exactly the radius.

use super::bezier::{BezierCurve, RationalBezierCurve};
use super::bspline::{BSplineCurve, Spline, check_knots};
use super::{Curve, MAX_DEGREE, check_degree, check_points, check_weights};
use bevy_ecs::prelude::*;
use glam::{DVec3, DVec4, Vec3};
use limner_engine::error::{LimnerError, Result};

/// A non-uniform rational B-spline curve.
#[derive(Component, Debug, Clone, PartialEq)]
pub struct NurbsCurve {
    /// The spline of homogeneous points `(w P, w)`.
    spline: Spline<DVec4>,
}

impl NurbsCurve {
    /// Degree in `1..=32`, at least `degree + 1` finite control points, one weight per point
    /// (finite and > 0) and `points + degree + 1` knots (finite, non-decreasing).
    pub fn new(degree: usize, points: Vec<Vec3>, weights: &[f32], knots: Vec<f32>) -> Result<Self> {
        let shape = "NURBS curve";
        let degree = check_degree(shape, degree, MAX_DEGREE)?;
        let p = check_points(shape, &points, degree + 1)?;
        let w = check_weights(shape, weights, p.len())?;
        let knots = check_knots(shape, degree, p.len(), &knots)?;
        Ok(Self::from_homogeneous(degree, &p, &w, knots))
    }

    fn from_homogeneous(degree: usize, p: &[DVec3], w: &[f64], knots: Vec<f64>) -> Self {
        Self {
            spline: Spline {
                degree,
                points: p.iter().zip(w).map(|(p, &w)| (*p * w).extend(w)).collect(),
                knots,
            },
        }
    }

    /// The circle of `radius` (finite, > 0) in the XY plane centred at the origin, starting
    /// on +X and running counter-clockwise seen from +Z over the domain `[0, 1]`: four
    /// rational quadratic quarter arcs, control points on the square's corners and edge
    /// midpoints, weights `1, √2/2, 1, …`, knots `0 0 0 ¼ ¼ ½ ½ ¾ ¾ 1 1 1`.
    pub fn circle(radius: f32) -> Result<Self> {
        if !(radius.is_finite() && radius > 0.0) {
            return Err(LimnerError::InvalidParameter {
                name: "radius",
                value: radius.to_string(),
                expected: "finite and > 0",
            });
        }
        let r = radius as f64;
        let corners = [
            (1.0, 0.0),
            (1.0, 1.0),
            (0.0, 1.0),
            (-1.0, 1.0),
            (-1.0, 0.0),
            (-1.0, -1.0),
            (0.0, -1.0),
            (1.0, -1.0),
            (1.0, 0.0),
        ];
        let p: Vec<DVec3> = corners
            .iter()
            .map(|&(x, y)| DVec3::new(x * r, y * r, 0.0))
            .collect();
        let h = std::f64::consts::FRAC_1_SQRT_2;
        let w: Vec<f64> = (0..9).map(|i| if i % 2 == 1 { h } else { 1.0 }).collect();
        let knots = vec![
            0.0, 0.0, 0.0, 0.25, 0.25, 0.5, 0.5, 0.75, 0.75, 1.0, 1.0, 1.0,
        ];
        Ok(Self::from_homogeneous(2, &p, &w, knots))
    }

    /// The B-spline as a NURBS curve with unit weights.
    pub fn from_bspline(curve: &BSplineCurve) -> Self {
        let s = curve.spline();
        let w = vec![1.0; s.points.len()];
        Self::from_homogeneous(s.degree, &s.points, &w, s.knots.clone())
    }

    /// The Bézier curve as a NURBS curve (knots `0…0 1…1`).
    pub fn from_bezier(curve: &BezierCurve) -> Self {
        let p: Vec<DVec3> = curve
            .control_points()
            .iter()
            .map(|p| p.as_dvec3())
            .collect();
        Self::from_rational_parts(curve.degree(), &p, &vec![1.0; p.len()])
    }

    /// The rational Bézier curve as a NURBS curve.
    pub fn from_rational_bezier(curve: &RationalBezierCurve) -> Self {
        let p: Vec<DVec3> = curve
            .control_points()
            .iter()
            .map(|p| p.as_dvec3())
            .collect();
        let w: Vec<f64> = curve.weights().iter().map(|&w| w as f64).collect();
        Self::from_rational_parts(curve.degree(), &p, &w)
    }

    fn from_rational_parts(degree: usize, p: &[DVec3], w: &[f64]) -> Self {
        let knots = (0..2 * (degree + 1))
            .map(|i| if i <= degree { 0.0 } else { 1.0 })
            .collect();
        Self::from_homogeneous(degree, p, w, knots)
    }

    /// The degree.
    pub fn degree(&self) -> usize {
        self.spline.degree
    }

    /// The parameter domain `[knots[p], knots[n]]`.
    pub fn domain(&self) -> (f32, f32) {
        let (a, b) = self.spline.domain();
        (a as f32, b as f32)
    }

    /// The control points (homogeneous points divided by their weights).
    pub fn control_points(&self) -> Vec<Vec3> {
        self.spline
            .points
            .iter()
            .map(|h| (h.truncate() / h.w).as_vec3())
            .collect()
    }

    /// The weights.
    pub fn weights(&self) -> Vec<f32> {
        self.spline.points.iter().map(|h| h.w as f32).collect()
    }

    /// The knots.
    pub fn knots(&self) -> Vec<f32> {
        self.spline.knots.iter().map(|&k| k as f32).collect()
    }

    /// The point at `t` (clamped to the domain).
    pub fn point(&self, t: f32) -> Vec3 {
        self.point_f64(t as f64).as_vec3()
    }

    /// The homogeneous spline `(w P, w)` (what the surfaces of revolution are built from).
    pub fn homogeneous(&self) -> &Spline<DVec4> {
        &self.spline
    }

    /// Moves control point `index`, keeping its weight.
    pub fn set_control_point(&mut self, index: usize, p: Vec3) -> Result<()> {
        let Some(h) = self.spline.points.get_mut(index) else {
            return Err(LimnerError::InvalidParameter {
                name: "index",
                value: index.to_string(),
                expected: "less than the number of control points",
            });
        };
        let p = check_points("NURBS curve", &[p], 1)?[0];
        *h = (p * h.w).extend(h.w);
        Ok(())
    }
}

impl Curve for NurbsCurve {
    fn domain_f64(&self) -> (f64, f64) {
        self.spline.domain()
    }
    fn point_f64(&self, t: f64) -> DVec3 {
        let h = self.spline.eval(t);
        h.truncate() / h.w
    }
    fn derivative_f64(&self, t: f64) -> DVec3 {
        let (h, d) = self.spline.eval_with_derivative(t);
        let c = h.truncate() / h.w;
        (d.truncate() - c * d.w) / h.w
    }
}
