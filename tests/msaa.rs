//! Anti-aliasing (issue 19): 4× multisampling at Vulkan's standard sample locations and
//! N×N supersampling, on both backends.
//!
//! The coverage reference here is the test's own: each of the four sample points
//! ((0.375, 0.125), (0.875, 0.375), (0.125, 0.625), (0.625, 0.875) of the pixel) is
//! decided by exact i128 edge functions, ties broken by nudging the point by an
//! infinitesimal (ε, ε²) (right, then down), which is the top-left rule.

mod common;

use limner::engine::Antialiasing;
use limner::engine::pipeline::{BlendLayer, ColorBuffer};
use limner::prelude::*;

/// The four standard sample points in 1/256 pixel from the pixel's top-left corner.
const SAMPLES: [(i128, i128); 4] = [(96, 32), (224, 96), (32, 160), (160, 224)];

const W: u32 = 64;
const H: u32 = 32;

/// An orthographic camera at the origin showing `W × H` world units on `W × H` pixels:
/// world `(x, y)` is screen `(x + W/2, H/2 − y)` pixels, exactly (powers of two).
fn camera(app: &mut App) {
    app.spawn((
        Camera::orthographic(H as f32, 0.5, 1000.0).unwrap(),
        Transform::IDENTITY,
    ));
}

/// Screen point (1/256 pixel) to world position at depth `z`.
fn world(p: (i32, i32), z: f32) -> Vec3 {
    Vec3::new(
        p.0 as f32 / 256.0 - (W / 2) as f32,
        (H / 2) as f32 - p.1 as f32 / 256.0,
        z,
    )
}

/// A white unlit double-sided mesh of screen-space triangles (1/256 pixel) at depth `z`.
fn spawn_triangles(app: &mut App, triangles: &[[(i32, i32); 3]], color: Vec4, z: f32) -> Entity {
    let positions: Vec<Vec3> = triangles.iter().flatten().map(|&p| world(p, z)).collect();
    let indices = (0..positions.len() as u32).collect();
    let mesh = app.add_mesh(Mesh::new(positions, indices).unwrap());
    let material = app.add_material(Material {
        double_sided: true,
        ..Material::unlit(color)
    });
    app.spawn((Mesh3d(mesh), MeshMaterial(material), Transform::IDENTITY))
}

/// Whether screen point `p` (1/256 pixel) is inside the triangle by the top-left rule.
fn inside(v: [(i32, i32); 3], p: (i128, i128)) -> bool {
    let v = v.map(|(x, y)| (i128::from(x), i128::from(y)));
    let area = (v[1].0 - v[0].0) * (v[2].1 - v[0].1) - (v[2].0 - v[0].0) * (v[1].1 - v[0].1);
    if area == 0 {
        return false;
    }
    (0..3).all(|i| {
        let (a, b) = (v[i], v[(i + 1) % 3]);
        let f = |q: (i128, i128)| {
            ((b.0 - a.0) * (q.1 - a.1) - (b.1 - a.1) * (q.0 - a.0)) * area.signum()
        };
        let value = f(p);
        let grad_x = f((p.0 + 1, p.1)) - value;
        let grad_y = f((p.0, p.1 + 1)) - value;
        value > 0 || (value == 0 && (grad_x > 0 || (grad_x == 0 && grad_y > 0)))
    })
}

/// Samples of each pixel inside any of `triangles` (they must not overlap).
fn expected_coverage(triangles: &[[(i32, i32); 3]]) -> Vec<u32> {
    let mut coverage = vec![0; (W * H) as usize];
    for y in 0..H {
        for x in 0..W {
            for (sx, sy) in SAMPLES {
                let p = (i128::from(x) * 256 + sx, i128::from(y) * 256 + sy);
                if triangles.iter().any(|&t| inside(t, p)) {
                    coverage[(y * W + x) as usize] += 1;
                }
            }
        }
    }
    coverage
}

/// The sRGB byte of `k/4` white, the test's own encode.
fn byte_of(k: u32) -> u8 {
    common::srgb_encode(k as f32 / 4.0)
}

/// A CPU app with 4× multisampling.
fn msaa_app() -> App {
    let mut app = limner::cpu_app(W, H).unwrap();
    app.set_antialiasing(Antialiasing::msaa(4).unwrap());
    app
}

