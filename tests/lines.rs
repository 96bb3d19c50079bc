//! Lines as a real primitive: Bresenham's algorithm (book ch. 10) against its exact octant
//! rules, and line meshes through the CPU pipeline (exactly Bresenham's pixels, clipped,
//! depth-tested, per-vertex color, wide lines as quads), and against the GPU backend.

mod common;

use limner::engine::{Frame, Topology};
use limner::prelude::*;
use limner::systems::scan_conversion::bresenham;
use std::collections::BTreeSet;

/// Ends covering all eight octants, the axes, the diagonals and ties.
fn segments() -> Vec<[i32; 4]> {
    let mut out = vec![];
    for (dx, dy) in [
        (7, 3),
        (3, 7),
        (-3, 7),
        (-7, 3),
        (-7, -3),
        (-3, -7),
        (3, -7),
        (7, -3),
        (9, 0),
        (0, 9),
        (-9, 0),
        (0, -9),
        (5, 5),
        (-5, 5),
        (-5, -5),
        (5, -5),
        (8, 1),
        (1, 8),
        (6, 3),
        (4, 2),
        (-10, 5),
        (11, -2),
        (0, 0),
    ] {
        out.push([20, 20, 20 + dx, 20 + dy]);
    }
    out
}

#[test]
fn bresenham_follows_the_exact_octant_rules() {
    for [x0, y0, x1, y1] in segments() {
        let px: Vec<(i32, i32)> = bresenham(x0, y0, x1, y1).collect();
        let (dx, dy) = (x1 - x0, y1 - y0);
        let x_major = dx.abs() >= dy.abs();
        let n = dx.abs().max(dy.abs());
        // Endpoints included, one pixel per step of the major axis.
        assert_eq!(px.len() as i32, n + 1, "{x0},{y0} → {x1},{y1}");
        assert_eq!(px[0], (x0, y0));
        assert_eq!(*px.last().unwrap(), (x1, y1));
        for (k, w) in px.windows(2).enumerate() {
            let (a, b) = (w[0], w[1]);
            let (major, minor) = if x_major {
                (b.0 - a.0, b.1 - a.1)
            } else {
                (b.1 - a.1, b.0 - a.0)
            };
            assert_eq!(
                major,
                if x_major { dx.signum() } else { dy.signum() },
                "step {k}"
            );
            let minor_sign = if x_major { dy.signum() } else { dx.signum() };
            assert!(minor == 0 || minor == minor_sign, "step {k}: {a:?} → {b:?}");
        }
        // The minor coordinate is the nearest to the exact line: |error| ≤ ½, in integers
        // |2 (minor·n − ideal·n)| ≤ n; on a tie (= n) the walk has kept the minor coordinate.
        for (k, &(x, y)) in px.iter().enumerate() {
            let (minor, d_minor) = if x_major { (y - y0, dy) } else { (x - x0, dx) };
            let exact2n = 2 * k as i64 * d_minor as i64; // 2 n × the ideal minor offset
            let err = 2 * minor as i64 * n as i64 - exact2n;
            assert!(
                err.abs() <= n as i64,
                "{x0},{y0} → {x1},{y1} pixel {k}: error {err}/{}",
                2 * n
            );
            if n > 0 && err.abs() == n as i64 {
                // A tie: the larger minor coordinate, whichever way the segment runs.
                assert!(err > 0, "{x0},{y0} → {x1},{y1} pixel {k}: ties round up");
            }
        }
    }
    // A segment and its reverse cover the same pixels (ties do not depend on direction).
    for [x0, y0, x1, y1] in segments() {
        let fwd: BTreeSet<_> = bresenham(x0, y0, x1, y1).collect();
        let back: BTreeSet<_> = bresenham(x1, y1, x0, y0).collect();
        assert_eq!(fwd, back, "{x0},{y0} → {x1},{y1}");
    }
}

const W: u32 = 64;
const H: u32 = 48;

/// An orthographic view mapping one world unit to one pixel; `at(px, py)` is pixel
/// `(px, py)`'s center at depth `z` (camera at z = 0 looking down −Z).
fn at(px: i32, py: i32, z: f32) -> Vec3 {
    Vec3::new(
        px as f32 + 0.5 - W as f32 / 2.0,
        H as f32 / 2.0 - (py as f32 + 0.5),
        z,
    )
}

