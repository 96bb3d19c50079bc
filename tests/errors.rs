//! Bad input gets a typed error with a clear message, never a panic.

mod common;

use common::*;
use limner::prelude::*;

fn scene_with_cube() -> (App, Entity) {
    let mut app = limner::cpu_app(16, 16).unwrap();
    let cube = app.add_mesh(shapes::cube(1.0).unwrap());
    let e = app.spawn((Mesh3d(cube), Transform::IDENTITY));
    (app, e)
}

fn camera(app: &mut App) -> Entity {
    app.spawn((
        Camera::perspective(1.0, 0.1, 100.0).unwrap(),
        Transform::from_xyz(0.0, 0.0, 4.0).looking_at(Vec3::ZERO, Vec3::Y),
    ))
}

#[test]
fn zero_size_target() {
    for (w, h) in [(0, 480), (640, 0), (0, 0), (100_000, 10)] {
        let err = limner::cpu_app(w, h).err().expect("must fail");
        assert!(
            matches!(err, LimnerError::InvalidSize { width, height, .. } if width == w && height == h)
        );
        assert!(err.to_string().contains(&format!("{w}x{h}")));
    }
    let (mut app, _) = scene_with_cube();
    assert!(matches!(
        app.resize(0, 10),
        Err(LimnerError::InvalidSize { .. })
    ));
}

#[test]
fn nan_and_infinite_positions() {
    for bad in [f32::NAN, f32::INFINITY, f32::NEG_INFINITY] {
        let err = Mesh::new(
            vec![Vec3::ZERO, Vec3::X, Vec3::new(0.0, bad, 0.0)],
            vec![0, 1, 2],
        )
        .unwrap_err();
        assert!(
            matches!(
                err,
                LimnerError::NonFiniteVertex {
                    attribute: "positions",
                    index: 2,
                    ..
                }
            ),
            "{err}"
        );
    }
    let mesh = Mesh::new(vec![Vec3::ZERO, Vec3::X, Vec3::Y], vec![0, 1, 2]).unwrap();
    assert!(matches!(
        mesh.clone()
            .with_uvs(vec![Vec2::ZERO, Vec2::NAN, Vec2::ZERO]),
        Err(LimnerError::NonFiniteVertex {
            attribute: "uvs",
            index: 1,
            ..
        })
    ));
    assert!(matches!(
        mesh.with_normals(vec![Vec3::Z; 2]),
        Err(LimnerError::AttributeLength { .. })
    ));
}

#[test]
fn indices_out_of_range_or_not_triangles() {
    let err = Mesh::new(vec![Vec3::ZERO, Vec3::X, Vec3::Y], vec![0, 1, 3]).unwrap_err();
    assert_eq!(
        err,
        LimnerError::IndexOutOfRange {
            position: 2,
            value: 3,
            vertex_count: 3
        }
    );
    assert!(err.to_string().contains("indices[2] = 3"));
    let err = Mesh::new(vec![Vec3::ZERO, Vec3::X, Vec3::Y], vec![0, 1, 2, 0]).unwrap_err();
    assert_eq!(err, LimnerError::IndicesNotTriangles { len: 4 });
    // Any index into an empty mesh is out of range; an empty mesh itself is fine.
    assert!(Mesh::new(vec![], vec![0, 0, 0]).is_err());
    assert!(Mesh::new(vec![], vec![]).is_ok());
}

#[test]
fn camera_parameters() {
    use std::f32::consts::PI;
    let bad = [
        (1.0, 0.0, 10.0),
        (1.0, -1.0, 10.0),
        (1.0, 1.0, 1.0),
        (1.0, 2.0, 1.0),
        (0.0, 0.1, 10.0),
        (PI, 0.1, 10.0),
        (4.0, 0.1, 10.0),
        (-0.5, 0.1, 10.0),
        (f32::NAN, 0.1, 10.0),
        (1.0, f32::NAN, 10.0),
        (1.0, 0.1, f32::INFINITY),
    ];
    for (fov, near, far) in bad {
        let err = Camera::perspective(fov, near, far).unwrap_err();
        assert!(
            matches!(err, LimnerError::InvalidCamera(_)),
            "fov {fov} near {near} far {far}: {err}"
        );
    }
    assert!(Camera::orthographic(0.0, 0.1, 10.0).is_err());
    assert!(Camera::orthographic(2.0, 5.0, 5.0).is_err());
    assert!(Camera::orthographic(2.0, -1.0, 5.0).is_ok());

    // A camera made valid, then broken in place, is caught at render time.
    let (mut app, _) = scene_with_cube();
    let cam = camera(&mut app);
    app.world_mut().get_mut::<Camera>(cam).unwrap().projection = Projection::Perspective {
        fov_y: 1.0,
        near: 0.0,
        far: 10.0,
    };
    let err = app.render().unwrap_err();
    assert!(
        matches!(err, LimnerError::InvalidCamera(ref m) if m.contains("near")),
        "{err}"
    );
    app.world_mut().get_mut::<Camera>(cam).unwrap().projection = Projection::Perspective {
        fov_y: 3.5,
        near: 0.1,
        far: 10.0,
    };
    assert!(matches!(app.render(), Err(LimnerError::InvalidCamera(ref m)) if m.contains("fov")));
}

