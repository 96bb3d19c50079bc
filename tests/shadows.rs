//! Shadow maps against analytic answers. A box (convex) on a ground plane casts the shadow
//! that projecting its eight corners onto the plane gives (their convex hull): along the
//! light direction for a directional light, from the light's position for spot and point
//! lights. The scenes are seen straight from above by an orthographic camera, so every
//! ground pixel's center is a known ground point; the rendered mask must equal the
//! analytic one everywhere except at pixels the shadow's boundary passes near.
//! The same scenes are rendered on the GPU backend where one exists (CPU vs GPU).

mod common;

use limner::prelude::*;

const SIZE: u32 = 200;
/// World units the camera shows across (and down) the frame.
const VIEW: f32 = 8.0;
const GROUND: Vec4 = Vec4::new(0.8, 0.8, 0.8, 1.0);
const BOX: Vec4 = Vec4::new(0.9, 0.1, 0.1, 1.0);

/// A light of the scenes: what it is and where.
#[derive(Clone, Copy, Debug)]
enum Source {
    /// Travelling along this direction.
    Directional(Vec3),
    /// At this position, pointing straight down.
    Spot(Vec3),
    /// At this position.
    Point(Vec3),
}

fn settings(pcf_radius: u32) -> ShadowSettings {
    ShadowSettings {
        pcf_radius,
        ..ShadowSettings::with_map_size(2048)
    }
}

/// Ground plane (12 × 12 at y = 0), a cube of side `side` centred at `center`, the light,
/// no ambient light, and the top-down orthographic camera.
fn scene(app: &mut App, source: Source, center: Vec3, side: f32, shadows: ShadowSettings) {
    scene_with_box(app, source, center, Vec3::splat(side / 2.0), shadows);
}

/// [`scene`] with a box of half-extents `half`.
fn scene_with_box(
    app: &mut App,
    source: Source,
    center: Vec3,
    half: Vec3,
    shadows: ShadowSettings,
) {
    app.world_mut().insert_resource(AmbientLight {
        color: Vec3::ONE,
        intensity: 0.0,
    });
    let plane = app.add_mesh(shapes::plane(12.0, 12.0).unwrap());
    let cube = app.add_mesh(shapes::cube(1.0).unwrap());
    let matte = |c: Vec4| Material {
        specular: 0.0,
        ambient: 1.0,
        ..Material::from_color(c)
    };
    let ground = app.add_material(matte(GROUND));
    let red = app.add_material(matte(BOX));
    app.spawn((Mesh3d(plane), MeshMaterial(ground), Transform::IDENTITY));
    app.spawn((
        Mesh3d(cube),
        MeshMaterial(red),
        Transform::from_translation(center).with_scale(half * 2.0),
    ));
    let light = match source {
        Source::Directional(d) => (
            Light::directional(1.0).with_shadows(shadows),
            Transform::IDENTITY.looking_to(d, perpendicular(d)),
        ),
        Source::Spot(p) => (
            Light::spot(30.0, 40.0, 0.9, 1.1).with_shadows(shadows),
            Transform::from_translation(p).looking_to(Vec3::NEG_Y, Vec3::Z),
        ),
        Source::Point(p) => (
            Light::point(30.0, 40.0).with_shadows(shadows),
            Transform::from_translation(p),
        ),
    };
    app.spawn(light);
    common::top_down_ortho(app, VIEW);
}

fn perpendicular(d: Vec3) -> Vec3 {
    if d.cross(Vec3::Y).length_squared() > 1e-6 {
        Vec3::Y
    } else {
        Vec3::Z
    }
}

/// The ground point under pixel `(x, y)`'s center (screen right is +X, screen down +Z).
fn ground_point(x: u32, y: u32) -> Vec2 {
    let s = VIEW / SIZE as f32;
    Vec2::new(
        (x as f32 + 0.5) * s - VIEW / 2.0,
        (y as f32 + 0.5) * s - VIEW / 2.0,
    )
}