/// Renders `triangles` white on black with 4× MSAA and checks every pixel's resolved
/// coverage (its red byte) against the count of sample points inside.
fn check_coverage(name: &str, triangles: &[[(i32, i32); 3]]) {
    let mut app = msaa_app();
    camera(&mut app);
    spawn_triangles(&mut app, triangles, Vec4::ONE, -1.0);
    let frame = app.render().unwrap();
    let expected = expected_coverage(triangles);
    for (i, &k) in expected.iter().enumerate() {
        let got = frame.color()[i * 4];
        assert_eq!(
            got,
            byte_of(k),
            "{name}: pixel ({}, {}) should have {k} of 4 samples covered",
            i as u32 % W,
            i as u32 / W
        );
        // The frame's depth is the nearest sample's: the triangle's wherever one is covered.
        assert_eq!(frame.depth()[i] < 1.0, k > 0, "{name}: depth at pixel {i}");
    }
}

#[test]
fn msaa_coverage_counts_the_standard_samples_of_random_triangles() {
    let mut rng = limner::testing::Rng::seeded(0x2545_F491_4F6C_DD1D);
    for k in 0..60 {
        let size = [2, 8, 40][k % 3];
        let (cx, cy) = (rng.subpixel(4, W as i32 - 4), rng.subpixel(4, H as i32 - 4));
        let t = [(); 3].map(|_| {
            (
                cx + rng.subpixel(-size, size) / 2,
                cy + rng.subpixel(-size, size) / 2,
            )
        });
        check_coverage(&format!("random triangle {k} {t:?}"), &[t]);
    }
}

#[test]
fn msaa_coverage_on_sample_points_follows_the_top_left_rule() {
    // Vertices on sample points and pixel-aligned edges: ties everywhere.
    let at =
        |x: i32, y: i32, s: usize| (x * 256 + SAMPLES[s].0 as i32, y * 256 + SAMPLES[s].1 as i32);
    check_coverage(
        "sample-point vertices",
        &[[at(3, 2, 0), at(20, 2, 0), at(3, 20, 0)]],
    );
    check_coverage(
        "axis-aligned",
        &[[(512, 512), (512 + 10 * 256, 512), (512, 512 + 9 * 256)]],
    );
    check_coverage(
        "through samples",
        &[[at(5, 5, 1), at(30, 9, 2), at(12, 28, 3)]],
    );
}

#[test]
fn msaa_hides_blended_surfaces_behind_opaque_samples() {
    // An opaque white rectangle over the left half, a half-transparent red quad behind it
    // over the whole frame: the blend pass tests each sample against the opaque depth, so
    // the red shows only where no opaque sample is in front.
    let mut app = msaa_app();
    camera(&mut app);
    let (w, h) = ((W * 256) as i32, (H * 256) as i32);
    let left = [
        [(0, 0), (w / 2, 0), (0, h)],
        [(w / 2, 0), (w / 2, h), (0, h)],
    ];
    spawn_triangles(&mut app, &left, Vec4::ONE, -1.0);
    // One triangle beyond the frame (a blended mesh's own inner edges are composed
    // triangle by triangle, an approximation of their own).
    let whole = [(-w, -h), (5 * w, -h), (-w, 5 * h)];
    let positions: Vec<Vec3> = whole.iter().map(|&p| world(p, -2.0)).collect();
    let mesh = app.add_mesh(Mesh::new(positions, (0..3).collect()).unwrap());
    let glass = app.add_material(Material {
        double_sided: true,
        alpha_mode: AlphaMode::Blend,
        ..Material::unlit(Vec4::new(1.0, 0.0, 0.0, 0.5))
    });
    app.spawn((Mesh3d(mesh), MeshMaterial(glass), Transform::IDENTITY));
    let frame = app.render().unwrap();
    let red = common::srgb_encode(0.5);
    for y in 0..H {
        for x in 0..W {
            let px = frame.pixel(x, y).unwrap();
            if x < W / 2 {
                assert_eq!(px, [255, 255, 255, 255], "opaque pixel ({x}, {y})");
            } else {
                assert_eq!(&px[..3], &[red, 0, 0], "glass pixel ({x}, {y})");
            }
        }
    }
}