fn line_scene(app: &mut App, lines: &[[i32; 4]], width: f32) {
    app.spawn((
        Camera::orthographic(H as f32, 0.5, 100.0).unwrap(),
        Transform::IDENTITY,
    ));
    for (k, &[x0, y0, x1, y1]) in lines.iter().enumerate() {
        let mesh = Mesh::lines(
            vec![at(x0, y0, -5.0 - k as f32), at(x1, y1, -5.0 - k as f32)],
            &[0, 1],
        )
        .unwrap()
        .with_line_width(width)
        .unwrap();
        let mesh = app.add_mesh(mesh);
        let m = app.add_material(Material::unlit(Vec4::ONE));
        app.spawn((Mesh3d(mesh), MeshMaterial(m), Transform::IDENTITY));
    }
}

fn covered(frame: &Frame) -> BTreeSet<(i32, i32)> {
    frame
        .color()
        .chunks(4)
        .enumerate()
        .filter(|(_, p)| p[..3] != [0, 0, 0])
        .map(|(i, _)| ((i % W as usize) as i32, (i / W as usize) as i32))
        .collect()
}

/// The test segments, shifted apart so that each stands alone in the frame.
fn spread(segs: &[[i32; 4]]) -> Vec<Vec<[i32; 4]>> {
    segs.iter().map(|s| vec![*s]).collect()
}

#[test]
fn cpu_lines_cover_exactly_bresenhams_pixels() {
    for lines in spread(&segments()) {
        let mut app = limner::cpu_app(W, H).unwrap();
        line_scene(&mut app, &lines, 1.0);
        let frame = app.render().unwrap().clone();
        let expected: BTreeSet<_> = lines
            .iter()
            .flat_map(|&[a, b, c, d]| bresenham(a, b, c, d))
            .collect();
        assert_eq!(covered(&frame), expected, "{lines:?}");
    }
}

#[test]
fn cpu_lines_are_clipped_depth_tested_and_colored_per_vertex() {
    let mut app = limner::cpu_app(W, H).unwrap();
    app.spawn((
        Camera::orthographic(H as f32, 0.5, 100.0).unwrap(),
        Transform::IDENTITY,
    ));
    // A red-to-blue segment along row 10, from beyond the left edge to pixel 40.
    let colored = Mesh::lines(vec![at(-30, 10, -5.0), at(40, 10, -5.0)], &[0, 1])
        .unwrap()
        .with_colors(vec![
            Vec4::new(1.0, 0.0, 0.0, 1.0),
            Vec4::new(0.0, 0.0, 1.0, 1.0),
        ])
        .unwrap();
    // A segment along row 30 that passes behind an opaque quad over columns 20..40.
    let behind = Mesh::lines(vec![at(5, 30, -20.0), at(60, 30, -20.0)], &[0, 1]).unwrap();
    let quad = Mesh::new(
        vec![
            at(20, 25, -10.0),
            at(20, 35, -10.0),
            at(40, 35, -10.0),
            at(40, 25, -10.0),
        ],
        vec![0, 1, 2, 0, 2, 3],
    )
    .unwrap();
    // A segment crossing the near plane (z from −50 to +10): only its part in front of
    // the near plane is drawn, along row 40.
    let through = Mesh::lines(vec![at(2, 40, -50.0), at(62, 40, 10.0)], &[0, 1]).unwrap();
    let white = app.add_material(Material::unlit(Vec4::ONE));
    let grey = app.add_material(Material::unlit(Vec4::splat(0.5)));
    for (mesh, m) in [
        (colored, white),
        (behind, white),
        (quad, grey),
        (through, white),
    ] {
        let mesh = app.add_mesh(mesh);
        app.spawn((Mesh3d(mesh), MeshMaterial(m), Transform::IDENTITY));
    }
    let frame = app.render().unwrap().clone();
    let px = |x: i32, y: i32| {
        let i = (y as usize * W as usize + x as usize) * 4;
        [frame.color()[i], frame.color()[i + 1], frame.color()[i + 2]]
    };
    // Row 10: columns 0..=40 drawn (clipped at the viewport), red fading to blue.
    for x in 0..=40 {
        assert_ne!(px(x, 10), [0, 0, 0], "column {x}");
    }
    assert_eq!(px(41, 10), [0, 0, 0]);
    let (left, right) = (px(0, 10), px(40, 10));
    assert!(
        left[0] > left[2] && right[2] == 255 && right[0] == 0,
        "{left:?} {right:?}"
    );
    // Along row 10 red decreases monotonically and blue increases.
    for x in 1..=40 {
        assert!(px(x, 10)[0] <= px(x - 1, 10)[0] && px(x, 10)[2] >= px(x - 1, 10)[2]);
    }
    // Row 30: the quad hides the line between its columns.
    assert_eq!(px(10, 30), [255, 255, 255]);
    assert_eq!(px(30, 30), px(30, 27)); // the quad's grey
    assert_ne!(px(30, 30), [255, 255, 255]);
    assert_eq!(px(50, 30), [255, 255, 255]);
    // Row 40: drawn from column 2 up to where it crosses the near plane (z = −0.5 at
    // parameter 49.5 / 60 of the way), not beyond.
    let drawn: Vec<i32> = (0..W as i32).filter(|&x| px(x, 40) != [0, 0, 0]).collect();
    let cross = 2.0 + 60.0 * 49.5 / 60.0;
    assert_eq!(drawn[0], 2);
    assert!(
        (*drawn.last().unwrap() as f32 - cross).abs() <= 1.0,
        "{drawn:?}"
    );
    assert!(drawn.windows(2).all(|w| w[1] == w[0] + 1));
}

