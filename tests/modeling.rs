//! Mesh generators, animation components and the transform hierarchy.

use limner::engine::Topology;
use limner::engine::geometry::face_normal;
use limner::prelude::*;
use std::f32::consts::PI;

/// Signed volume by the divergence theorem: Σ a·(b × c) / 6 over the faces. Positive when
/// the faces are counter-clockwise seen from outside.
fn signed_volume(mesh: &Mesh) -> f32 {
    let p = mesh.positions();
    mesh.indices()
        .chunks(3)
        .map(|t| p[t[0] as usize].dot(p[t[1] as usize].cross(p[t[2] as usize])) / 6.0)
        .sum()
}

/// Every non-degenerate face's normal agrees with its vertices' normals.
fn faces_agree_with_vertex_normals(mesh: &Mesh) {
    let (p, n) = (mesh.positions(), mesh.normals());
    for t in mesh.indices().chunks(3) {
        let [a, b, c] = [t[0], t[1], t[2]].map(|i| i as usize);
        if let Some(face) = face_normal(p[a], p[b], p[c]) {
            for v in [a, b, c] {
                assert!(
                    face.dot(n[v]) > 0.0,
                    "face {t:?} normal {face} vs vertex normal {}",
                    n[v]
                );
            }
        }
    }
    assert!(n.iter().all(|v| (v.length() - 1.0).abs() < 1e-4));
}

#[test]
fn generated_shapes_are_closed_outward_and_the_right_size() {
    let cube = shapes::cube(2.0).unwrap();
    assert_eq!((cube.positions().len(), cube.triangle_count()), (24, 12));
    assert!((signed_volume(&cube) - 8.0).abs() < 1e-4);

    // The benchmark's tessellation: seg sectors, seg/2 + 1 stacks gives seg² triangles.
    let sphere = shapes::uv_sphere(1.5, 32, 17).unwrap();
    assert_eq!(sphere.triangle_count(), 32 * 32);
    assert_eq!(sphere.positions().len(), 18 * 33);
    let v = signed_volume(&sphere);
    assert!(
        v > 0.97 * 4.0 / 3.0 * PI * 1.5f32.powi(3) && v < 4.0 / 3.0 * PI * 1.5f32.powi(3),
        "{v}"
    );

    let cylinder = shapes::cylinder(1.0, 2.0, 64).unwrap();
    assert_eq!(cylinder.triangle_count(), 4 * 64);
    let v = signed_volume(&cylinder);
    assert!(v > 0.99 * PI * 2.0 && v < PI * 2.0, "{v}");

    let cone = shapes::cone(1.0, 3.0, 64).unwrap();
    assert_eq!(cone.triangle_count(), 2 * 64);
    let v = signed_volume(&cone);
    assert!(v > 0.99 * PI && v < PI, "{v}"); // π r² h / 3

    let torus = shapes::torus(2.0, 0.5, 64, 32).unwrap();
    assert_eq!(torus.triangle_count(), 2 * 64 * 32);
    let v = signed_volume(&torus);
    let exact = 2.0 * PI * PI * 2.0 * 0.25; // 2π² R r²
    assert!(v > 0.98 * exact && v < exact, "{v}");

    for mesh in [&cube, &sphere, &cylinder, &cone, &torus] {
        faces_agree_with_vertex_normals(mesh);
        let b = mesh.aabb().unwrap();
        assert!(b.min.cmple(b.max).all());
    }
    let plane = shapes::plane(3.0, 1.0).unwrap();
    assert!(plane.normals().iter().all(|&n| n == Vec3::Y));
    faces_agree_with_vertex_normals(&plane);
    faces_agree_with_vertex_normals(&shapes::regular_polygon(7, 1.0).unwrap());
}

#[test]
fn normals_are_computed_from_faces_when_absent() {
    // A unit square in the xy plane, counter-clockwise seen from +z: all normals +z.
    let mesh = Mesh::new(
        vec![Vec3::ZERO, Vec3::X, Vec3::new(1.0, 1.0, 0.0), Vec3::Y],
        vec![0, 1, 2, 0, 2, 3],
    )
    .unwrap();
    assert!(
        mesh.normals()
            .iter()
            .all(|n| (*n - Vec3::Z).length() < 1e-6)
    );
    // Two faces at a right angle: the shared vertices average them.
    let mesh = Mesh::new(
        vec![Vec3::ZERO, Vec3::X, Vec3::Y, Vec3::Z],
        vec![0, 1, 2, 0, 3, 1],
    )
    .unwrap();
    let expected = (Vec3::Z + Vec3::Y).normalize();
    assert!((mesh.normals()[0] - expected).length() < 1e-6);
    assert!((mesh.normals()[2] - Vec3::Z).length() < 1e-6);
}