#[test]
fn msaa_shared_edges_have_no_seams() {
    // Quads and fans split into triangles at random grid points: each sample belongs to
    // exactly one triangle, so pixels inside the mesh have all four.
    let mut rng = limner::testing::Rng::seeded(0x9E37_79B9_7F4A_7C15);
    for k in 0..20 {
        let q = [
            (rng.subpixel(1, 20), rng.subpixel(1, 12)),
            (rng.subpixel(40, 62), rng.subpixel(1, 12)),
            (rng.subpixel(40, 62), rng.subpixel(20, 31)),
            (rng.subpixel(1, 20), rng.subpixel(20, 31)),
        ];
        let c = (rng.subpixel(25, 35), rng.subpixel(13, 18));
        let fan: Vec<[(i32, i32); 3]> = (0..4).map(|i| [c, q[i], q[(i + 1) % 4]]).collect();
        check_coverage(&format!("fan {k}"), &fan);
        let split = [[q[0], q[1], q[2]], [q[0], q[2], q[3]]];
        check_coverage(&format!("quad {k}"), &split);
        // Interior pixels of the fan (all samples inside the quad) are fully covered.
        let mut app = msaa_app();
        camera(&mut app);
        spawn_triangles(&mut app, &fan, Vec4::ONE, -1.0);
        let frame = app.render().unwrap();
        let full = expected_coverage(&fan).iter().filter(|&&n| n == 4).count();
        let white = frame.color().chunks(4).filter(|p| p[0] == 255).count();
        assert_eq!(white, full);
        assert!(full > 200, "fan {k}: {full} interior pixels");
    }
}

/// The box resolve of edge pixels that show several triangles: every pixel's linear color
/// is the mean of its four samples' colors, each sample showing the color of the triangle
/// its point is inside (by the test's own top-left rule) or the clear color. Fans of thin
/// triangles in distinct colors on a colored background give pixels with two, three and
/// four different colors among their samples, in every order.
#[test]
fn msaa_edge_pixels_average_their_samples_colors() {
    let clear = Vec4::new(0.05, 0.3, 0.15, 1.0);
    let palette = |k: usize| {
        let k = k as f32;
        Vec4::new(
            (0.9 - 0.11 * k).abs(),
            (0.2 + 0.37 * k) % 1.0,
            (0.6 + 0.23 * k) % 1.0,
            1.0,
        )
    };
    let mut rng = limner::testing::Rng::seeded(0xD1B5_4A32_D192_ED03);
    let mut mixed = [0usize; 5];
    for fan in 0..8 {
        let mut app = msaa_app();
        app.spawn((
            Camera::orthographic(H as f32, 0.5, 1000.0)
                .unwrap()
                .with_clear_color(clear),
            Transform::IDENTITY,
        ));
        // Rim points at sorted random angles around the center: a convex fan whose
        // triangles share edges and do not overlap, thin where the angles are close.
        let center = (rng.subpixel(28, 36), rng.subpixel(14, 18));
        let mut angles: Vec<f32> = (0..9)
            .map(|_| rng.range(0.0, std::f32::consts::TAU))
            .collect();
        angles.sort_by(f32::total_cmp);
        let rim: Vec<(i32, i32)> = angles
            .iter()
            .map(|a| {
                let r = 256.0 * 13.0;
                (
                    center.0 + (r * a.cos()) as i32,
                    center.1 + (r * a.sin()) as i32,
                )
            })
            .collect();
        let triangles: Vec<[(i32, i32); 3]> = (0..rim.len())
            .map(|i| [center, rim[i], rim[(i + 1) % rim.len()]])
            .collect();
        for (k, &t) in triangles.iter().enumerate() {
            spawn_triangles(&mut app, &[t], palette(k + fan), -1.0);
        }
        app.render().unwrap();
        let color = app.world().resource::<ColorBuffer>();
        for y in 0..H {
            let span = color.spans[y as usize];
            for x in 0..W {
                let shown = SAMPLES.map(|(sx, sy)| {
                    let p = (i128::from(x) * 256 + sx, i128::from(y) * 256 + sy);
                    triangles.iter().position(|&t| inside(t, p))
                });
                let mut distinct = shown.to_vec();
                distinct.sort();
                distinct.dedup();
                mixed[distinct.len()] += 1;
                let expected = shown
                    .iter()
                    .map(|s| s.map_or(clear, |k| palette(k + fan)))
                    .sum::<Vec4>()
                    / 4.0;
                let got = if (span.start..span.end).contains(&x) {
                    color.color[(y * W + x) as usize]
                } else {
                    color.clear
                };
                assert!(
                    (got - expected).abs().max_element() < 1e-6,
                    "fan {fan}: pixel ({x}, {y}) shows {shown:?}: {got} instead of {expected}"
                );
            }
        }
    }
    // The fans did make pixels of two, three and four colors.
    assert!(
        mixed[2] > 400 && mixed[3] > 20 && mixed[4] > 0,
        "pixels by colors shown: {mixed:?}"
    );
}