#[test]
fn missing_texture_handle() {
    let (mut app, cube) = scene_with_cube();
    camera(&mut app);
    let material = app.add_material(Material {
        base_color_texture: Some(Handle::from_index(42).into()),
        ..Material::default()
    });
    app.world_mut()
        .entity_mut(cube)
        .insert(MeshMaterial(material));
    let err = app.render().unwrap_err();
    assert!(
        matches!(
            err,
            LimnerError::MissingAsset {
                kind: "texture",
                index: 42,
                ..
            }
        ),
        "{err}"
    );
    assert!(err.to_string().contains("texture"));
}

#[test]
fn missing_mesh_and_material_handles() {
    let mut app = limner::cpu_app(16, 16).unwrap();
    camera(&mut app);
    app.spawn((Mesh3d(Handle::from_index(7)), Transform::IDENTITY));
    assert!(matches!(
        app.render(),
        Err(LimnerError::MissingAsset {
            kind: "mesh",
            index: 7,
            ..
        })
    ));

    let (mut app, cube) = scene_with_cube();
    camera(&mut app);
    app.world_mut()
        .entity_mut(cube)
        .insert(MeshMaterial(Handle::from_index(3)));
    assert!(matches!(
        app.render(),
        Err(LimnerError::MissingAsset {
            kind: "material",
            index: 3,
            ..
        })
    ));
}

#[test]
fn no_camera() {
    let (mut app, _) = scene_with_cube();
    assert_eq!(app.render().unwrap_err(), LimnerError::NoCamera);
}

#[test]
fn bad_time_steps_and_transforms() {
    let (mut app, cube) = scene_with_cube();
    camera(&mut app);
    for dt in [f32::NAN, -1.0, f32::INFINITY] {
        assert!(matches!(
            app.update(dt),
            Err(LimnerError::InvalidTimeStep(_))
        ));
    }
    app.world_mut()
        .get_mut::<Transform>(cube)
        .unwrap()
        .translation
        .x = f32::NAN;
    let err = app.render().unwrap_err();
    assert!(
        matches!(err, LimnerError::NonFiniteTransform { .. }),
        "{err}"
    );
}

#[test]
fn bad_lights_textures_shapes_and_files() {
    let (mut app, _) = scene_with_cube();
    camera(&mut app);
    app.spawn((Light::point(1.0, -3.0), Transform::IDENTITY));
    assert!(matches!(
        app.render(),
        Err(LimnerError::InvalidParameter {
            name: "light.range",
            ..
        })
    ));

    assert!(matches!(
        Texture::from_rgba8(2, 2, &[0; 15], ColorSpace::Srgb),
        Err(LimnerError::TextureDataLength { .. })
    ));
    assert!(matches!(
        Texture::from_rgba8(0, 2, &[], ColorSpace::Srgb),
        Err(LimnerError::InvalidSize { .. })
    ));
    assert!(matches!(
        Texture::load("does/not/exist.png"),
        Err(LimnerError::Image { .. })
    ));

    assert!(shapes::cube(0.0).is_err());
    assert!(shapes::cube(f32::NAN).is_err());
    assert!(shapes::uv_sphere(1.0, 2, 8).is_err());
    assert!(shapes::torus(1.0, 2.0, 8, 8).is_err());
    assert!(shapes::cylinder(1.0, 1.0, 1_000_000).is_err());

    let mut app = limner::cpu_app(4, 4).unwrap();
    top_down_ortho(&mut app, 1.0);
    let frame = app.render().unwrap();
    let err = frame.save_png("/nonexistent-dir/x/frame.png").unwrap_err();
    assert!(matches!(err, LimnerError::Io { .. }), "{err}");
}

#[test]
fn empty_meshes_render_nothing_without_error() {
    let mut app = limner::cpu_app(8, 8).unwrap();
    top_down_ortho(&mut app, 1.0);
    let empty = app.add_mesh(Mesh::new(vec![], vec![]).unwrap());
    app.spawn((Mesh3d(empty), Transform::IDENTITY));
    let frame = app.render().unwrap();
    assert!(frame.depth().iter().all(|&d| d == 1.0));
    assert_eq!(app.stats().triangles_in, 0);
}