#[test]
fn transform_constructors() {
    let t = Transform::from_axis_angle(Vec3::Y, PI / 2.0);
    assert!((t.to_affine().transform_point3(Vec3::X) - Vec3::NEG_Z).length() < 1e-6);
    let e = Transform::from_euler(EulerRot::YXZ, PI / 2.0, 0.0, 0.0);
    assert!((e.rotation.dot(t.rotation).abs() - 1.0).abs() < 1e-6);
    let look = Transform::from_xyz(1.0, 2.0, 3.0).looking_at(Vec3::new(1.0, 2.0, -7.0), Vec3::Y);
    assert!((look.forward() - Vec3::NEG_Z).length() < 1e-6);
    let look = Transform::from_xyz(0.0, 5.0, 0.0).looking_at(Vec3::ZERO, Vec3::NEG_Z);
    assert!((look.forward() - Vec3::NEG_Y).length() < 1e-6);
    assert!((look.rotation * Vec3::Y - Vec3::NEG_Z).length() < 1e-6);
    // T · R · S on a point: scale, then rotate, then translate.
    let trs = Transform::from_xyz(1.0, 0.0, 0.0)
        .with_rotation(t.rotation)
        .with_scale(Vec3::splat(2.0));
    assert!(
        (trs.to_affine().transform_point3(Vec3::X) - Vec3::new(1.0, 0.0, -2.0)).length() < 1e-5
    );
}

#[test]
fn hierarchy_composes_world_matrices() {
    let mut app = limner::cpu_app(8, 8).unwrap();
    app.spawn((
        Camera::orthographic(1.0, 0.1, 10.0).unwrap(),
        Transform::from_xyz(0.0, 0.0, 5.0),
    ));
    let parent = app
        .spawn(Transform::from_xyz(1.0, 0.0, 0.0).with_rotation(Quat::from_rotation_y(PI / 2.0)));
    let child = app.spawn((Transform::from_xyz(0.0, 0.0, -1.0), ChildOf(parent)));
    let grandchild = app.spawn((
        Transform::from_scale(Vec3::splat(3.0)).with_rotation(Quat::IDENTITY),
        ChildOf(child),
    ));
    let leaf = app.spawn((Transform::from_xyz(1.0, 0.0, 0.0), ChildOf(grandchild)));
    app.render().unwrap();
    let world = |e| app.world().get::<GlobalTransform>(e).unwrap().translation();
    // R_y(90°) maps (0, 0, −1) to (−1, 0, 0): the child sits at the world origin.
    assert!(
        (world(child) - Vec3::ZERO).length() < 1e-6,
        "{}",
        world(child)
    );
    // The leaf's (1, 0, 0) is scaled by 3 and turned by 90°: (0, 0, −3).
    assert!(
        (world(leaf) - Vec3::new(0.0, 0.0, -3.0)).length() < 1e-5,
        "{}",
        world(leaf)
    );
    // Moving the parent moves the whole subtree on the next frame.
    app.world_mut()
        .get_mut::<Transform>(parent)
        .unwrap()
        .translation
        .y = 2.0;
    app.render().unwrap();
    let world = |e| app.world().get::<GlobalTransform>(e).unwrap().translation();
    assert!((world(leaf) - Vec3::new(0.0, 2.0, -3.0)).length() < 1e-5);
}

#[test]
fn spin_and_orbit_follow_time() {
    let mut app = limner::cpu_app(8, 8).unwrap();
    app.spawn((
        Camera::orthographic(1.0, 0.1, 10.0).unwrap(),
        Transform::from_xyz(0.0, 0.0, 5.0),
    ));
    let spinner = app.spawn((
        Transform::IDENTITY,
        Spin {
            axis: Vec3::Y,
            speed: 2.0,
        },
    ));
    let orbiter = app.spawn((
        Transform::IDENTITY,
        Orbit {
            center: Vec3::new(0.0, 1.0, 0.0),
            radius: 3.0,
            speed: 0.5,
            phase: 0.25,
        },
    ));
    for _ in 0..3 {
        app.update(0.25).unwrap();
    }
    app.render().unwrap(); // one frame after 0.75 s
    app.update(0.5).unwrap();
    app.render().unwrap(); // and another at 1.25 s
    let t = 1.25f32;
    let rotation = app.world().get::<Transform>(spinner).unwrap().rotation;
    let expected = Quat::from_rotation_y(2.0 * t);
    assert!(
        rotation.dot(expected).abs() > 1.0 - 1e-6,
        "{rotation} vs {expected}"
    );
    let p = app.world().get::<Transform>(orbiter).unwrap().translation;
    let a = 0.25 + 0.5 * t;
    assert!(
        (p - Vec3::new(3.0 * a.sin(), 1.0, 3.0 * a.cos())).length() < 1e-5,
        "{p}"
    );
    assert!((app.world().resource::<Time>().elapsed() - 1.25).abs() < 1e-9);
}