#[test]
fn wide_lines_are_quads_of_their_width() {
    let mut app = limner::cpu_app(W, H).unwrap();
    line_scene(&mut app, &[[10, 20, 50, 20]], 5.0);
    let c = covered(&app.render().unwrap().clone());
    // A horizontal 5-pixel-wide rectangle: rows 18..=22 across columns 10..=50 (its ends
    // at the pixel centres of 10 and 50 cover the centres strictly inside).
    for y in 18..=22 {
        assert!((11..50).all(|x| c.contains(&(x, y))), "row {y}");
    }
    assert!(!c.iter().any(|&(_, y)| !(18..=22).contains(&y)));
    assert!(
        Mesh::lines(vec![Vec3::ZERO, Vec3::X], &[0, 1])
            .unwrap()
            .with_line_width(0.5)
            .is_err()
    );
    assert!(
        Mesh::lines(vec![Vec3::ZERO, Vec3::X], &[0, 1])
            .unwrap()
            .with_line_width(f32::NAN)
            .is_err()
    );
    assert_eq!(
        Mesh::lines(vec![Vec3::ZERO, Vec3::X], &[0, 1])
            .unwrap()
            .topology(),
        Topology::Lines
    );
}

/// Where the exact line passes through the corner between two candidate pixels (a tie),
/// the candidate Bresenham did not pick.
fn tie_alternates([x0, y0, x1, y1]: [i32; 4]) -> Vec<(i32, i32)> {
    let (dx, dy) = (x1 - x0, y1 - y0);
    let x_major = dx.abs() >= dy.abs();
    let n = dx.abs().max(dy.abs()) as i64;
    bresenham(x0, y0, x1, y1)
        .enumerate()
        .filter_map(|(k, (x, y))| {
            let (minor, d_minor) = if x_major { (y - y0, dy) } else { (x - x0, dx) };
            let err = 2 * minor as i64 * n - 2 * k as i64 * d_minor as i64;
            (n > 0 && err.abs() == n).then(|| {
                let other = if err > 0 { -1 } else { 1 };
                if x_major {
                    (x, y + other)
                } else {
                    (x + other, y)
                }
            })
        })
        .collect()
}

