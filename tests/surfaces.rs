//! Surfaces (book ch. 7): the Utah teapot's 32 patches, NURBS surfaces of revolution,
//! sweeps and lofts, and their tessellation (normals from derivatives, poles, tolerance).

use limner::LimnerError;
use limner::modeling::surfaces::Surface;
use limner::modeling::teapot::{teapot_data, teapot_patches};
use limner::modeling::tessellate::{chordal_error, resolution_for_tolerance};
use limner::modeling::{
    BezierCurve, BezierPatch, Loft, NurbsCurve, NurbsSurface, Sweep, tessellate,
    tessellate_to_tolerance,
};
use limner::prelude::*;
use limner::shapes;

/// The four boundary edges of a 4 × 4 patch as index lists (in the file's row-major order):
/// first row, last row, first column, last column.
fn edges(idx: &[usize; 16]) -> [[usize; 4]; 4] {
    [
        [idx[0], idx[1], idx[2], idx[3]],
        [idx[12], idx[13], idx[14], idx[15]],
        [idx[0], idx[4], idx[8], idx[12]],
        [idx[3], idx[7], idx[11], idx[15]],
    ]
}

/// The mesh vertices of patch `k` along edge `e` (as numbered by `edges`), in edge order.
/// `shapes::teapot` transposes each patch: mesh row i runs along the file's columns.
fn edge_vertices(mesh: &Mesh, k: usize, e: usize, n: usize) -> Vec<Vec3> {
    let base = k * (n + 1) * (n + 1);
    let at = |i: usize, j: usize| mesh.positions()[base + i * (n + 1) + j];
    (0..=n)
        .map(|s| match e {
            // File row 0 = file index (0, s) = mesh (i = s, j = 0).
            0 => at(s, 0),
            1 => at(s, n),
            2 => at(0, s),
            _ => at(n, s),
        })
        .collect()
}

#[test]
fn the_teapot_has_32_patches_whose_shared_edges_coincide_vertex_for_vertex() {
    let data = teapot_data().unwrap();
    assert_eq!(data.patches.len(), 32);
    assert_eq!(data.vertices.len(), 306);
    assert_eq!(teapot_patches().unwrap().len(), 32);
    let n = 7;
    let mesh = shapes::teapot(n as u32).unwrap();
    assert_eq!(mesh.positions().len(), 32 * (n + 1) * (n + 1));
    // Two triangles per quad; the 8 patches with a collapsed row (lid top 21–24, bottom
    // 29–32) lose one triangle per quad of that row.
    assert_eq!(mesh.triangle_count(), 32 * 2 * n * n - 8 * n);
    let mut shared = 0;
    for a in 0..32 {
        for b in a + 1..32 {
            for (ea, la) in edges(&data.patches[a]).iter().enumerate() {
                for (eb, lb) in edges(&data.patches[b]).iter().enumerate() {
                    let mut rev = *lb;
                    rev.reverse();
                    if la == lb || *la == rev {
                        // A collapsed edge (one control point four times) is a pole.
                        if la.iter().all(|&i| i == la[0]) {
                            continue;
                        }
                        shared += 1;
                        let va = edge_vertices(&mesh, a, ea, n);
                        let mut vb = edge_vertices(&mesh, b, eb, n);
                        if la != lb {
                            vb.reverse();
                        }
                        assert_eq!(va, vb, "patches {a} and {b} edges {ea}/{eb} crack");
                    }
                }
            }
        }
    }
    // Rim, body, lid, bottom and handle/spout seams: every patch shares at least two.
    assert!(shared >= 48, "{shared} shared edges");
}

#[test]
fn teapot_normals_come_from_the_patches_and_face_outwards() {
    let mesh = shapes::teapot(8).unwrap();
    let (p, nrm) = (mesh.positions(), mesh.normals());
    assert!(
        nrm.iter().all(|n| (n.length() - 1.0).abs() < 1e-4),
        "unit normals, poles included"
    );
    // Faces are counter-clockwise around their vertex normals.
    let mut agree = 0;
    let mut total = 0;
    for t in mesh.indices().chunks(3) {
        let [a, b, c] = [t[0], t[1], t[2]].map(|i| i as usize);
        let face = (p[b] - p[a]).cross(p[c] - p[a]);
        if face.length() < 1e-9 {
            continue;
        }
        for v in [a, b, c] {
            total += 1;
            if face.dot(nrm[v]) > 0.0 {
                agree += 1;
            }
        }
    }
    assert_eq!(agree, total);
    // The lid's apex and the bottom's centre are poles: their normals point straight up
    // and down.
    let top = p
        .iter()
        .zip(nrm)
        .max_by(|a, b| a.0.y.total_cmp(&b.0.y))
        .unwrap();
    assert!(top.1.y > 0.999, "apex normal {}", top.1);
    let bottom = p
        .iter()
        .zip(nrm)
        .filter(|(q, _)| q.x == 0.0 && q.z == 0.0)
        .min_by(|a, b| a.0.y.total_cmp(&b.0.y))
        .unwrap();
    assert!(bottom.1.y < -0.999, "bottom normal {}", bottom.1);
    // Outwards: the body's normals point away from the axis at mid-height.
    let body: Vec<_> = p
        .iter()
        .zip(nrm)
        .filter(|(q, _)| (q.y - 1.2).abs() < 0.1 && q.x.hypot(q.z) > 1.8 && q.x.abs() < 1.0)
        .collect();
    assert!(!body.is_empty());
    for (q, n) in body {
        assert!(
            Vec2::new(q.x, q.z).dot(Vec2::new(n.x, n.z)) > 0.0,
            "{q} {n}"
        );
    }
    assert!(matches!(
        shapes::teapot(0),
        Err(LimnerError::InvalidParameter { .. })
    ));
}

