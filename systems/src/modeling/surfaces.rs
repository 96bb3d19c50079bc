//! Surfaces from control nets and curves (book 7.7): tensor-product Bézier patches (the Utah
//! teapot is 32 bicubic ones), B-spline and NURBS surfaces, surfaces of revolution (exact,
//! as NURBS: the profile's control points times the rational circle's), sweeps of a profile
//! along a path, and lofts through a sequence of section curves.
//!
//! Every surface implements [`Surface`]: a point and its two partial derivatives at `(u, v)`
//! in `f64`. [`crate::modeling::tessellate()`] turns any of them into a mesh whose normals are
//! `S_u × S_v`, the surface's own, not averaged face normals.

use super::curves::bezier::{de_casteljau, de_casteljau_grid};
use super::curves::bspline::{check_knots, de_boor_window, find_span, value_and_slope};
use super::curves::{
    Curve, MAX_DEGREE, NurbsCurve, check_degree, check_points, check_weights, clamp_param,
};
use bevy_ecs::prelude::*;
use glam::{DVec3, DVec4, Vec3};
use limner_engine::error::{LimnerError, Result};

/// A parametric surface `S(u, v)` over a rectangle of parameters.
pub trait Surface {
    /// `[(u0, u1), (v0, v1)]`.
    fn domain(&self) -> [(f64, f64); 2];

    /// The point at `(u, v)`.
    fn point(&self, u: f64, v: f64) -> DVec3;

    /// The partial derivatives `(S_u, S_v)` at `(u, v)`. The default takes central
    /// differences of [`Surface::point`] (one-sided at the domain's edges); surfaces with
    /// closed forms override it.
    fn partials(&self, u: f64, v: f64) -> (DVec3, DVec3) {
        let [(u0, u1), (v0, v1)] = self.domain();
        let diff = |lo: f64, hi: f64, x: f64, at: &dyn Fn(f64) -> DVec3| {
            let h = 1e-5 * (hi - lo);
            let (a, b) = ((x - h).max(lo), (x + h).min(hi));
            (at(b) - at(a)) / (b - a)
        };
        (
            diff(u0, u1, u, &|x| self.point(x, v)),
            diff(v0, v1, v, &|y| self.point(u, y)),
        )
    }

    /// The point at grid node `(i / nu, j / nv)` of the domain. Overridden by Bézier patches
    /// to evaluate shared edges identically from both sides (see `de_casteljau_grid`).
    fn grid_point(&self, i: u32, nu: u32, j: u32, nv: u32) -> DVec3 {
        let [du, dv] = self.domain();
        self.point(grid_param(du, i, nu), grid_param(dv, j, nv))
    }
}

/// `lo + (hi − lo) i / n`, exactly `hi` at `i == n`.
pub fn grid_param((lo, hi): (f64, f64), i: u32, n: u32) -> f64 {
    if i >= n {
        hi
    } else {
        lo + (hi - lo) * (i as f64 / n as f64)
    }
}

/// A tensor-product Bézier patch of degree `(m, n)`: `(m + 1) × (n + 1)` control points,
/// row `i` along u, column `j` along v; `S(u, v) = Σ_i Σ_j B_{m,i}(u) B_{n,j}(v) P_ij`.
#[derive(Debug, Clone, PartialEq)]
pub struct BezierPatch {
    rows: usize,
    cols: usize,
    points: Vec<DVec3>,
}

impl BezierPatch {
    /// `rows × cols` control points in row-major order (`rows, cols >= 2`, at most 33).
    pub fn new(rows: usize, cols: usize, points: &[Vec3]) -> Result<Self> {
        let shape = "Bezier patch";
        for d in [rows, cols] {
            if d < 2 {
                return Err(LimnerError::TooFewControlPoints {
                    shape,
                    got: d,
                    min: 2,
                });
            }
            if d > MAX_DEGREE + 1 {
                return Err(LimnerError::InvalidDegree {
                    shape,
                    degree: d - 1,
                    expected: "at most 32",
                });
            }
        }
        if points.len() != rows * cols {
            return Err(LimnerError::TooFewControlPoints {
                shape,
                got: points.len(),
                min: rows * cols,
            });
        }
        Ok(Self {
            rows,
            cols,
            points: check_points(shape, points, rows * cols)?,
        })
    }

    /// A bicubic patch from its 16 control points, row-major.
    pub fn bicubic(points: &[Vec3; 16]) -> Result<Self> {
        Self::new(4, 4, points)
    }