/// A lit scene with everything that touches multisampling: Phong spheres (edges against the
/// background and each other), a lit floor, an alpha-masked quad and a blended one.
fn shaded_scene(app: &mut App) {
    scene(app, true);
}

/// [`shaded_scene`], with or without its blended quad.
fn scene(app: &mut App, glass: bool) {
    app.spawn((
        Camera::perspective(0.9, 0.1, 50.0).unwrap(),
        Transform::from_xyz(0.0, 2.5, 5.0).looking_at(Vec3::ZERO, Vec3::Y),
    ));
    let sphere = app.add_mesh(shapes::uv_sphere(0.8, 24, 12).unwrap());
    let floor = app.add_mesh(shapes::plane(8.0, 8.0).unwrap());
    for (k, x) in [-1.4f32, 0.0, 1.4].into_iter().enumerate() {
        let m = app.add_material(Material {
            base_color: Vec4::new(0.3 + 0.3 * k as f32, 0.5, 0.8 - 0.2 * k as f32, 1.0),
            shading: ShadingModel::Phong,
            specular: 0.5,
            shininess: 24.0,
            ..Material::default()
        });
        app.spawn((
            Mesh3d(sphere),
            MeshMaterial(m),
            Transform::from_xyz(x, 0.8, -0.3 * k as f32),
        ));
    }
    let m = app.add_material(Material {
        base_color: Vec4::new(0.6, 0.6, 0.5, 1.0),
        ..Material::default()
    });
    app.spawn((Mesh3d(floor), MeshMaterial(m), Transform::IDENTITY));
    let quad = app.add_mesh(shapes::plane(1.5, 1.5).unwrap());
    let glass_material = app.add_material(Material {
        alpha_mode: AlphaMode::Blend,
        double_sided: true,
        ..Material::unlit(Vec4::new(0.2, 0.4, 1.0, 0.5))
    });
    if glass {
        app.spawn((
            Mesh3d(quad),
            MeshMaterial(glass_material),
            Transform::from_xyz(0.5, 1.2, 1.2).with_rotation(Quat::from_rotation_x(1.2)),
        ));
    }
    // Alpha-masked: vertex alphas 0 to 1 across the quad, cut at 0.5 (per pixel, at its
    // center, on both backends).
    let colors = vec![
        Vec4::new(1.0, 0.6, 0.2, 0.0),
        Vec4::new(1.0, 0.6, 0.2, 1.0),
        Vec4::new(1.0, 0.6, 0.2, 1.0),
        Vec4::new(1.0, 0.6, 0.2, 0.0),
    ];
    let leaf = app.add_mesh(
        shapes::plane(1.2, 1.2)
            .unwrap()
            .with_colors(colors)
            .unwrap(),
    );
    let cut = app.add_material(Material {
        alpha_mode: AlphaMode::Mask { cutoff: 0.5 },
        double_sided: true,
        ..Material::unlit(Vec4::ONE)
    });
    app.spawn((
        Mesh3d(leaf),
        MeshMaterial(cut),
        Transform::from_xyz(-1.0, 1.4, 0.8)
            .with_rotation(Quat::from_rotation_x(1.0) * Quat::from_rotation_y(0.4)),
    ));
    app.spawn((
        Light::directional(1.5),
        Transform::IDENTITY.looking_to(Vec3::new(0.3, -1.0, -0.4), Vec3::Y),
    ));
}