/// The cube's corners projected onto y = 0 by the light, as (x, z).
fn shadow_corners(source: Source, center: Vec3, side: f32) -> Vec<Vec2> {
    box_shadow(source, center, Vec3::splat(side / 2.0))
}

/// The corners of a box of half-extents `h` projected onto y = 0 by the light, as (x, z).
fn box_shadow(source: Source, center: Vec3, h: Vec3) -> Vec<Vec2> {
    let mut out = Vec::new();
    for i in 0..8 {
        let corner = center
            + Vec3::new(
                if i & 1 == 0 { -h.x } else { h.x },
                if i & 2 == 0 { -h.y } else { h.y },
                if i & 4 == 0 { -h.z } else { h.z },
            );
        let on_ground = match source {
            Source::Directional(d) => corner - d * (corner.y / d.y),
            Source::Spot(l) | Source::Point(l) => l + (corner - l) * (l.y / (l.y - corner.y)),
        };
        out.push(Vec2::new(on_ground.x, on_ground.z));
    }
    convex_hull(out)
}

/// Andrew's monotone chain: the hull counter-clockwise in (x, z).
fn convex_hull(mut points: Vec<Vec2>) -> Vec<Vec2> {
    points.sort_by(|a, b| a.x.total_cmp(&b.x).then(a.y.total_cmp(&b.y)));
    let cross = |o: Vec2, a: Vec2, b: Vec2| (a - o).perp_dot(b - o);
    let mut hull: Vec<Vec2> = Vec::new();
    for pass in 0..2 {
        let start = hull.len();
        let iter: Box<dyn Iterator<Item = &Vec2>> = if pass == 0 {
            Box::new(points.iter())
        } else {
            Box::new(points.iter().rev())
        };
        for &p in iter {
            while hull.len() >= start + 2
                && cross(hull[hull.len() - 2], hull[hull.len() - 1], p) <= 0.0
            {
                hull.pop();
            }
            hull.push(p);
        }
        hull.pop();
    }
    hull
}

fn inside(hull: &[Vec2], p: Vec2) -> bool {
    (0..hull.len()).all(|i| (hull[(i + 1) % hull.len()] - hull[i]).perp_dot(p - hull[i]) >= 0.0)
}

fn distance_to_boundary(hull: &[Vec2], p: Vec2) -> f32 {
    (0..hull.len())
        .map(|i| {
            let (a, b) = (hull[i], hull[(i + 1) % hull.len()]);
            let t = ((p - a).dot(b - a) / (b - a).length_squared()).clamp(0.0, 1.0);
            p.distance(a + (b - a) * t)
        })
        .fold(f32::INFINITY, f32::min)
}

/// How a ground pixel rendered: `None` for box pixels (red), else whether it is shadowed.
/// With no ambient light a shadowed ground pixel is black and a lit one bright.
fn shadowed(frame: &Frame, x: u32, y: u32) -> Option<bool> {
    let [r, g, _, _] = frame.pixel(x, y).unwrap();
    if r > g.saturating_add(40) {
        return None;
    }
    Some(g < 10)
}

/// Compares the rendered shadow mask with the analytic one: mismatches are allowed only
/// within `band` world units of the hull's boundary. Returns the shadowed pixel count.
fn assert_mask(frame: &Frame, hull: &[Vec2], band: f32, what: &str) -> usize {
    let mut shadowed_pixels = 0;
    let mut bad = Vec::new();
    for y in 0..SIZE {
        for x in 0..SIZE {
            let Some(dark) = shadowed(frame, x, y) else {
                continue;
            };
            shadowed_pixels += usize::from(dark);
            let p = ground_point(x, y);
            if dark != inside(hull, p) && distance_to_boundary(hull, p) > band {
                bad.push((x, y, dark));
            }
        }
    }
    assert!(
        bad.is_empty(),
        "{what}: {} pixels disagree with the analytic shadow away from its boundary, e.g. {:?}",
        bad.len(),
        &bad[..bad.len().min(8)]
    );
    shadowed_pixels
}

