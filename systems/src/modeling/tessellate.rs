//! Surfaces into meshes: a `(nu + 1) × (nv + 1)` grid of surface points, two triangles per
//! quad, counter-clockwise seen from the side `S_u × S_v` points to. Normals come from the
//! surface derivatives, not from the faces, so a coarse tessellation still shades like the
//! smooth surface. At a pole, where a row of the control net collapses and `S_u × S_v`
//! vanishes, the normal is the limit towards the interior, extrapolated from two points
//! just inside; triangles that collapse there (two equal corners) are dropped.
//!
//! The resolution is either given or chosen to meet a chordal tolerance: the distance
//! between the surface and the chords of the grid at edge and cell midpoints.

use super::surfaces::{Surface, grid_param};
use glam::{DVec3, Vec2, Vec3};
use limner_engine::Mesh;
use limner_engine::error::{LimnerError, Result};

/// The largest resolution along one direction.
pub const MAX_RESOLUTION: u32 = 1024;

/// Vertex and index arrays of one mesh being built from several grids.
#[derive(Debug, Default, Clone)]
pub struct MeshBuilder {
    /// Positions.
    pub positions: Vec<Vec3>,
    /// Unit normals.
    pub normals: Vec<Vec3>,
    /// Texture coordinates.
    pub uvs: Vec<Vec2>,
    /// Triangle list.
    pub indices: Vec<u32>,
}

impl MeshBuilder {
    /// The mesh (validated by `Mesh::new`).
    pub fn build(self) -> Result<Mesh> {
        Mesh::new(self.positions, self.indices)?
            .with_normals(self.normals)?
            .with_uvs(self.uvs)
    }

    /// Appends the `nu × nv` grid of `surface` (uv = the normalized parameters). Returns
    /// the index of its first vertex; vertex `(i, j)` is `first + i (nv + 1) + j`.
    pub fn append_grid(&mut self, surface: &(impl Surface + ?Sized), nu: u32, nv: u32) -> u32 {
        let first = self.positions.len() as u32;
        let [du, dv] = surface.domain();
        let (cols, rows) = (nv as usize + 1, nu as usize + 1);
        let mut grid: Vec<DVec3> = Vec::with_capacity(rows * cols);
        for i in 0..=nu {
            for j in 0..=nv {
                grid.push(surface.grid_point(i, nu, j, nv));
            }
        }
        snap_collapsed_lines(&mut grid, rows, cols);
        for i in 0..=nu {
            let u = grid_param(du, i, nu);
            for j in 0..=nv {
                let v = grid_param(dv, j, nv);
                self.positions
                    .push(grid[i as usize * cols + j as usize].as_vec3());
                self.normals.push(normal_at(surface, u, v).as_vec3());
                self.uvs
                    .push(Vec2::new(i as f32 / nu as f32, j as f32 / nv as f32));
            }
        }
        let row = nv + 1;
        for i in 0..nu {
            for j in 0..nv {
                let a = first + i * row + j;
                let (b, d) = (a + row, a + 1);
                let c = b + 1;
                self.triangle(a, b, d);
                self.triangle(d, b, c);
            }
        }
        first
    }

    /// Adds a triangle unless two of its corners coincide (a collapsed pole row).
    fn triangle(&mut self, a: u32, b: u32, c: u32) {
        let p = |i: u32| self.positions[i as usize];
        if p(a) == p(b) || p(b) == p(c) || p(a) == p(c) {
            return;
        }
        self.indices.extend_from_slice(&[a, b, c]);
    }
}

/// Makes the points of a grid row (or column) that collapsed to a pole exactly equal: a
/// rational or de Casteljau evaluation of one repeated control point can differ from it in
/// the last bit, and the pole's triangles are only recognised (and dropped) as degenerate
/// when their corners coincide exactly.
fn snap_collapsed_lines(grid: &mut [DVec3], rows: usize, cols: usize) {
    let (lo, hi) = grid.iter().fold((DVec3::MAX, DVec3::MIN), |(lo, hi), p| {
        (lo.min(*p), hi.max(*p))
    });
    let eps = 1e-9 * (hi - lo).length().max(f64::MIN_POSITIVE);
    let lines = (0..rows)
        .map(|i| (0..cols).map(|j| i * cols + j).collect::<Vec<_>>())
        .chain((0..cols).map(|j| (0..rows).map(|i| i * cols + j).collect()));
    for line in lines.collect::<Vec<_>>() {
        let p0 = grid[line[0]];
        if line.iter().all(|&k| grid[k].distance(p0) <= eps) {
            for &k in &line {
                grid[k] = p0;
            }
        }
    }
}

