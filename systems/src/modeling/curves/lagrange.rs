//! Lagrange interpolation (book 7.1): the polynomial curve of degree `n` through `n + 1`
//! points at given parameters, evaluated by Neville's algorithm, the interpolating
//! counterpart of de Casteljau's (repeated linear interpolation between neighbours).
//! Unlike a Bézier curve it passes through every point, and it oscillates for many points
//! (Runge's phenomenon), which is why the book moves on to splines.

use super::{Curve, MAX_DEGREE, check_points, clamp_param, lift};
use glam::{DVec3, Vec2, Vec3};
use limner_engine::error::{LimnerError, Result};

/// The interpolating polynomial curve with `C(t_i) = P_i`.
#[derive(Debug, Clone, PartialEq)]
pub struct LagrangeCurve {
    points: Vec<DVec3>,
    params: Vec<f64>,
}

impl LagrangeCurve {
    /// Through `points` at the uniform parameters `t_i = i / n` (domain `[0, 1]`).
    pub fn uniform(points: Vec<Vec3>) -> Result<Self> {
        let n = points.len().saturating_sub(1).max(1);
        let params = (0..points.len()).map(|i| i as f32 / n as f32).collect();
        Self::new(points, params)
    }

    /// A curve in the plane z = 0 at uniform parameters.
    pub fn from_2d(points: &[Vec2]) -> Result<Self> {
        Self::uniform(lift(points))
    }

    /// Through `points` at `params` (one per point, finite and strictly increasing); at
    /// least 2 points, at most 33.
    pub fn new(points: Vec<Vec3>, params: Vec<f32>) -> Result<Self> {
        let shape = "Lagrange curve";
        let points = check_points(shape, &points, 2)?;
        if points.len() > MAX_DEGREE + 1 {
            return Err(LimnerError::InvalidDegree {
                shape,
                degree: points.len() - 1,
                expected: "at most 32",
            });
        }
        if params.len() != points.len() {
            return Err(LimnerError::InvalidKnotVector {
                shape,
                message: format!(
                    "{} parameters for {} points (one each)",
                    params.len(),
                    points.len()
                ),
            });
        }
        for (i, w) in params.windows(2).enumerate() {
            if !(w[0].is_finite() && w[1].is_finite() && w[0] < w[1]) {
                return Err(LimnerError::InvalidKnotVector {
                    shape,
                    message: format!(
                        "parameters must be finite and strictly increasing: t[{i}] = {} then t[{}] = {}",
                        w[0],
                        i + 1,
                        w[1]
                    ),
                });
            }
        }
        Ok(Self {
            points,
            params: params.into_iter().map(f64::from).collect(),
        })
    }

    /// The point at `t` (clamped to `[t_0, t_n]`).
    pub fn point(&self, t: f32) -> Vec3 {
        self.point_f64(t as f64).as_vec3()
    }

    /// Neville's tableau with its derivative: `P_{i,j}(t)` interpolates points `i..=j`,
    /// `P_{i,j} = ((t_j − t) P_{i,j−1} + (t − t_i) P_{i+1,j}) / (t_j − t_i)`.
    fn neville(&self, t: f64) -> (DVec3, DVec3) {
        let tk = &self.params;
        let mut p = self.points.clone();
        let mut d = vec![DVec3::ZERO; p.len()];
        let n = p.len();
        for level in 1..n {
            for i in 0..n - level {
                let j = i + level;
                let h = tk[j] - tk[i];
                d[i] = (p[i + 1] - p[i] + d[i] * (tk[j] - t) + d[i + 1] * (t - tk[i])) / h;
                p[i] = (p[i] * (tk[j] - t) + p[i + 1] * (t - tk[i])) / h;
            }
        }
        (p[0], d[0])
    }
}

impl Curve for LagrangeCurve {
    fn domain_f64(&self) -> (f64, f64) {
        (self.params[0], self.params[self.params.len() - 1])
    }
    fn point_f64(&self, t: f64) -> DVec3 {
        self.neville(clamp_param(t, self.domain_f64())).0
    }
    fn derivative_f64(&self, t: f64) -> DVec3 {
        self.neville(clamp_param(t, self.domain_f64())).1
    }
}