/// One pixel's diagonal plus a margin for PCF and bias, in world units.
const BAND: f32 = 1.5 * VIEW / SIZE as f32;

fn render(source: Source, center: Vec3, side: f32, shadows: ShadowSettings) -> Frame {
    let mut app = limner::cpu_app(SIZE, SIZE).unwrap();
    scene(&mut app, source, center, side, shadows);
    app.render().unwrap().clone()
}

/// Renders a cube's shadow from `source` with a hard (1-tap) lookup and compares it with
/// the analytic one.
fn assert_box_shadow(source: Source, center: Vec3, side: f32) {
    let frame = render(source, center, side, settings(0));
    let hull = shadow_corners(source, center, side);
    let n = assert_mask(&frame, &hull, BAND, &format!("{source:?}"));
    assert!(n > 500, "{source:?}: a shadow is drawn ({n} pixels)");
}

#[test]
fn directional_shadow_of_a_box_matches_its_projection() {
    let d = Vec3::new(1.0, -2.0, 0.5).normalize();
    assert_box_shadow(Source::Directional(d), Vec3::new(-0.5, 1.5, -0.3), 1.0);
}

#[test]
fn spot_shadow_of_a_box_matches_its_projection() {
    let light = Vec3::new(0.3, 4.0, 0.2);
    assert_box_shadow(Source::Spot(light), Vec3::new(0.0, 1.0, 0.0), 1.0);
}

#[test]
fn point_light_cube_shadow_is_continuous_across_faces() {
    // The light is 2 above the ground: ground points beyond |x| = 2 or |z| = 2 fall in the
    // side faces, the rest in the −Y face. The box's shadow straddles x = 2, and the lit
    // ground around it spans five faces: any seam would show as a mismatch.
    let light = Vec3::new(0.0, 2.0, 0.0);
    let (center, side) = (Vec3::new(1.6, 0.6, 0.2), 0.6);
    let frame = render(Source::Point(light), center, side, settings(1));
    let hull = shadow_corners(Source::Point(light), center, side);
    assert!(
        hull.iter().any(|p| p.x < 2.0) && hull.iter().any(|p| p.x > 2.0),
        "the test shadow crosses the face boundary: {hull:?}"
    );
    let n = assert_mask(
        &frame,
        &hull,
        BAND + 1.5 * 2.0 * 2.0 / 2048.0 * 2.0,
        "point",
    );
    assert!(n > 200, "a shadow is drawn ({n} pixels)");
}

#[test]
fn bias_removes_acne_on_an_unoccluded_plane() {
    // A light at 12° above the horizon grazes the ground; the box is far outside the view,
    // so no ground pixel is occluded. Every ground pixel must be lit with the default bias.
    let d = Vec3::new(1.0, -0.21, 0.3).normalize();
    let (center, side) = (Vec3::new(-30.0, 0.5, 0.0), 1.0);
    let count_dark = |shadows: ShadowSettings| {
        let frame = render(Source::Directional(d), center, side, shadows);
        (0..SIZE * SIZE)
            .filter(|i| shadowed(&frame, i % SIZE, i / SIZE) == Some(true))
            .count()
    };
    assert_eq!(count_dark(settings(1)), 0, "acne at the default bias");
    // Without any bias the plane shadows itself: the test can see acne.
    let unbiased = ShadowSettings {
        depth_bias: 0.0,
        normal_bias: 0.0,
        pcf_radius: 0,
        ..settings(0)
    };
    assert!(count_dark(unbiased) > 100, "no acne even without bias");
}