/// `S_u × S_v` is degenerate (relative to the partials' size).
fn degenerate(su: DVec3, sv: DVec3, n: DVec3) -> bool {
    let scale = su.length() * sv.length();
    !(n.length() > 1e-10 * scale && n.length() > 1e-300)
}

/// The unit normal at `(u, v)`: `S_u × S_v`, or at a pole its limit from inside the domain
/// (`2 N(h) − N(2h)`, second-order accurate), zero if even that fails.
pub fn normal_at(surface: &(impl Surface + ?Sized), u: f64, v: f64) -> DVec3 {
    let cross = |u: f64, v: f64| {
        let (su, sv) = surface.partials(u, v);
        let n = su.cross(sv);
        (!degenerate(su, sv, n) && n.is_finite()).then(|| n.normalize())
    };
    if let Some(n) = cross(u, v) {
        return n;
    }
    let [(u0, u1), (v0, v1)] = surface.domain();
    let toward = |x: f64, lo: f64, hi: f64| {
        let mid = 0.5 * (lo + hi);
        let h = 1e-3 * (hi - lo);
        if x < mid {
            h
        } else if x > mid {
            -h
        } else {
            0.0
        }
    };
    let (hu, hv) = (toward(u, u0, u1), toward(v, v0, v1));
    match (cross(u + hu, v + hv), cross(u + 2.0 * hu, v + 2.0 * hv)) {
        (Some(a), Some(b)) => (a * 2.0 - b).try_normalize().unwrap_or(a),
        (Some(a), None) | (None, Some(a)) => a,
        (None, None) => DVec3::ZERO,
    }
}

pub(crate) fn check_resolution(name: &'static str, n: u32) -> Result<u32> {
    if (1..=MAX_RESOLUTION).contains(&n) {
        Ok(n)
    } else {
        Err(LimnerError::InvalidParameter {
            name,
            value: n.to_string(),
            expected: "a resolution in 1..=1024 quads",
        })
    }
}

/// The surface as a mesh of `nu × nv` quads (two triangles each, those collapsed at poles
/// dropped).
pub fn tessellate(surface: &(impl Surface + ?Sized), nu: u32, nv: u32) -> Result<Mesh> {
    let (nu, nv) = (check_resolution("nu", nu)?, check_resolution("nv", nv)?);
    let mut b = MeshBuilder::default();
    b.append_grid(surface, nu, nv);
    b.build()
}

/// The largest distance between the surface and the chords of the `nu × nv` grid, along u
/// and along v: at the midpoints of the grid's edges, and at the cell centres against the
/// average of the four corners (counted for both directions).
pub fn chordal_error(surface: &(impl Surface + ?Sized), nu: u32, nv: u32) -> (f64, f64) {
    let [du, dv] = surface.domain();
    let at = |i2: u32, j2: u32| {
        // Half-steps: parameter index i2 / (2 nu).
        surface.point(grid_param(du, i2, 2 * nu), grid_param(dv, j2, 2 * nv))
    };
    let (mut eu, mut ev) = (0.0f64, 0.0f64);
    for i in 0..=nu {
        for j in 0..=nv {
            let p = at(2 * i, 2 * j);
            if i < nu {
                let mid = (p + at(2 * i + 2, 2 * j)) * 0.5;
                eu = eu.max(mid.distance(at(2 * i + 1, 2 * j)));
            }
            if j < nv {
                let mid = (p + at(2 * i, 2 * j + 2)) * 0.5;
                ev = ev.max(mid.distance(at(2 * i, 2 * j + 1)));
            }
            if i < nu && j < nv {
                let avg =
                    (p + at(2 * i + 2, 2 * j) + at(2 * i, 2 * j + 2) + at(2 * i + 2, 2 * j + 2))
                        * 0.25;
                let e = avg.distance(at(2 * i + 1, 2 * j + 1));
                eu = eu.max(e);
                ev = ev.max(e);
            }
        }
    }
    (eu, ev)
}