    /// The patch with u and v exchanged (the same surface, normals reversed).
    pub fn transposed(&self) -> Self {
        let mut points = Vec::with_capacity(self.points.len());
        for j in 0..self.cols {
            for i in 0..self.rows {
                points.push(self.points[i * self.cols + j]);
            }
        }
        Self {
            rows: self.cols,
            cols: self.rows,
            points,
        }
    }

    /// Degrees `(m, n)`.
    pub fn degrees(&self) -> (usize, usize) {
        (self.rows - 1, self.cols - 1)
    }

    /// The control net, row-major.
    pub fn control_points(&self) -> Vec<Vec3> {
        self.points.iter().map(|p| p.as_vec3()).collect()
    }

    /// Control point `(i, j)`.
    pub fn control_point(&self, i: usize, j: usize) -> Vec3 {
        self.points[i * self.cols + j].as_vec3()
    }

    fn row(&self, i: usize) -> &[DVec3] {
        &self.points[i * self.cols..(i + 1) * self.cols]
    }

    /// The edges of the control net as index pairs into [`BezierPatch::control_points`]
    /// (rows and columns of the net), for drawing it as a wireframe.
    pub fn net_edges(&self) -> Vec<[u32; 2]> {
        let mut e = Vec::new();
        let id = |i: usize, j: usize| (i * self.cols + j) as u32;
        for i in 0..self.rows {
            for j in 0..self.cols {
                if j + 1 < self.cols {
                    e.push([id(i, j), id(i, j + 1)]);
                }
                if i + 1 < self.rows {
                    e.push([id(i, j), id(i + 1, j)]);
                }
            }
        }
        e
    }
}

/// `n (P_{i+1} − P_i)`.
fn differences(points: &[DVec3]) -> Vec<DVec3> {
    let n = (points.len() - 1) as f64;
    points.windows(2).map(|w| (w[1] - w[0]) * n).collect()
}

impl Surface for BezierPatch {
    fn domain(&self) -> [(f64, f64); 2] {
        [(0.0, 1.0), (0.0, 1.0)]
    }

    fn point(&self, u: f64, v: f64) -> DVec3 {
        let q: Vec<DVec3> = (0..self.rows)
            .map(|i| de_casteljau(self.row(i), v))
            .collect();
        de_casteljau(&q, u)
    }

    fn partials(&self, u: f64, v: f64) -> (DVec3, DVec3) {
        let q: Vec<DVec3> = (0..self.rows)
            .map(|i| de_casteljau(self.row(i), v))
            .collect();
        let qv: Vec<DVec3> = (0..self.rows)
            .map(|i| de_casteljau(&differences(self.row(i)), v))
            .collect();
        (de_casteljau(&differences(&q), u), de_casteljau(&qv, u))
    }

    /// Rows first (each row's curve at `v`), then the column through them at `u`: on the
    /// edge `u = 0` this is exactly row 0's curve, on `v = 0` exactly column 0's, each by
    /// the reversal-symmetric `de_casteljau_grid`, so two patches sharing the four control
    /// points of an edge produce the same vertices along it, in either direction.
    fn grid_point(&self, i: u32, nu: u32, j: u32, nv: u32) -> DVec3 {
        let q: Vec<DVec3> = (0..self.rows)
            .map(|r| de_casteljau_grid(self.row(r), j, nv))
            .collect();
        de_casteljau_grid(&q, i, nu)
    }
}

/// A NURBS surface (a B-spline surface when all weights are 1): a `rows × cols` net,
/// degree `p` along u (rows) and `q` along v (columns), and a knot vector for each.
#[derive(Component, Debug, Clone, PartialEq)]
pub struct NurbsSurface {
    degree: [usize; 2],
    rows: usize,
    cols: usize,
    /// Homogeneous points `(w P, w)`, row-major.
    points: Vec<DVec4>,
    knots: [Vec<f64>; 2],
}