#[test]
fn peter_panning_stays_under_two_pixels() {
    // A thin wall (0.04 thick) standing on the ground under a low light: the light crosses
    // little of it, so a bias that pushed receivers too far towards the light would leave a
    // lit gap between the wall's foot and its shadow. The gap must stay under the stated
    // distance, 2 pixels (0.08 units): the mask matches the analytic one up to that band.
    let d = Vec3::new(1.0, -0.5, 0.0).normalize();
    let (center, half) = (Vec3::new(-1.0, 0.5, 0.0), Vec3::new(0.02, 0.5, 1.0));
    let mut app = limner::cpu_app(SIZE, SIZE).unwrap();
    scene_with_box(&mut app, Source::Directional(d), center, half, settings(1));
    let frame = app.render().unwrap().clone();
    let hull = box_shadow(Source::Directional(d), center, half);
    assert_mask(&frame, &hull, 2.0 * VIEW / SIZE as f32, "peter-panning");
    // Along the row through the wall's middle, the ground pixels right after its foot are
    // shadowed.
    let y = SIZE / 2;
    let first_ground = (0..SIZE)
        .filter(|&x| ground_point(x, y).x > center.x + half.x)
        .find(|&x| shadowed(&frame, x, y).is_some())
        .unwrap();
    let next = (first_ground + 2..first_ground + 6).map(|x| shadowed(&frame, x, y) == Some(true));
    assert!(
        next.into_iter().all(|d| d),
        "a lit gap under the wall at row {y}"
    );
}

#[test]
fn shadowed_frames_are_identical_for_one_and_two_threads() {
    // A point light's cube (a 5 × 5 kernel) over the box.
    let point_scene = |app: &mut App| {
        scene(
            app,
            Source::Point(Vec3::new(0.5, 2.5, 0.0)),
            Vec3::new(1.0, 0.6, 0.5),
            0.8,
            settings(2),
        )
    };
    let render_with = |threads: usize| {
        let mut app = limner::cpu_app(SIZE, SIZE).unwrap();
        app.set_threads(threads).unwrap();
        point_scene(&mut app);
        let directional = ShadowSettings {
            cascades: 3,
            ..settings(1)
        };
        app.spawn((
            Light::directional(0.5).with_shadows(directional),
            Transform::IDENTITY.looking_to(Vec3::new(-1.0, -2.0, 0.4), Vec3::Y),
        ));
        app.render().unwrap().clone()
    };
    let (one, two) = (render_with(1), render_with(2));
    assert!(
        one.color() == two.color(),
        "color differs between 1 and 2 threads"
    );
    let (stats_frame, maps) = {
        let mut app = limner::cpu_app(SIZE, SIZE).unwrap();
        point_scene(&mut app);
        app.render().unwrap();
        let maps = &app
            .world()
            .resource::<limner::engine::pipeline::ShadowMaps>()
            .maps;
        (app.stats(), maps.clone())
    };
    assert_eq!(
        stats_frame.shadow_views, 6,
        "a point light renders six faces"
    );
    assert!(stats_frame.shadow_triangles > 0 && stats_frame.shadow_fragments > 0);
    // The box and the ground sit below the light: the −Y face sees both, the +Y face
    // nothing; each map counts its own triangles and texels.
    assert_eq!(maps.len(), 6);
    assert!(maps[3].triangles > 0 && maps[3].fragments > 0, "−Y face");
    assert_eq!(maps[2].fragments, 0, "+Y face");
    let sum: u64 = maps.iter().map(|m| m.fragments).sum();
    assert_eq!(sum, stats_frame.shadow_fragments);
}

#[test]
fn bad_shadow_settings_are_typed_errors() {
    for bad in [
        ShadowSettings::with_map_size(8),
        ShadowSettings {
            depth_bias: f32::NAN,
            ..Default::default()
        },
        ShadowSettings {
            pcf_radius: 9,
            ..Default::default()
        },
        ShadowSettings {
            cascades: 0,
            ..Default::default()
        },
    ] {
        let light = Light::directional(1.0).with_shadows(bad);
        assert!(
            matches!(light.validate(), Err(LimnerError::InvalidParameter { .. })),
            "{bad:?}"
        );
        let mut app = limner::cpu_app(32, 32).unwrap();
        app.spawn((light, Transform::IDENTITY));
        common::top_down_ortho(&mut app, 4.0);
        assert!(app.render().is_err(), "{bad:?} renders");
    }
}