/// The resolution `(nu, nv)` whose chordal error is at most `tolerance`: starting from one
/// quad, each direction is doubled while its error exceeds the tolerance (up to 1024).
pub fn resolution_for_tolerance(
    surface: &(impl Surface + ?Sized),
    tolerance: f32,
) -> Result<(u32, u32)> {
    if !(tolerance.is_finite() && tolerance > 0.0) {
        return Err(LimnerError::InvalidParameter {
            name: "tolerance",
            value: tolerance.to_string(),
            expected: "finite and > 0",
        });
    }
    let tol = tolerance as f64;
    let (mut nu, mut nv) = (1u32, 1u32);
    loop {
        let (eu, ev) = chordal_error(surface, nu, nv);
        let (more_u, more_v) = (
            eu > tol && nu < MAX_RESOLUTION,
            ev > tol && nv < MAX_RESOLUTION,
        );
        if !more_u && !more_v {
            return Ok((nu, nv));
        }
        // Refine the worse direction first, so a surface curved only one way stays coarse
        // the other way.
        if more_u && (eu >= ev || !more_v) {
            nu *= 2;
        } else {
            nv *= 2;
        }
    }
}

/// The surface as a mesh whose chords stay within `tolerance` of it.
pub fn tessellate_to_tolerance(surface: &(impl Surface + ?Sized), tolerance: f32) -> Result<Mesh> {
    let (nu, nv) = resolution_for_tolerance(surface, tolerance)?;
    tessellate(surface, nu, nv)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::modeling::surfaces::{BezierPatch, Surface};

    /// A cone-like patch: row 0 collapsed to the apex (0, 1, 0), the other rows circles.
    fn apex_patch() -> BezierPatch {
        let mut pts = Vec::new();
        for i in 0..4 {
            let r = i as f32 / 3.0;
            for j in 0..4 {
                let a = j as f32 / 3.0 * std::f32::consts::FRAC_PI_2;
                pts.push(Vec3::new(r * a.cos(), 1.0 - r, r * a.sin()));
            }
        }
        BezierPatch::new(4, 4, &pts).unwrap()
    }

    #[test]
    fn poles_are_snapped_dropped_and_get_the_limit_normal() {
        let patch = apex_patch();
        let (su, sv) = patch.partials(0.0, 0.5);
        assert!(su.length() > 0.5 && sv.length() == 0.0);
        let mesh = tessellate(&patch, 5, 5).unwrap();
        // Row 0 is one point six times; its five quads lose their first triangle.
        let apex = mesh.positions()[0];
        assert!(mesh.positions()[..6].iter().all(|&p| p == apex));
        assert_eq!(mesh.triangle_count(), 2 * 25 - 5);
        // The apex normals are the limits along each column (where the cross product of the
        // partials is zero): what it is a hair's breadth inside.
        for (j, n) in mesh.normals()[..6].iter().enumerate() {
            let v = j as f64 / 5.0;
            let (su, sv) = patch.partials(1e-7, v);
            let inside = su.cross(sv).normalize().as_vec3();
            assert!(n.dot(inside) > 1.0 - 1e-5, "column {j}: {n} vs {inside}");
            // And perpendicular to the slant line through the apex.
            let slant = patch.partials(0.0, v).0.normalize().as_vec3();
            assert!(n.dot(slant).abs() < 1e-4, "{n} · {slant}");
        }
    }

    #[test]
    fn snapping_leaves_ordinary_rows_alone() {
        let mut grid = vec![
            DVec3::ZERO,
            DVec3::new(1e-12, 0.0, 0.0),
            DVec3::new(0.0, 1.0, 0.0),
            DVec3::new(1.0, 1.0, 0.0),
        ];
        snap_collapsed_lines(&mut grid, 2, 2);
        assert_eq!(grid[1], DVec3::ZERO);
        assert_eq!(grid[3], DVec3::new(1.0, 1.0, 0.0));
    }
}