impl NurbsSurface {
    /// Checks everything as the curves do: degrees ≥ 1, at least `degree + 1` points along
    /// each direction, one positive finite weight per point, valid knot vectors.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        degree_u: usize,
        degree_v: usize,
        rows: usize,
        cols: usize,
        points: &[Vec3],
        weights: &[f32],
        knots_u: Vec<f32>,
        knots_v: Vec<f32>,
    ) -> Result<Self> {
        let shape = "NURBS surface";
        let p = check_degree(shape, degree_u, MAX_DEGREE)?;
        let q = check_degree(shape, degree_v, MAX_DEGREE)?;
        if rows < p + 1 || cols < q + 1 {
            return Err(LimnerError::TooFewControlPoints {
                shape,
                got: rows.min(cols),
                min: if rows < p + 1 { p + 1 } else { q + 1 },
            });
        }
        if points.len() != rows * cols {
            return Err(LimnerError::AttributeLength {
                attribute: "control points",
                len: points.len(),
                vertex_count: rows * cols,
            });
        }
        let pts = check_points(shape, points, rows * cols)?;
        let w = check_weights(shape, weights, pts.len())?;
        let ku = check_knots(shape, p, rows, &knots_u)?;
        let kv = check_knots(shape, q, cols, &knots_v)?;
        Ok(Self {
            degree: [p, q],
            rows,
            cols,
            points: pts.iter().zip(w).map(|(p, w)| (*p * w).extend(w)).collect(),
            knots: [ku, kv],
        })
    }

    /// A B-spline surface: all weights 1.
    #[allow(clippy::too_many_arguments)]
    pub fn bspline(
        degree_u: usize,
        degree_v: usize,
        rows: usize,
        cols: usize,
        points: &[Vec3],
        knots_u: Vec<f32>,
        knots_v: Vec<f32>,
    ) -> Result<Self> {
        let w = vec![1.0; points.len()];
        Self::new(degree_u, degree_v, rows, cols, points, &w, knots_u, knots_v)
    }

    /// The surface of revolution of `profile` about the Y axis, exact: each profile control
    /// point is turned through the nine control points of the rational circle, weights
    /// multiplied. A point `(x, y, z)` at angle θ goes to `(x cos θ − z sin θ, y,
    /// x sin θ + z cos θ)`, so a profile in the XY plane (x ≥ 0) rising with u gets normals
    /// `S_u × S_v` pointing away from the axis. Where the profile touches the axis, its
    /// row of the net collapses to a pole (handled by the tessellator).
    pub fn revolution(profile: &NurbsCurve) -> Result<Self> {
        let circle = NurbsCurve::circle(1.0)?;
        let (ph, ch) = (profile.homogeneous(), circle.homogeneous());
        let mut points = Vec::with_capacity(ph.points.len() * ch.points.len());
        for a in &ph.points {
            let (pa, wa) = (a.truncate() / a.w, a.w);
            for c in &ch.points {
                let (cc, ww) = (c.truncate() / c.w, wa * c.w);
                let (cos, sin) = (cc.x, cc.y);
                let p = DVec3::new(pa.x * cos - pa.z * sin, pa.y, pa.x * sin + pa.z * cos);
                points.push((p * ww).extend(ww));
            }
        }
        Ok(Self {
            degree: [ph.degree, ch.degree],
            rows: ph.points.len(),
            cols: ch.points.len(),
            points,
            knots: [ph.knots.clone(), ch.knots.clone()],
        })
    }

    /// The bicubic (or any degree) Bézier patch as a NURBS surface.
    pub fn from_bezier_patch(patch: &BezierPatch) -> Self {
        let (m, n) = patch.degrees();
        let clamped = |d: usize| -> Vec<f64> {
            (0..2 * (d + 1))
                .map(|i| if i <= d { 0.0 } else { 1.0 })
                .collect()
        };
        Self {
            degree: [m, n],
            rows: m + 1,
            cols: n + 1,
            points: patch.points.iter().map(|p| p.extend(1.0)).collect(),
            knots: [clamped(m), clamped(n)],
        }
    }

    /// The control net (points divided by their weights), row-major, and its size.
    pub fn control_net(&self) -> (usize, usize, Vec<Vec3>) {
        (
            self.rows,
            self.cols,
            self.points
                .iter()
                .map(|h| (h.truncate() / h.w).as_vec3())
                .collect(),
        )
    }

    /// Moves control point `(i, j)`, keeping its weight.
    pub fn set_control_point(&mut self, i: usize, j: usize, p: Vec3) -> Result<()> {
        if i >= self.rows || j >= self.cols {
            return Err(LimnerError::InvalidParameter {
                name: "control point",
                value: format!("({i}, {j})"),
                expected: "inside the control net",
            });
        }
        let p = check_points("NURBS surface", &[p], 1)?[0];
        let h = &mut self.points[i * self.cols + j];
        *h = (p * h.w).extend(h.w);
        Ok(())
    }

    /// `H(u, v)`, `H_u`, `H_v` in homogeneous coordinates: de Boor along v on the `p + 1`
    /// rows of u's knot span, then along u on the results.
    fn homogeneous(&self, u: f64, v: f64) -> (DVec4, DVec4, DVec4) {
        let [p, q] = self.degree;
        let [(u0, u1), (v0, v1)] = self.domain();
        let (u, v) = (clamp_param(u, (u0, u1)), clamp_param(v, (v0, v1)));
        let (ku, kv) = (&self.knots[0], &self.knots[1]);
        let su = find_span(ku, p, self.rows, u);
        let sv = find_span(kv, q, self.cols, v);
        let mut at_v = Vec::with_capacity(p + 1);
        let mut dv = Vec::with_capacity(p + 1);
        for i in su - p..=su {
            let row = &self.points[i * self.cols + sv - q..=i * self.cols + sv];
            let (h, d) = value_and_slope(q, row, kv, sv, v);
            at_v.push(h);
            dv.push(d);
        }
        let (h, hu) = value_and_slope(p, &at_v, ku, su, u);
        let hv = de_boor_window(p, &dv, ku, su, u);
        (h, hu, hv)
    }
}