#[test]
fn user_systems_run_in_their_stage() {
    #[derive(Resource, Default)]
    struct Seen(Vec<&'static str>);
    fn in_modeling(mut seen: ResMut<Seen>) {
        seen.0.push("modeling");
    }
    fn in_output(mut seen: ResMut<Seen>, frame: Res<Frame>) {
        assert_eq!(frame.width(), 8);
        seen.0.push("output");
    }
    let mut app = limner::cpu_app(8, 8).unwrap();
    app.world_mut().init_resource::<Seen>();
    app.add_systems(Stage::Output, in_output);
    app.add_systems(Stage::Modeling, in_modeling);
    app.spawn((
        Camera::orthographic(1.0, 0.1, 10.0).unwrap(),
        Transform::from_xyz(0.0, 0.0, 5.0),
    ));
    app.render().unwrap();
    assert_eq!(app.world().resource::<Seen>().0, ["modeling", "output"]);
}

#[test]
fn generated_tangents_follow_increasing_u_with_the_handedness_of_v() {
    // A quad in the XY plane facing +Z with u = x and v = −y (image rows down): MikkTSpace's
    // tangent is +X, and cross(n, t)·w is the direction of increasing v (−Y), so w = −1.
    let positions = vec![
        Vec3::new(0.0, 0.0, 0.0),
        Vec3::new(1.0, 0.0, 0.0),
        Vec3::new(1.0, 1.0, 0.0),
        Vec3::new(0.0, 1.0, 0.0),
    ];
    let uvs = positions.iter().map(|p| Vec2::new(p.x, -p.y)).collect();
    let mesh = Mesh::new(positions, vec![0, 1, 2, 0, 2, 3])
        .unwrap()
        .with_uvs(uvs)
        .unwrap()
        .with_generated_tangents(0);
    for t in mesh.tangents().unwrap() {
        assert!((t.truncate() - Vec3::X).length() < 1e-5, "{t}");
        assert_eq!(t.w, -1.0);
        let bitangent = Vec3::Z.cross(t.truncate()) * t.w;
        assert!((bitangent - Vec3::NEG_Y).length() < 1e-5);
    }
    // Mirrored uvs (u = −x) flip the tangent, not the normal.
    let mirrored = Mesh::new(
        vec![Vec3::ZERO, Vec3::X, Vec3::new(1.0, 1.0, 0.0)],
        vec![0, 1, 2],
    )
    .unwrap()
    .with_uvs(vec![
        Vec2::ZERO,
        Vec2::new(-1.0, 0.0),
        Vec2::new(-1.0, -1.0),
    ])
    .unwrap()
    .with_generated_tangents(0);
    for t in mirrored.tangents().unwrap() {
        assert!((t.truncate() - Vec3::NEG_X).length() < 1e-5, "{t}");
    }
}

/// A scene with a camera looking at the origin from +Z.
fn modeling_app() -> limner::engine::App {
    let mut app = limner::cpu_app(64, 64).unwrap();
    app.spawn((
        Camera::perspective(0.9, 0.1, 100.0).unwrap(),
        Transform::from_xyz(0.0, 0.0, 6.0).looking_at(Vec3::ZERO, Vec3::Y),
    ));
    app
}

#[test]
fn modeling_components_are_tessellated_only_when_they_change() {
    use limner::modeling::{BezierCurve, CurveStyle, LSystemModel, Patches, Terrain, Turtle};
    let mut app = modeling_app();
    let white = app.add_material(Material::unlit(Vec4::ONE));
    let curve = app.spawn((
        BezierCurve::new(vec![
            Vec3::new(-2.0, -1.0, 0.0),
            Vec3::new(0.0, 3.0, 0.0),
            Vec3::new(2.0, -1.0, 0.0),
        ])
        .unwrap(),
        CurveStyle {
            segments: 32,
            color: Vec4::ONE,
        },
        MeshMaterial(white),
    ));
    app.spawn((
        Patches::teapot().unwrap(),
        Transform::from_xyz(10.0, 0.0, 0.0),
    ));
    app.spawn((
        LSystemModel {
            system: limner::modeling::LSystem::koch_curve(),
            iterations: 2,
            turtle: Turtle::new(0.1, 60.0),
            tube_sides: None,
        },
        Transform::from_xyz(-10.0, 0.0, 0.0),
    ));
    app.spawn((
        Terrain {
            resolution: 8,
            ..Terrain::default()
        },
        Transform::from_xyz(0.0, -20.0, 0.0),
    ));
    app.render().unwrap();
    // All four built in the first frame, and already drawn: the curve covers pixels.
    assert_eq!(app.stats().meshes_tessellated, 4);
    let mesh = app.world().get::<Mesh3d>(curve).unwrap().0;
    let built = app
        .world()
        .resource::<Assets<Mesh>>()
        .get(mesh)
        .unwrap()
        .clone();
    assert_eq!(built.topology(), Topology::Lines);
    assert_eq!(built.triangle_count(), 32);
    assert!(app.stats().fragments_passed > 0);
    for _ in 0..3 {
        app.update(1.0 / 30.0).unwrap();
        app.render().unwrap();
        assert_eq!(app.stats().meshes_tessellated, 0, "nothing changed");
    }
    // Moving a control point rebuilds that curve only, into the same mesh handle.
    app.world_mut()
        .get_mut::<BezierCurve>(curve)
        .unwrap()
        .set_control_point(1, Vec3::new(0.0, -3.0, 0.0))
        .unwrap();
    app.render().unwrap();
    assert_eq!(app.stats().meshes_tessellated, 1);
    assert_eq!(app.world().get::<Mesh3d>(curve).unwrap().0, mesh);
    let moved = app.world().resource::<Assets<Mesh>>().get(mesh).unwrap();
    assert_ne!(moved.positions(), built.positions());
    assert!(moved.positions()[16].y < 0.0);
    app.render().unwrap();
    assert_eq!(app.stats().meshes_tessellated, 0);
    // A new style is a change too.
    app.world_mut()
        .get_mut::<CurveStyle>(curve)
        .unwrap()
        .segments = 8;
    app.render().unwrap();
    assert_eq!(app.stats().meshes_tessellated, 1);
}

#[test]
fn a_scene_without_modeling_components_tessellates_nothing() {
    let mut app = limner::cpu_app(32, 32).unwrap();
    limner::scenes::spinning_cube(&mut app).unwrap();
    for _ in 0..3 {
        app.update(1.0 / 30.0).unwrap();
        app.render().unwrap();
        assert_eq!(app.stats().meshes_tessellated, 0);
    }
}

#[test]
fn bad_modeling_components_fail_the_frame_with_their_error() {
    use limner::modeling::{LSystemModel, Turtle};
    let mut app = modeling_app();
    app.spawn(LSystemModel {
        system: limner::modeling::LSystem::koch_curve(),
        iterations: 1,
        turtle: Turtle {
            step: -1.0,
            ..Turtle::default()
        },
        tube_sides: None,
    });
    assert!(matches!(
        app.render(),
        Err(LimnerError::InvalidParameter { name: "step", .. })
    ));
}

#[test]
fn wireframes_follow_their_mesh() {
    use limner::modeling::live::{Resolution, WireframeState};
    use limner::modeling::{NurbsSurface, SurfaceStyle, Wireframe};
    let mut app = modeling_app();
    let grid: Vec<Vec3> = (0..9)
        .map(|i| Vec3::new((i % 3) as f32 - 1.0, (i / 3) as f32 - 1.0, 0.0))
        .collect();
    let k = vec![0.0, 0.0, 0.0, 1.0, 1.0, 1.0];
    let surface = NurbsSurface::bspline(2, 2, 3, 3, &grid, k.clone(), k).unwrap();
    let e = app.spawn((
        surface,
        SurfaceStyle {
            resolution: Resolution::Fixed(2, 3),
        },
        Wireframe::default(),
    ));
    app.render().unwrap();
    // The surface and its wireframe: 3 × 4 vertices have 3·3 + 2·4 edges along the grid and
    // one diagonal per quad.
    assert_eq!(app.stats().meshes_tessellated, 2);
    let state = *app.world().get::<WireframeState>(e).unwrap();
    let edges = app
        .world()
        .resource::<Assets<Mesh>>()
        .get(state.mesh)
        .unwrap();
    assert_eq!(edges.topology(), Topology::Lines);
    assert_eq!(edges.triangle_count(), 3 * 3 + 2 * 4 + 6);
    assert_eq!(app.world().get::<ChildOf>(state.child).unwrap().parent(), e);
    app.render().unwrap();
    assert_eq!(app.stats().meshes_tessellated, 0);
    // A control point moves: surface and wireframe are rebuilt.
    app.world_mut()
        .get_mut::<NurbsSurface>(e)
        .unwrap()
        .set_control_point(1, 1, Vec3::new(0.0, 0.0, 1.0))
        .unwrap();
    app.render().unwrap();
    assert_eq!(app.stats().meshes_tessellated, 2);
}