fn render_with(threads: usize, aa: Antialiasing, shadows: bool) -> (Vec<u8>, Vec<u32>) {
    let mut app = limner::cpu_app(240, 160).unwrap();
    app.set_threads(threads).unwrap();
    app.set_antialiasing(aa);
    shaded_scene(&mut app);
    if shadows {
        let settings = ShadowSettings::with_map_size(512);
        limner::systems::io::gltf::cast_shadows(&mut app, settings).unwrap();
    }
    let mut last = (Vec::new(), Vec::new());
    for _ in 0..2 {
        let frame = app.render().unwrap();
        last = (
            frame.color().to_vec(),
            frame.depth().iter().map(|d| d.to_bits()).collect(),
        );
    }
    last
}

/// Frame `k` of a moving scene: a white triangle strip that slides, grows and shrinks, so
/// that each frame's drawn spans move past the last frame's on both sides.
fn moving_strip(k: i32) -> Vec<[(i32, i32); 3]> {
    let (x0, y0) = (600 + 1700 * k, 300 + 500 * k);
    let (w, h) = (
        5000 + 2300 * (k % 3) * (1 - 2 * (k % 2)),
        3000 + 900 * (k % 4),
    );
    vec![
        [(x0, y0), (x0 + w, y0 + 40), (x0 + 30, y0 + h)],
        [
            (x0 + w, y0 + 40),
            (x0 + w - 70, y0 + h + 15),
            (x0 + 30, y0 + h),
        ],
    ]
}

/// Rasterization's multisampled resolve writes only this frame's drawn spans and clears
/// what the last frame drew outside them: every frame of a moving scene, and its
/// visibility buffer, equal those of a fresh app that draws the scene once.
#[test]
fn msaa_frames_after_motion_equal_fresh_frames() {
    use limner::engine::pipeline::{NO_TRIANGLE, VisibilityBuffer};
    let shown = |app: &App| {
        let vis = app.world().resource::<VisibilityBuffer>();
        (vis.triangle.clone(), vis.spans.clone())
    };
    let bits = |d: &[f32]| d.iter().map(|d| d.to_bits()).collect::<Vec<_>>();
    let mut moving = msaa_app();
    camera(&mut moving);
    let mut last: Option<Entity> = None;
    for k in 0..6 {
        if let Some(e) = last {
            moving.world_mut().despawn(e);
        }
        let z = -1.0 - k as f32 * 0.1;
        last = Some(spawn_triangles(&mut moving, &moving_strip(k), Vec4::ONE, z));
        let frame = moving.render().unwrap();
        let mut fresh = msaa_app();
        camera(&mut fresh);
        spawn_triangles(&mut fresh, &moving_strip(k), Vec4::ONE, z);
        let expected = fresh.render().unwrap();
        assert_eq!(frame.color(), expected.color(), "frame {k}: color");
        assert_eq!(
            bits(frame.depth()),
            bits(expected.depth()),
            "frame {k}: depth"
        );
        let (ids, spans) = shown(&moving);
        assert_eq!(
            (&ids, &spans),
            (&shown(&fresh).0, &shown(&fresh).1),
            "frame {k}: ids"
        );
        // The strip did draw.
        assert!(
            ids.iter().any(|&i| i != NO_TRIANGLE),
            "frame {k} drew nothing"
        );
    }
}

#[test]
fn msaa_frames_are_identical_for_one_and_two_threads() {
    let aa = Antialiasing::msaa(4).unwrap();
    for shadows in [false, true] {
        let one = render_with(1, aa, shadows);
        let two = render_with(2, aa, shadows);
        assert!(
            one == two,
            "shadows {shadows}: frames differ between thread counts"
        );
        // And multisampling changed the picture (edges), not everything.
        let plain = render_with(2, Antialiasing::NONE, shadows);
        let differ = one
            .0
            .chunks(4)
            .zip(plain.0.chunks(4))
            .filter(|(a, b)| a != b)
            .count();
        assert!(
            differ > 100 && differ < 240 * 160 / 4,
            "shadows {shadows}: {differ} pixels differ"
        );
    }
    let ssaa = Antialiasing::ssaa(2).unwrap();
    assert!(render_with(1, ssaa, false) == render_with(2, ssaa, false));
}