/// A shadow scene of [`scene_with_box`]: name, light, box center and half-extents, settings.
type BoxScene = (&'static str, Source, Vec3, Vec3, ShadowSettings);

/// The shadow scenes above that the GPU renders too: a directional light, a spot light,
/// a point light (six faces), a thin wall lit from the side, three cascades.
fn box_scenes() -> [BoxScene; 5] {
    let d = Vec3::new(1.0, -2.0, 0.5).normalize();
    [
        (
            "directional",
            Source::Directional(d),
            Vec3::new(-0.5, 1.5, -0.3),
            Vec3::splat(0.5),
            settings(0),
        ),
        (
            "spot",
            Source::Spot(Vec3::new(0.3, 4.0, 0.2)),
            Vec3::new(0.0, 1.0, 0.0),
            Vec3::splat(0.5),
            settings(1),
        ),
        (
            "point",
            Source::Point(Vec3::new(0.0, 2.0, 0.0)),
            Vec3::new(1.6, 0.6, 0.2),
            Vec3::splat(0.3),
            settings(1),
        ),
        (
            "wall",
            Source::Directional(Vec3::new(1.0, -0.5, 0.0).normalize()),
            Vec3::new(-1.0, 0.5, 0.0),
            Vec3::new(0.02, 0.5, 1.0),
            settings(2),
        ),
        (
            "cascades",
            Source::Directional(d),
            Vec3::new(-0.5, 1.5, -0.3),
            Vec3::splat(0.5),
            ShadowSettings {
                cascades: 3,
                ..settings(1)
            },
        ),
    ]
}

/// Every shadow scene above on both backends, within the cross-check tolerance.
#[cfg(feature = "gpu")]
#[test]
fn cpu_and_gpu_agree_on_every_shadow_scene() {
    let scenes = box_scenes();
    if let Some((cpu, gpu)) = common::gpu::both(240, 160, cascade_scene) {
        common::gpu::assert_close("shadow_cascades_perspective", &cpu, &gpu);
    }
    // The GPU counts its shadow views and the casters' triangles drawn into them.
    if let Some(mut gpu) = common::gpu::gpu_app(240, 160) {
        cascade_scene(&mut gpu);
        gpu.render().unwrap();
        let stats = gpu.stats();
        assert_eq!(stats.shadow_views, 3, "three cascades");
        assert!(stats.shadow_triangles > 0, "{stats:?}");
    }
    for (name, source, center, half, shadows) in scenes {
        let Some((cpu, gpu)) = common::gpu::both(SIZE, SIZE, |app| {
            scene_with_box(app, source, center, half, shadows)
        }) else {
            return;
        };
        common::gpu::assert_close(&format!("shadow_{name}"), &cpu, &gpu);
    }
}

/// The GPU backend counts each shadow view's written texels (depth test passed) with an
/// occlusion query; the CPU rasterizer counts the same texels for the same draws in the
/// same order (casters in entity order, each mesh's triangles in index order: the order a
/// depth test sees them on both), with the same fixed-point rules (8 sub-texel bits,
/// top-left rule, texel centers). They may differ only where the GPU's own floating-point
/// transform and snapping moves an edge by a sub-texel step across a texel center, or
/// where two depths are within rounding of each other (the box's front and back faces
/// meet along its silhouette, in a strip far thinner than that step): texels within 1/256
/// texel of an edge. An edge `L` texels long has at most `2L/256 + 1` of them, `L` is at
/// most the map's diagonal (`√2 · size`), and the plane and the box have 23 edges (5 and
/// 18, face diagonals included): the bound is `23 · (3 · size / 256 + 1)`, 575 texels for
/// a 2048² map. Measured on lavapipe: equal in 10 of the 12 views, 1 and 19 texels apart in
/// the others. Counting tested fragments instead, which the CPU also reports, would be
/// off by 18 800 texels or more in every view where the box covers the plane.
#[cfg(feature = "gpu")]
#[test]
fn cpu_and_gpu_count_the_same_shadow_texels() {
    let shadow_views = |app: &App| {
        let profile = app.profile();
        let frame = profile.frames().last().expect("a frame").clone();
        let [view] = frame.views.as_slice() else {
            panic!("one camera view: {:?}", frame.views.len());
        };
        (view.shadow_views.clone(), view.counters)
    };
    for (name, source, center, half, shadows) in box_scenes() {
        let Some(mut gpu) = common::gpu::gpu_app(SIZE, SIZE) else {
            return;
        };
        let mut cpu = limner::cpu_app(SIZE, SIZE).unwrap();
        scene_with_box(&mut cpu, source, center, half, shadows);
        scene_with_box(&mut gpu, source, center, half, shadows);
        cpu.render().unwrap();
        gpu.render().unwrap();
        let (c, c_stats) = shadow_views(&cpu);
        let (g, g_stats) = shadow_views(&gpu);
        assert_eq!(c.len(), g.len(), "{name}: shadow views");
        assert!(!g.is_empty(), "{name}");
        let mut total = (0, 0);
        for (k, (c, g)) in c.iter().zip(&g).enumerate() {
            assert_eq!(c.size, g.size, "{name} view {k}");
            // The GPU counts no tested fragments, only written ones.
            assert_eq!(g.fragments, 0, "{name} view {k}");
            assert!(c.fragments_passed <= c.fragments, "{name} view {k}: {c:?}");
            let bound = 23 * (u64::from(c.size) * 3 / 256 + 1);
            let diff = c.fragments_passed.abs_diff(g.fragments_passed);
            assert!(
                diff <= bound,
                "{name} view {k}: CPU {} and GPU {} texels written differ by {diff} > {bound}",
                c.fragments_passed,
                g.fragments_passed
            );
            // Every view that rasterizes a caster draws it on the GPU (which counts the
            // triangles it draws, before the device clips them: a cube face's view may
            // draw a plane that lies outside it).
            assert!(c.triangles == 0 || g.triangles > 0, "{name} view {k}");
            assert_eq!(
                c.fragments_passed > 0,
                g.fragments_passed > 0,
                "{name} view {k}"
            );
            total = (total.0 + c.fragments_passed, total.1 + g.fragments_passed);
        }
        assert!(total.1 > 0, "{name}: the GPU wrote no texel");
        assert_eq!(c_stats.shadow_fragments_passed, total.0, "{name}");
        assert_eq!(g_stats.shadow_fragments_passed, total.1, "{name}");
        assert_eq!(g_stats.shadow_fragments, 0, "{name}");
    }
}

/// The book's planar projected shadow (9.5.2): the shadow entity's mesh is every caster
/// vertex moved along the ray from the light onto the plane, for a point light and a
/// directional one, and it covers the pixels the analytic projection says.
#[test]
fn planar_shadow_is_the_book_projection_of_the_vertices() {
    use limner::systems::planar_shadows::spawn_planar_shadow;
    let (center, side) = (Vec3::new(-0.5, 1.5, -0.3), 1.0);
    let d = Vec3::new(1.0, -2.0, 0.5).normalize();
    let point = Vec3::new(0.3, 4.0, 0.2);
    for source in [Source::Point(point), Source::Directional(d)] {
        let mut app = limner::cpu_app(SIZE, SIZE).unwrap();
        app.world_mut().insert_resource(AmbientLight {
            color: Vec3::ONE,
            intensity: 1.0,
        });
        let plane = app.add_mesh(shapes::plane(12.0, 12.0).unwrap());
        let ground = app.add_material(Material::unlit(GROUND));
        app.spawn((Mesh3d(plane), MeshMaterial(ground), Transform::IDENTITY));
        let cube = app.add_mesh(shapes::cube(side).unwrap());
        let red = app.add_material(Material::unlit(BOX));
        let caster = app.spawn((
            Mesh3d(cube),
            MeshMaterial(red),
            Transform::from_translation(center),
        ));
        let light = match source {
            Source::Directional(d) => app.spawn((
                Light::directional(1.0),
                Transform::IDENTITY.looking_to(d, perpendicular(d)),
            )),
            _ => app.spawn((Light::point(1.0, 50.0), Transform::from_translation(point))),
        };
        let black = Vec4::new(0.0, 0.0, 0.0, 1.0);
        let shadow = spawn_planar_shadow(&mut app, caster, light, Vec4::Y * 4.0, black).unwrap();
        common::top_down_ortho(&mut app, VIEW);
        let frame = app.render().unwrap().clone();

        let handle = app.world().get::<Mesh3d>(shadow).unwrap().0;
        let meshes = app.world().resource::<Assets<Mesh>>();
        let flat = meshes.get(handle).unwrap();
        let cube_positions = shapes::cube(side).unwrap().positions().to_vec();
        assert_eq!(flat.positions().len(), cube_positions.len());
        for (got, local) in flat.positions().iter().zip(&cube_positions) {
            let p = center + *local;
            let on_ground = match source {
                Source::Directional(d) => p - d * (p.y / d.y),
                _ => point + (p - point) * (point.y / (point.y - p.y)),
            };
            let lifted = on_ground + Vec3::Y * 1e-3;
            assert!(
                got.distance(lifted) < 1e-4,
                "{source:?}: vertex {p} → {got}, the book's projection gives {lifted}"
            );
        }
        // Unlit ground is bright, the shadow black.
        let hull = shadow_corners(source, center, side);
        let dark = assert_mask(&frame, &hull, BAND, "planar");
        assert!(dark > 500, "{source:?}: a shadow is drawn ({dark} pixels)");
    }
}

/// Cascades under a perspective camera: boxes near and far on a large ground, three
/// cascades. Every ground pixel's point is the camera ray's hit on y = 0 (computed here
/// from the camera's matrices); it must be shadowed exactly when it lies in some box's
/// analytic shadow, except within a pixel's footprint (and a cascade texel) of a boundary.
/// The cascade scene ([`cascade_scene`]): a large ground, boxes near and far, a low
/// directional light with three cascades, a perspective camera.
const CASCADE_LIGHT: Vec3 = Vec3::new(0.8, -0.5, 0.35);
const CASCADE_BOXES: [Vec3; 4] = [
    Vec3::new(-1.5, 2.2, 8.0),
    Vec3::new(2.0, 1.0, 0.0),
    Vec3::new(-3.0, 2.5, -12.0),
    Vec3::new(4.0, 1.0, -30.0),
];
const CASCADE_EYE: Vec3 = Vec3::new(0.0, 6.0, 14.0);
const CASCADE_TARGET: Vec3 = Vec3::new(0.0, 0.0, -10.0);
const CASCADE_FOV_DEGREES: f32 = 50.0;

/// Builds the cascade scene.
fn cascade_scene(app: &mut App) {
    let d = CASCADE_LIGHT.normalize();
    let boxes = CASCADE_BOXES;
    let (fov, eye, target) = (
        CASCADE_FOV_DEGREES.to_radians(),
        CASCADE_EYE,
        CASCADE_TARGET,
    );
    app.world_mut().insert_resource(AmbientLight {
        color: Vec3::ONE,
        intensity: 0.0,
    });
    let matte = |c: Vec4| Material {
        specular: 0.0,
        ..Material::from_color(c)
    };
    let plane = app.add_mesh(shapes::plane(120.0, 120.0).unwrap());
    let ground = app.add_material(matte(GROUND));
    app.spawn((Mesh3d(plane), MeshMaterial(ground), Transform::IDENTITY));
    let cube = app.add_mesh(shapes::cube(2.0).unwrap());
    let red = app.add_material(matte(BOX));
    for center in boxes {
        app.spawn((
            Mesh3d(cube),
            MeshMaterial(red),
            Transform::from_translation(center),
        ));
    }
    let shadows = ShadowSettings {
        cascades: 3,
        max_distance: 60.0,
        ..settings(0)
    };
    app.spawn((
        Light::directional(1.0).with_shadows(shadows),
        Transform::IDENTITY.looking_to(d, Vec3::Y),
    ));
    app.spawn((
        Camera::perspective(fov, 0.1, 100.0).unwrap(),
        Transform::from_translation(eye).looking_at(target, Vec3::Y),
    ));
}

#[test]
fn cascaded_shadows_match_the_analytic_shadows_near_and_far() {
    let (width, height) = (240u32, 160u32);
    let d = CASCADE_LIGHT.normalize();
    let boxes = CASCADE_BOXES;
    let (fov, eye, target) = (
        CASCADE_FOV_DEGREES.to_radians(),
        CASCADE_EYE,
        CASCADE_TARGET,
    );
    let mut app = limner::cpu_app(width, height).unwrap();
    cascade_scene(&mut app);
    let frame = app.render().unwrap().clone();
    let views = app
        .world()
        .resource::<limner::engine::pipeline::ShadowViews>();
    assert_eq!(views.views.len(), 3, "three cascades");

    let view = glam::camera::rh::view::look_at_mat4(eye, target, Vec3::Y);
    let proj =
        glam::camera::rh::proj::directx::perspective(fov, width as f32 / height as f32, 0.1, 100.0);
    let inverse = (proj * view).inverse();
    let hit = |x: f32, y: f32| -> Option<Vec3> {
        let ndc = Vec2::new(x / width as f32 * 2.0 - 1.0, 1.0 - y / height as f32 * 2.0);
        let near = inverse.project_point3(ndc.extend(0.0));
        let far = inverse.project_point3(ndc.extend(1.0));
        let dir = far - near;
        (dir.y < 0.0).then(|| near + dir * (-near.y / dir.y))
    };
    let hulls: Vec<Vec<Vec2>> = boxes
        .iter()
        .map(|&c| shadow_corners(Source::Directional(d), c, 2.0))
        .collect();
    let (mut checked, mut dark, mut bad) = (0, 0, Vec::new());
    for y in 0..height {
        for x in 0..width {
            let Some(p) = hit(x as f32 + 0.5, y as f32 + 0.5) else {
                continue;
            };
            // A box (its faces away from the light are black too) is nearer than the
            // ground: the frame's depth tells them apart.
            let ground_depth = (proj * view).project_point3(p).z;
            let [_, g, _, _] = frame.pixel(x, y).unwrap();
            if frame.depth_at(x, y).unwrap() < ground_depth - 1e-5 || p.length() > 55.0 {
                continue; // a box, or ground beyond the shadow distance
            }
            let q = Vec2::new(p.x, p.z);
            let footprint = [(1.0, 0.0), (0.0, 1.0)]
                .iter()
                .filter_map(|(dx, dy)| hit(x as f32 + 0.5 + dx, y as f32 + 0.5 + dy))
                .map(|n| n.distance(p))
                .fold(0.0f32, f32::max);
            let band = 1.5 * footprint + 0.06;
            let inside = hulls.iter().any(|h| inside(h, q));
            let near_edge = hulls.iter().any(|h| distance_to_boundary(h, q) <= band);
            let is_dark = g < 10;
            checked += 1;
            dark += usize::from(is_dark);
            if is_dark != inside && !near_edge {
                bad.push((x, y, is_dark, p));
            }
        }
    }
    assert!(
        checked > 20_000 && dark > 300,
        "{checked} ground pixels, {dark} shadowed"
    );
    assert!(
        bad.is_empty(),
        "{} ground pixels disagree with the analytic shadows, e.g. {:?}",
        bad.len(),
        &bad[..bad.len().min(6)]
    );
}