impl Surface for NurbsSurface {
    fn domain(&self) -> [(f64, f64); 2] {
        let d = |k: usize, n: usize| (self.knots[k][self.degree[k]], self.knots[k][n]);
        [d(0, self.rows), d(1, self.cols)]
    }

    fn point(&self, u: f64, v: f64) -> DVec3 {
        let (h, _, _) = self.homogeneous(u, v);
        h.truncate() / h.w
    }

    fn partials(&self, u: f64, v: f64) -> (DVec3, DVec3) {
        let (h, hu, hv) = self.homogeneous(u, v);
        let s = h.truncate() / h.w;
        (
            (hu.truncate() - s * hu.w) / h.w,
            (hv.truncate() - s * hv.w) / h.w,
        )
    }
}

/// A rotation-minimizing frame along a path: tangent `t`, normal `r`, binormal `s`.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Frame {
    t: DVec3,
    r: DVec3,
    s: DVec3,
}

/// A profile curve swept along a path: `S(u, v) = path(v) + x(u) r(v) + y(u) s(v)`, where
/// `(x, y)` are the profile's coordinates in its XY plane and `(r, s)` a rotation-minimizing
/// frame along the path (double reflection, Wang et al. 2008), so the profile does not
/// twist the way a Frenet frame would at inflections. The frame is tabulated at
/// construction and interpolated; partial derivatives are central differences.
#[derive(Debug, Clone, PartialEq)]
pub struct Sweep {
    profile: NurbsCurve,
    path: NurbsCurve,
    frames: Vec<Frame>,
}

/// Frames tabulated along a sweep's path.
const SWEEP_FRAMES: usize = 512;

impl Sweep {
    /// Sweeps `profile` along `path`. The path must have a non-zero derivative everywhere
    /// it is sampled.
    pub fn new(profile: NurbsCurve, path: NurbsCurve) -> Result<Self> {
        let (a, b) = path.domain_f64();
        let ts: Vec<f64> = (0..=SWEEP_FRAMES)
            .map(|i| a + (b - a) * i as f64 / SWEEP_FRAMES as f64)
            .collect();
        let tangent = |t: f64| -> Result<DVec3> {
            path.derivative_f64(t)
                .try_normalize()
                .ok_or(LimnerError::InvalidParameter {
                    name: "path",
                    value: format!("zero derivative at t = {t}"),
                    expected: "a path whose derivative never vanishes",
                })
        };
        let t0 = tangent(ts[0])?;
        let r0 = t0.any_orthonormal_vector();
        let mut frames = vec![Frame {
            t: t0,
            r: r0,
            s: t0.cross(r0),
        }];
        for k in 1..ts.len() {
            let prev = frames[k - 1];
            let (x0, x1) = (path.point_f64(ts[k - 1]), path.point_f64(ts[k]));
            let t1 = tangent(ts[k])?;
            // Reflect across the plane bisecting the step, then across the one that maps
            // the reflected tangent onto the new tangent.
            let v1 = x1 - x0;
            let c1 = v1.dot(v1);
            let (rl, tl) = if c1 > 0.0 {
                (
                    prev.r - v1 * (2.0 / c1 * v1.dot(prev.r)),
                    prev.t - v1 * (2.0 / c1 * v1.dot(prev.t)),
                )
            } else {
                (prev.r, prev.t)
            };
            let v2 = t1 - tl;
            let c2 = v2.dot(v2);
            let r1 = if c2 > 0.0 {
                rl - v2 * (2.0 / c2 * v2.dot(rl))
            } else {
                rl
            };
            let r1 = (r1 - t1 * r1.dot(t1)).normalize();
            frames.push(Frame {
                t: t1,
                r: r1,
                s: t1.cross(r1),
            });
        }
        Ok(Self {
            profile,
            path,
            frames,
        })
    }