#[test]
fn bezier_patch_normals_are_the_cross_product_of_the_derivatives() {
    // A saddle z = x y over [0,1]² as a bilinear patch elevated to bicubic rows/columns.
    let mut pts = Vec::new();
    for i in 0..4 {
        for j in 0..4 {
            let (x, y) = (i as f32 / 3.0, j as f32 / 3.0);
            pts.push(Vec3::new(x, y, x * y));
        }
    }
    let patch = BezierPatch::new(4, 4, &pts).unwrap();
    let mesh = tessellate(&patch, 6, 6).unwrap();
    for (p, n) in mesh.positions().iter().zip(mesh.normals()) {
        // z = x y: S_u × S_v = (1, 0, y) × (0, 1, x) = (−y, −x, 1).
        let exact = Vec3::new(-p.y, -p.x, 1.0).normalize();
        assert!((*n - exact).length() < 1e-5, "{p}: {n} vs {exact}");
        assert!((p.z - p.x * p.y).abs() < 1e-6);
    }
    assert_eq!(mesh.triangle_count(), 72);
}

fn semicircle(radius: f32) -> NurbsCurve {
    // The right half of the circle, from the south pole up to the north pole (x ≥ 0).
    let h = std::f32::consts::FRAC_1_SQRT_2;
    let r = radius;
    NurbsCurve::new(
        2,
        vec![
            Vec3::new(0.0, -r, 0.0),
            Vec3::new(r, -r, 0.0),
            Vec3::new(r, 0.0, 0.0),
            Vec3::new(r, r, 0.0),
            Vec3::new(0.0, r, 0.0),
        ],
        &[1.0, h, 1.0, h, 1.0],
        vec![0.0, 0.0, 0.0, 0.5, 0.5, 1.0, 1.0, 1.0],
    )
    .unwrap()
}

#[test]
fn a_revolved_semicircle_is_an_exact_sphere_with_radial_normals() {
    let sphere = NurbsSurface::revolution(&semicircle(2.0)).unwrap();
    let [(u0, u1), (v0, v1)] = sphere.domain();
    for i in 0..=40 {
        for j in 0..=40 {
            let (u, v) = (
                u0 + (u1 - u0) * i as f64 / 40.0,
                v0 + (v1 - v0) * j as f64 / 40.0,
            );
            // The profile's weights are f32 (√2/2 rounded), so the circle is exact to f32 precision.
            assert!((sphere.point(u, v).length() - 2.0).abs() < 1e-6);
        }
    }
    let mesh = tessellate(&sphere, 16, 32).unwrap();
    for (p, n) in mesh.positions().iter().zip(mesh.normals()) {
        assert!((p.length() - 2.0).abs() < 1e-6);
        // Outward and radial, at the poles too.
        assert!((*n - p.normalize()).length() < 1e-4, "{p}: {n}");
    }
    // The pole rows collapse: one triangle per quad is dropped there.
    assert_eq!(mesh.triangle_count(), 2 * 16 * 32 - 2 * 32);
}

#[test]
fn chordal_tolerance_picks_a_resolution_that_meets_it() {
    let sphere = NurbsSurface::revolution(&semicircle(1.0)).unwrap();
    let mut sizes = Vec::new();
    for tol in [0.05f32, 0.01, 0.001] {
        let (nu, nv) = resolution_for_tolerance(&sphere, tol).unwrap();
        let (eu, ev) = chordal_error(&sphere, nu, nv);
        assert!(
            eu <= tol as f64 && ev <= tol as f64,
            "{tol}: {nu}x{nv} {eu} {ev}"
        );
        sizes.push(nu * nv);
    }
    // A finer tolerance needs more quads.
    assert!(sizes[0] < sizes[1] && sizes[1] < sizes[2], "{sizes:?}");
    let mesh = tessellate_to_tolerance(&sphere, 0.01).unwrap();
    assert!(mesh.triangle_count() > 0);
    assert!(resolution_for_tolerance(&sphere, 0.0).is_err());
    assert!(resolution_for_tolerance(&sphere, f32::NAN).is_err());
}