/// CPU and GPU agree on line pixels, with the documented tolerance: the GPU draws line
/// lists with the device's own line rasterization (Vulkan's non-strict lines; on lavapipe
/// the diamond-exit rule). That covers Bresenham's pixels except that it leaves out one
/// endpoint's pixel (its lines are half-open; lavapipe drops the end that is last in (x, y)
/// order), and where the exact line passes through the corner between two candidate pixels
/// (a tie, which Bresenham breaks towards the larger coordinate) it covers both. So the
/// GPU's pixels must be exactly the CPU's, minus one endpoint, plus those tie alternates.
/// Other devices may rasterize non-strict lines differently; they are held to: every pixel
/// of either set within one pixel of the other's, and ≥ 80 % of the CPU's pixels shared.
#[cfg(feature = "gpu")]
#[test]
fn cpu_and_gpu_agree_on_line_pixels() {
    let gpu = match limner::app(W, H, limner::Backend::Gpu) {
        Ok(app) => app,
        Err(e @ limner::LimnerError::NoGpuAdapter { .. }) => {
            if std::env::var("LIMNER_REQUIRE_GPU").is_ok_and(|v| v == "1") {
                panic!("LIMNER_REQUIRE_GPU=1 but the GPU backend is unavailable: {e}");
            }
            eprintln!("skipping: {e}");
            return;
        }
        Err(e) => panic!("{e}"),
    };
    // The exact rule is lavapipe's (llvmpipe); other devices may draw non-strict lines as
    // parallelograms, held to the one-pixel tolerance only.
    let adapter = gpu
        .world()
        .resource::<limner::systems::gpu::context::GpuContext>()
        .adapter_name();
    let software = adapter.contains("llvmpipe");
    eprintln!("adapter {adapter}: exact rule {software}");
    drop(gpu);
    let near = |a: (i32, i32), set: &BTreeSet<(i32, i32)>| {
        (-1..=1).any(|dx| (-1..=1).any(|dy| set.contains(&(a.0 + dx, a.1 + dy))))
    };
    let (mut shared, mut total) = (0usize, 0usize);
    // Zero-length segments are left out: the CPU draws their one pixel, GPUs nothing.
    let segs: Vec<[i32; 4]> = segments()
        .into_iter()
        .filter(|s| s[..2] != s[2..])
        .collect();
    for lines in spread(&segs) {
        let mut cpu = limner::cpu_app(W, H).unwrap();
        let mut gpu = limner::app(W, H, limner::Backend::Gpu).unwrap();
        line_scene(&mut cpu, &lines, 1.0);
        line_scene(&mut gpu, &lines, 1.0);
        let c = covered(&cpu.render().unwrap().clone());
        let g = covered(&gpu.render().unwrap().clone());
        let [x0, y0, x1, y1] = lines[0];
        let ties = tie_alternates(lines[0]);
        let expect = |p: (i32, i32)| {
            let mut e = c.clone();
            e.remove(&p);
            e.extend(ties.iter().copied().filter(|&t| t != p));
            e
        };
        if software {
            assert!(
                g == expect((x0, y0)) || g == expect((x1, y1)),
                "{lines:?}: GPU {g:?}, CPU {c:?}, ties {ties:?}"
            );
        }
        // Any device: every pixel of either within one pixel of the other's.
        assert!(
            c.iter().all(|p| near(*p, &g)),
            "{lines:?}: GPU {g:?}, CPU {c:?}"
        );
        assert!(g.iter().all(|p| near(*p, &c)));
        shared += c.intersection(&g).count();
        total += c.len();
    }
    if software {
        assert_eq!(shared + segs.len(), total);
    } else {
        assert!(
            shared * 10 >= total * 8,
            "{shared} of {total} CPU line pixels on the GPU"
        );
    }
}

/// Lines wider than a pixel on both backends: the GPU's vertex shader expands each segment
/// into the CPU's quad (half the width to either side in screen space), so the covered
/// pixels agree except where a quad's edge passes within the sub-pixel rounding of a
/// pixel centre.
#[cfg(feature = "gpu")]
#[test]
fn cpu_and_gpu_agree_on_wide_lines() {
    let segments = [
        [10, 20, 50, 20],
        [12, 5, 40, 40],
        [60, 45, 20, 30],
        [55, 5, 55, 40],
    ];
    let Some((cpu, gpu)) = common::gpu::both(W, H, |app| line_scene(app, &segments, 5.0)) else {
        return;
    };
    let (c, g) = (covered(&cpu), covered(&gpu));
    assert!(c.len() > 600, "the lines cover {} pixels", c.len());
    let differ = c.symmetric_difference(&g).count();
    assert!(
        differ * 100 <= c.len(),
        "{differ} of {} covered pixels differ between CPU and GPU",
        c.len()
    );
}