#[test]
fn ssaa_is_the_larger_render_box_filtered_in_linear_color() {
    let n = 3;
    let mut big = limner::cpu_app(80 * n, 60 * n).unwrap();
    shaded_scene(&mut big);
    let big_depth = big.render().unwrap().depth().to_vec();
    // The final linear color: the blended layer laid over Shading's opaque color.
    let blended = big.world().resource::<BlendLayer>().layer.clone();
    let opaque = big.world().resource::<ColorBuffer>().color.clone();
    assert_eq!(
        blended.len(),
        opaque.len(),
        "the scene blends its glass quad"
    );
    let linear: Vec<Vec4> = blended
        .iter()
        .zip(&opaque)
        .map(|(&layer, &behind)| BlendLayer::over(layer, behind))
        .collect();
    let mut small = limner::cpu_app(80, 60).unwrap();
    small.set_antialiasing(Antialiasing::ssaa(n).unwrap());
    shaded_scene(&mut small);
    let frame = small.render().unwrap();
    let n = n as usize;
    let mut worst = 0u8;
    for y in 0..60 {
        for x in 0..80 {
            let (mut sum, mut nearest) = (Vec4::ZERO, 1.0f32);
            for sy in 0..n {
                for sx in 0..n {
                    let i = (y * n + sy) * 80 * n + x * n + sx;
                    sum += linear[i];
                    nearest = nearest.min(big_depth[i]);
                }
            }
            let mean = sum / (n * n) as f32;
            let i = y * 80 + x;
            for c in 0..3 {
                let want = common::srgb_encode(mean[c]);
                worst = worst.max(frame.color()[i * 4 + c].abs_diff(want));
            }
            assert_eq!(frame.depth()[i], nearest, "depth at ({x}, {y})");
        }
    }
    // The test's encode rounds the exact function; Output's table may differ by one at a
    // rounding boundary.
    assert!(worst <= 1, "a channel differs by {worst}");
}

#[test]
fn antialiasing_settings_are_checked() {
    assert!(Antialiasing::msaa(2).is_err());
    assert!(Antialiasing::ssaa(5).is_err());
    assert!(Antialiasing::new(4, 4).is_ok());
}

#[cfg(feature = "gpu")]
mod gpu {
    use super::*;
    use common::gpu::{assert_close, dump};
    use limner::testing::Comparison;

    /// Renders on both backends with `aa`.
    fn both(
        width: u32,
        height: u32,
        aa: Antialiasing,
        build: impl Fn(&mut App),
    ) -> Option<(Frame, Frame)> {
        common::gpu::both(width, height, |app| {
            app.set_antialiasing(aa);
            build(app);
        })
    }

    #[test]
    fn msaa_unlit_triangles_are_identical_on_both_backends() {
        // Overlapping triangles of colors whose channels are 0 or c, where c is an exact
        // sRGB byte (189) whose means with weights k/4 are far from rounding boundaries
        // (1.0 would put k = 2 at 187.5, where the device's resolve may round either way).
        let c = common::srgb_decode(189);
        let colors = [
            Vec4::new(c, 0.0, 0.0, 1.0),
            Vec4::new(0.0, c, 0.0, 1.0),
            Vec4::new(0.0, 0.0, c, 1.0),
            Vec4::new(c, c, 0.0, 1.0),
            Vec4::new(0.0, c, c, 1.0),
            Vec4::new(c, c, c, 1.0),
        ];
        let build = |app: &mut App| {
            camera(app);
            let mut rng = limner::testing::Rng::seeded(0xD1B5_4A32_D192_ED03);
            for k in 0..80 {
                let size = [3, 12, 40][k % 3];
                let (cx, cy) = (rng.subpixel(4, W as i32 - 4), rng.subpixel(4, H as i32 - 4));
                // Inside the screen: a GPU may clip triangles at the viewport, which moves
                // their vertices off the sub-pixel grid.
                let t = [(); 3].map(|_| {
                    (
                        (cx + rng.subpixel(-size, size) / 2).clamp(0, W as i32 * 256),
                        (cy + rng.subpixel(-size, size) / 2).clamp(0, H as i32 * 256),
                    )
                });
                spawn_triangles(app, &[t], colors[k % colors.len()], -1.0 - k as f32);
            }
        };
        let Some((cpu, gpu)) = both(W, H, Antialiasing::msaa(4).unwrap(), build) else {
            return;
        };
        let mismatched = Comparison::measure((&gpu).into(), (&cpu).into())
            .unwrap()
            .pixels_over(0);
        if mismatched != 0 {
            let where_ = dump("msaa_unlit_triangles", &cpu, &gpu);
            panic!("{mismatched} pixels differ between the backends; {where_}");
        }
        let partial = cpu
            .color()
            .chunks(4)
            .filter(|p| p[..3].iter().any(|&b| b != 0 && b != 189))
            .count();
        assert!(partial > 100, "{partial} partly covered pixels");
        // The frames' depth is each pixel's nearest sample on both.
        let covered = |f: &Frame| f.depth().iter().map(|&d| d < 1.0).collect::<Vec<_>>();
        assert_eq!(covered(&cpu), covered(&gpu));
        for (c, g) in cpu.depth().iter().zip(gpu.depth()) {
            assert!((c - g).abs() < 1e-5, "depth {c} vs {g}");
        }
    }