#[test]
fn sweeps_and_lofts_follow_their_curves() {
    // A circle of radius 0.5 swept along a straight line is a cylinder of radius 0.5.
    let profile = NurbsCurve::circle(0.5).unwrap();
    let path = NurbsCurve::from_bezier(
        &BezierCurve::new(vec![Vec3::ZERO, Vec3::new(0.0, 3.0, 0.0)]).unwrap(),
    );
    let tube = Sweep::new(profile.clone(), path).unwrap();
    let mesh = tessellate(&tube, 32, 8).unwrap();
    for (p, n) in mesh.positions().iter().zip(mesh.normals()) {
        assert!((Vec2::new(p.x, p.z).length() - 0.5).abs() < 1e-5, "{p}");
        assert!(n.y.abs() < 1e-3 && (Vec2::new(n.x, n.z).length() - 1.0).abs() < 1e-3);
    }
    // Swept along a quarter circle the profile stays perpendicular to the path.
    let bend = NurbsCurve::from_rational_bezier(
        &limner::modeling::RationalBezierCurve::new(
            vec![
                Vec3::new(3.0, 0.0, 0.0),
                Vec3::new(3.0, 0.0, 3.0),
                Vec3::new(0.0, 0.0, 3.0),
            ],
            &[1.0, std::f32::consts::FRAC_1_SQRT_2, 1.0],
        )
        .unwrap(),
    );
    let torus = Sweep::new(profile.clone(), bend).unwrap();
    for i in 0..=10 {
        for j in 0..=10 {
            let p = torus.point(i as f64 / 10.0, j as f64 / 10.0);
            let ring = (p.x * p.x + p.z * p.z).sqrt();
            let d = ((ring - 3.0).powi(2) + p.y * p.y).sqrt();
            assert!((d - 0.5).abs() < 1e-3, "{p}: {d}");
        }
    }
    // A loft through circles of radius 1, 2, 1 at heights 0, 1, 2 passes through each.
    let ring = |r: f32, y: f32| {
        let c = NurbsCurve::circle(r).unwrap();
        let pts: Vec<Vec3> = c
            .control_points()
            .iter()
            .map(|p| Vec3::new(p.x, y, p.y))
            .collect();
        NurbsCurve::new(2, pts, &c.weights(), c.knots()).unwrap()
    };
    let loft = Loft::new(vec![ring(1.0, 0.0), ring(2.0, 1.0), ring(1.0, 2.0)]).unwrap();
    for (k, r) in [(0.0, 1.0), (1.0, 2.0), (2.0, 1.0)] {
        for j in 0..=8 {
            let p = loft.point(j as f64 / 8.0, k);
            assert!(((p.x * p.x + p.z * p.z).sqrt() - r).abs() < 1e-6 && (p.y - k).abs() < 1e-9);
        }
    }
    assert!(tessellate(&loft, 16, 8).is_ok());
    assert!(matches!(
        Loft::new(vec![ring(1.0, 0.0)]),
        Err(LimnerError::TooFewControlPoints { .. })
    ));
}

#[test]
fn bad_surfaces_get_typed_errors() {
    assert!(matches!(
        BezierPatch::new(1, 4, &[Vec3::ZERO; 4]),
        Err(LimnerError::TooFewControlPoints { .. })
    ));
    let mut pts = [Vec3::ZERO; 16];
    pts[5] = Vec3::new(0.0, f32::NAN, 0.0);
    assert!(matches!(
        BezierPatch::bicubic(&pts),
        Err(LimnerError::NonFiniteControlPoint { index: 5, .. })
    ));
    let grid: Vec<Vec3> = (0..9)
        .map(|i| Vec3::new((i % 3) as f32, 0.0, (i / 3) as f32))
        .collect();
    let k = vec![0.0, 0.0, 0.0, 1.0, 1.0, 1.0];
    assert!(NurbsSurface::bspline(2, 2, 3, 3, &grid, k.clone(), k.clone()).is_ok());
    assert!(matches!(
        NurbsSurface::bspline(
            2,
            2,
            3,
            3,
            &grid,
            vec![0.0, 0.0, 1.0, 0.5, 1.0, 1.0],
            k.clone()
        ),
        Err(LimnerError::InvalidKnotVector { .. })
    ));
    let mut w = vec![1.0; 9];
    w[4] = -2.0;
    assert!(matches!(
        NurbsSurface::new(2, 2, 3, 3, &grid, &w, k.clone(), k.clone()),
        Err(LimnerError::InvalidWeight { index: 4, .. })
    ));
    assert!(matches!(
        NurbsSurface::bspline(0, 2, 3, 3, &grid, k.clone(), k.clone()),
        Err(LimnerError::InvalidDegree { degree: 0, .. })
    ));
    let patch = BezierPatch::bicubic(&[Vec3::ZERO; 16]).unwrap();
    assert!(tessellate(&patch, 0, 4).is_err());
    assert!(tessellate(&patch, 4, 5000).is_err());
}