    fn frame(&self, v: f64) -> Frame {
        let (a, b) = self.path.domain_f64();
        let x = ((v - a) / (b - a)).clamp(0.0, 1.0) * SWEEP_FRAMES as f64;
        let k = (x.floor() as usize).min(SWEEP_FRAMES - 1);
        let f = x - k as f64;
        let (p, q) = (self.frames[k], self.frames[k + 1]);
        let t = p.t.lerp(q.t, f).normalize();
        let r = p.r.lerp(q.r, f);
        let r = (r - t * r.dot(t)).normalize();
        Frame {
            t,
            r,
            s: t.cross(r),
        }
    }
}

impl Surface for Sweep {
    fn domain(&self) -> [(f64, f64); 2] {
        [self.profile.domain_f64(), self.path.domain_f64()]
    }
    fn point(&self, u: f64, v: f64) -> DVec3 {
        let c = self.profile.point_f64(u);
        let f = self.frame(v);
        self.path.point_f64(v) + f.r * c.x + f.s * c.y
    }
}

/// A loft (skinned surface) through section curves: `S(u, v)` interpolates the sections at
/// `v = 0, 1, …, n − 1` (each section reparametrized to `u ∈ [0, 1]`), linearly for two
/// sections and by Catmull–Rom (C¹, through every section) for more.
#[derive(Debug, Clone, PartialEq)]
pub struct Loft {
    sections: Vec<NurbsCurve>,
}

impl Loft {
    /// At least two sections.
    pub fn new(sections: Vec<NurbsCurve>) -> Result<Self> {
        if sections.len() < 2 {
            return Err(LimnerError::TooFewControlPoints {
                shape: "loft (sections)",
                got: sections.len(),
                min: 2,
            });
        }
        Ok(Self { sections })
    }

    fn section(&self, k: usize, u: f64) -> (DVec3, DVec3) {
        let c = &self.sections[k];
        let (a, b) = c.domain_f64();
        let t = a + (b - a) * u;
        (c.point_f64(t), c.derivative_f64(t) * (b - a))
    }

    /// The section `k` clamped to the ends, extrapolated linearly past them.
    fn at(&self, k: isize, u: f64) -> (DVec3, DVec3) {
        let n = self.sections.len() as isize;
        if k < 0 {
            let (a, da) = self.section(0, u);
            let (b, db) = self.section(1, u);
            (a * 2.0 - b, da * 2.0 - db)
        } else if k >= n {
            let (a, da) = self.section((n - 1) as usize, u);
            let (b, db) = self.section((n - 2) as usize, u);
            (a * 2.0 - b, da * 2.0 - db)
        } else {
            self.section(k as usize, u)
        }
    }

    /// `(S, S_u, S_v)`.
    fn eval(&self, u: f64, v: f64) -> (DVec3, DVec3, DVec3) {
        let n = self.sections.len();
        let v = v.clamp(0.0, (n - 1) as f64);
        let k = (v.floor() as usize).min(n - 2);
        let f = v - k as f64;
        if n == 2 {
            let (a, da) = self.at(0, u);
            let (b, db) = self.at(1, u);
            return (a.lerp(b, f), da.lerp(db, f), b - a);
        }
        let k = k as isize;
        let [(p0, d0), (p1, d1), (p2, d2), (p3, d3)] =
            [k - 1, k, k + 1, k + 2].map(|i| self.at(i, u));
        // Catmull–Rom basis and its derivative in f.
        let (f2, f3) = (f * f, f * f * f);
        let w = [
            0.5 * (-f3 + 2.0 * f2 - f),
            0.5 * (3.0 * f3 - 5.0 * f2 + 2.0),
            0.5 * (-3.0 * f3 + 4.0 * f2 + f),
            0.5 * (f3 - f2),
        ];
        let dw = [
            0.5 * (-3.0 * f2 + 4.0 * f - 1.0),
            0.5 * (9.0 * f2 - 10.0 * f),
            0.5 * (-9.0 * f2 + 8.0 * f + 1.0),
            0.5 * (3.0 * f2 - 2.0 * f),
        ];
        let comb =
            |x: [DVec3; 4], w: [f64; 4]| x[0] * w[0] + x[1] * w[1] + x[2] * w[2] + x[3] * w[3];
        (
            comb([p0, p1, p2, p3], w),
            comb([d0, d1, d2, d3], w),
            comb([p0, p1, p2, p3], dw),
        )
    }
}

impl Surface for Loft {
    fn domain(&self) -> [(f64, f64); 2] {
        [(0.0, 1.0), (0.0, (self.sections.len() - 1) as f64)]
    }
    fn point(&self, u: f64, v: f64) -> DVec3 {
        self.eval(u, v).0
    }
    fn partials(&self, u: f64, v: f64) -> (DVec3, DVec3) {
        let (_, su, sv) = self.eval(u, v);
        (su, sv)
    }
}