    /// The share of pixels over 2/255 apart.
    fn over_2(cpu: &Frame, gpu: &Frame) -> f64 {
        let c = Comparison::measure(gpu.into(), cpu.into()).unwrap();
        c.pixels_over(2) as f64 / (cpu.width() * cpu.height()) as f64
    }

    fn opaque(app: &mut App) {
        scene(app, false);
    }

    #[test]
    fn msaa_shaded_scene_agrees() {
        let aa = Antialiasing::msaa(4).unwrap();
        let Some((cpu, gpu)) = both(240, 160, aa, opaque) else {
            return;
        };
        assert_close("msaa_shaded", &cpu, &gpu);
        // The blended quad over Phong spheres differs between the backends without
        // anti-aliasing already (≈ 2 % of this frame's pixels, under the quad); multisampling
        // adds its edges' approximation (composed over the resolved color).
        let Some((cpu, gpu)) = both(240, 160, Antialiasing::NONE, shaded_scene) else {
            return;
        };
        let base = over_2(&cpu, &gpu);
        let Some((cpu, gpu)) = both(240, 160, aa, shaded_scene) else {
            return;
        };
        let msaa = over_2(&cpu, &gpu);
        assert!(
            msaa <= base + 0.005,
            "{msaa} of pixels over 2/255 with MSAA, {base} without"
        );
    }

    #[test]
    fn ssaa_agrees() {
        for n in [2, 3] {
            let Some((cpu, gpu)) = both(120, 80, Antialiasing::ssaa(n).unwrap(), opaque) else {
                return;
            };
            // As the alpha-mask cross-check: pixels on the masked quad's cut (alpha 0.5)
            // round either way on the two backends, N² times per frame pixel here.
            let tolerance = limner::testing::Tolerance::pixels_over(2, 0.005);
            common::gpu::assert_within(&format!("ssaa_{n}"), &cpu, &gpu, &tolerance);
        }
        let Some((cpu, gpu)) = both(120, 80, Antialiasing::new(4, 2).unwrap(), opaque) else {
            return;
        };
        let tolerance = limner::testing::Tolerance::pixels_over(2, 0.005);
        common::gpu::assert_within("msaa_and_ssaa", &cpu, &gpu, &tolerance);
    }

    #[test]
    fn antialiasing_with_tone_mapping_agrees() {
        // On the GPU, tone mapping draws into a linear HDR target: the multisampled and
        // supersampled attachments must be made in that format and resolve into it.
        let tone = |app: &mut App| {
            opaque(app);
            let mapping = ToneMapping::new(ToneMapper::Reinhard, 1.0).unwrap();
            app.world_mut().insert_resource(mapping);
        };
        for aa in [
            Antialiasing::msaa(4).unwrap(),
            Antialiasing::ssaa(2).unwrap(),
        ] {
            let Some((cpu, gpu)) = both(120, 80, aa, tone) else {
                return;
            };
            let tolerance = limner::testing::Tolerance::pixels_over(2, 0.005);
            common::gpu::assert_within("aa_tone_mapped", &cpu, &gpu, &tolerance);
            // Tone mapped (Reinhard never reaches 255) and anti-aliased (edge pixels).
            let bright = cpu.color().chunks(4).any(|p| p[..3].contains(&255));
            assert!(!bright, "a channel at 255 under Reinhard");
        }
    }
}
