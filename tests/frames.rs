//! Whole frames through the CPU pipeline, checked against analytic expectations.

mod common;

use common::*;
use limner::prelude::*;

/// A `width × depth` plane at height `y` with an unlit color, facing +Y.
fn spawn_plane(
    app: &mut App,
    width: f32,
    depth: f32,
    y: f32,
    material: Handle<Material>,
) -> Entity {
    let mesh = app.add_mesh(shapes::plane(width, depth).unwrap());
    app.spawn((
        Mesh3d(mesh),
        MeshMaterial(material),
        Transform::from_xyz(0.0, y, 0.0),
    ))
}

#[test]
fn screen_filling_quad_is_drawn_once_per_pixel() {
    let (w, h) = (64, 48);
    let mut app = limner::cpu_app(w, h).unwrap();
    top_down_ortho(&mut app, 2.0);
    let white = unlit(&mut app, 1.0, 1.0, 1.0);
    spawn_plane(&mut app, 2.0 * w as f32 / h as f32, 2.0, 0.0, white);
    let frame = app.render().unwrap().clone();
    let stats = app.stats();
    assert_eq!(stats.triangles_in, 2);
    assert_eq!(stats.triangles_rasterized, 2);
    // Each pixel tested exactly once: no gap, no double hit on the diagonal.
    assert_eq!(stats.fragments_tested, u64::from(w * h));
    assert_eq!(stats.fragments_passed, u64::from(w * h));
    assert!(frame.color().chunks(4).all(|p| p == [255, 255, 255, 255]));
}

#[test]
fn nearer_geometry_wins_whatever_the_draw_order() {
    for near_first in [false, true] {
        let mut app = limner::cpu_app(32, 32).unwrap();
        top_down_ortho(&mut app, 2.0);
        let red = unlit(&mut app, 1.0, 0.0, 0.0);
        let green = unlit(&mut app, 0.0, 1.0, 0.0);
        // The green plane is 1 unit nearer the camera (which is above at y = 10) but smaller.
        if near_first {
            spawn_plane(&mut app, 1.0, 1.0, 1.0, green);
            spawn_plane(&mut app, 2.0, 2.0, 0.0, red);
        } else {
            spawn_plane(&mut app, 2.0, 2.0, 0.0, red);
            spawn_plane(&mut app, 1.0, 1.0, 1.0, green);
        }
        let frame = app.render().unwrap();
        // Central 16×16 pixels: green; the rim: red.
        for y in 0..32 {
            for x in 0..32 {
                let inner = (8..24).contains(&x) && (8..24).contains(&y);
                let expected = if inner {
                    [0, 255, 0, 255]
                } else {
                    [255, 0, 0, 255]
                };
                assert_eq!(
                    frame.pixel(x, y).unwrap(),
                    expected,
                    "({x}, {y}), near first: {near_first}"
                );
            }
        }
        // Orthographic depth is linear: camera at y = 10, near 0.1, far 100.
        let depth = |d: f32| (d - 0.1) / (100.0 - 0.1);
        assert!((frame.depth_at(16, 16).unwrap() - depth(9.0)).abs() < 1e-5);
        assert!((frame.depth_at(2, 2).unwrap() - depth(10.0)).abs() < 1e-5);
    }
}

#[test]
fn lambert_plane_matches_the_formula() {
    let albedo = Vec3::new(0.8, 0.6, 0.3);
    for shading in [
        ShadingModel::Flat,
        ShadingModel::Gouraud,
        ShadingModel::Phong,
    ] {
        for degrees in [0.0f32, 25.0, 45.0, 60.0, 80.0, 100.0] {
            let theta = degrees.to_radians();
            let mut app = limner::cpu_app(16, 16).unwrap();
            top_down_ortho(&mut app, 2.0);
            app.world_mut().insert_resource(AmbientLight {
                color: Vec3::ONE,
                intensity: 0.0,
            });
            let material = app.add_material(Material {
                base_color: albedo.extend(1.0),
                shading,
                ambient: 0.0,
                diffuse: 1.0,
                specular: 0.0,
                ..Material::default()
            });
            spawn_plane(&mut app, 4.0, 4.0, 0.0, material);
            let intensity = 0.9;
            let to_light = Vec3::new(theta.sin(), theta.cos(), 0.0);
            app.spawn((
                Light::directional(intensity),
                Transform::IDENTITY.looking_to(-to_light, Vec3::Z),
            ));
            let frame = app.render().unwrap();
            let cos = theta.cos().max(0.0);
            for (x, y) in [(0, 0), (8, 8), (15, 3)] {
                let px = frame.pixel(x, y).unwrap();
                for ch in 0..3 {
                    let expected = srgb_encode(albedo[ch] * intensity * cos);
                    assert_close_u8(
                        px[ch],
                        expected,
                        1,
                        &format!("{shading:?} θ={degrees}° ch{ch}"),
                    );
                }
            }
        }
    }
}

#[test]
fn checker_texels_land_on_the_expected_pixels() {
    // 4×4 texels, each a distinct sRGB color, nearest filtering, on a plane that fills a
    // 64×64 orthographic view: texel (i, j) covers pixels [16i, 16i+16) × [16j, 16j+16).
    let n = 4u32;
    let texel = |i: u32, j: u32| [(30 + 60 * i) as u8, (30 + 60 * j) as u8, 200, 255];
    let mut data = Vec::new();
    for j in 0..n {
        for i in 0..n {
            data.extend_from_slice(&texel(i, j));
        }
    }
    for filter_wrap in [
        WrapMode::Repeat,
        WrapMode::ClampToEdge,
        WrapMode::MirroredRepeat,
    ] {
        let mut app = limner::cpu_app(64, 64).unwrap();
        top_down_ortho(&mut app, 2.0);
        let texture = Texture::from_rgba8(n, n, &data, ColorSpace::Srgb)
            .unwrap()
            .with_sampler(Sampler {
                wrap_u: filter_wrap,
                wrap_v: filter_wrap,
                filter: FilterMode::Nearest,
                ..Sampler::default()
            });
        let texture = app.add_texture(texture);
        let material = app.add_material(Material {
            base_color_texture: Some(texture.into()),
            ..Material::unlit(Vec4::ONE)
        });
        spawn_plane(&mut app, 2.0, 2.0, 0.0, material);
        let frame = app.render().unwrap();
        for y in 0..64 {
            for x in 0..64 {
                assert_eq!(
                    frame.pixel(x, y).unwrap(),
                    texel(x / 16, y / 16),
                    "pixel ({x}, {y})"
                );
            }
        }
        assert_eq!(app.stats().texture_samples, 64 * 64);
    }
}

#[test]
fn wrap_modes_and_bilinear_filtering() {
    // A 2×1 texture (black, white), linear data, sampled across u ∈ [−1, 2] by a plane
    // whose uvs we set: 96 pixels across, 32 per unit of u.
    let data = [0, 0, 0, 255, 255, 255, 255, 255];
    for (wrap, filter) in [
        (WrapMode::Repeat, FilterMode::Nearest),
        (WrapMode::ClampToEdge, FilterMode::Nearest),
        (WrapMode::MirroredRepeat, FilterMode::Nearest),
        (WrapMode::ClampToEdge, FilterMode::Linear),
    ] {
        let mut app = limner::cpu_app(96, 4).unwrap();
        app.spawn((
            Camera::orthographic(2.0 / 24.0, 0.1, 100.0).unwrap(),
            Transform::from_xyz(0.0, 10.0, 0.0).looking_at(Vec3::ZERO, Vec3::NEG_Z),
        ));
        let texture = Texture::from_rgba8(2, 1, &data, ColorSpace::Linear)
            .unwrap()
            .with_sampler(Sampler {
                wrap_u: wrap,
                wrap_v: wrap,
                filter,
                ..Sampler::default()
            });
        let texture = app.add_texture(texture);
        let material = app.add_material(Material {
            base_color_texture: Some(texture.into()),
            ..Material::unlit(Vec4::ONE)
        });
        // The view is 2 units wide (x ∈ [−1, 1]); u runs from −1 to 2 across it.
        let mesh = shapes::plane(2.0, 2.0 / 24.0)
            .unwrap()
            .with_uvs(vec![
                Vec2::new(-1.0, 0.0),
                Vec2::new(-1.0, 1.0),
                Vec2::new(2.0, 1.0),
                Vec2::new(2.0, 0.0),
            ])
            .unwrap();
        let mesh = app.add_mesh(mesh);
        app.spawn((Mesh3d(mesh), MeshMaterial(material), Transform::IDENTITY));
        let frame = app.render().unwrap();
        for x in 0..96u32 {
            let u = -1.0 + 3.0 * (x as f32 + 0.5) / 96.0;
            // Expected texel value, from the definitions of the wrap modes.
            let lookup = |i: i64| -> f32 {
                let i = match wrap {
                    WrapMode::Repeat => i.rem_euclid(2),
                    WrapMode::ClampToEdge => i.clamp(0, 1),
                    WrapMode::MirroredRepeat => [0, 1, 1, 0][i.rem_euclid(4) as usize],
                };
                i as f32
            };
            let expected = match filter {
                FilterMode::Nearest => lookup((u * 2.0).floor() as i64),
                FilterMode::Linear => {
                    let t = u * 2.0 - 0.5;
                    let i = t.floor();
                    let a = t - i;
                    lookup(i as i64) * (1.0 - a) + lookup(i as i64 + 1) * a
                }
            };
            // The byte is sRGB-encoded on output.
            assert_close_u8(
                frame.pixel(x, 2).unwrap()[0],
                srgb_encode(expected),
                1,
                &format!("{wrap:?} {filter:?} x={x}"),
            );
        }
    }
}

#[test]
fn meshes_outside_the_frustum_are_culled() {
    let mut app = limner::cpu_app(32, 32).unwrap();
    app.spawn((
        Camera::perspective(1.0, 0.1, 50.0)
            .unwrap()
            .with_clear_color(Vec4::new(0.0, 0.0, 1.0, 1.0)),
        Transform::from_xyz(0.0, 0.0, 5.0).looking_at(Vec3::ZERO, Vec3::Y),
    ));
    let cube = app.add_mesh(shapes::cube(1.0).unwrap());
    let white = unlit(&mut app, 1.0, 1.0, 1.0);
    app.spawn((
        Mesh3d(cube),
        MeshMaterial(white),
        Transform::from_xyz(40.0, 0.0, 0.0),
    )); // far to the side
    app.spawn((
        Mesh3d(cube),
        MeshMaterial(white),
        Transform::from_xyz(0.0, 0.0, 10.0),
    )); // behind the camera
    app.spawn((
        Mesh3d(cube),
        MeshMaterial(white),
        Transform::from_xyz(0.0, 0.0, -80.0),
    )); // beyond far
    let frame = app.render().unwrap();
    assert!(frame.color().chunks(4).all(|p| p == [0, 0, 255, 255]));
    let stats = app.stats();
    assert_eq!(stats.entities_submitted, 3);
    assert_eq!(stats.entities_culled, 3);
    assert_eq!(stats.triangles_in, 0);

    // Moved into view, the first cube is drawn: 12 triangles in, the 6 facing away culled
    // (seen along an axis, 2 faces' triangles are edge-on and drop out as degenerate or
    // back-facing; the front face's 2 triangles are drawn).
    app.spawn((Mesh3d(cube), MeshMaterial(white), Transform::IDENTITY));
    app.render().unwrap();
    let stats = app.stats();
    assert_eq!(stats.entities_submitted, 4);
    assert_eq!(stats.entities_culled, 3);
    assert_eq!(stats.triangles_in, 12);
    assert!(stats.triangles_backface_culled >= 6);
    assert!(stats.fragments_passed > 0);
}

#[test]
fn near_plane_clipping_keeps_the_visible_part_undistorted() {
    // A camera at the origin looking down −Z; a floor at y = −1 running from z = +10 (behind
    // the camera) to z = −90, with a vertex color whose red channel is linear in z. The floor
    // crosses the near plane, so its triangles are clipped. For each pixel the expected hit
    // point of the pixel's ray with the floor gives the depth and the color exactly.
    let (w, h) = (64u32, 48u32);
    let (fov, near, far) = (90f32.to_radians(), 0.5, 200.0);
    let mut app = limner::cpu_app(w, h).unwrap();
    app.spawn((
        Camera::perspective(fov, near, far).unwrap(),
        Transform::IDENTITY,
    ));
    let (z_near, z_far, half_width) = (10.0f32, -90.0f32, 500.0f32);
    let red = |z: f32| (z - z_far) / (z_near - z_far);
    let positions = vec![
        Vec3::new(-half_width, -1.0, z_far),
        Vec3::new(-half_width, -1.0, z_near),
        Vec3::new(half_width, -1.0, z_near),
        Vec3::new(half_width, -1.0, z_far),
    ];
    let colors = positions
        .iter()
        .map(|p| Vec4::new(red(p.z), 0.0, 0.0, 1.0))
        .collect();
    let floor = Mesh::new(positions, vec![0, 1, 2, 0, 2, 3])
        .unwrap()
        .with_colors(colors)
        .unwrap();
    let floor = app.add_mesh(floor);
    let white = unlit(&mut app, 1.0, 1.0, 1.0);
    app.spawn((Mesh3d(floor), MeshMaterial(white), Transform::IDENTITY));
    let frame = app.render().unwrap().clone();
    assert!(app.stats().triangles_clipped >= 1, "{:?}", app.stats());

    let proj = glam::camera::rh::proj::directx::perspective(fov, w as f32 / h as f32, near, far);
    let tan = (fov * 0.5).tan();
    let aspect = w as f32 / h as f32;
    let mut checked = 0;
    for y in 0..h {
        for x in 0..w {
            let ndc_x = (x as f32 + 0.5) / w as f32 * 2.0 - 1.0;
            let ndc_y = 1.0 - (y as f32 + 0.5) / h as f32 * 2.0;
            let dir = Vec3::new(ndc_x * tan * aspect, ndc_y * tan, -1.0);
            let hit = (dir.y < 0.0).then(|| dir * (-1.0 / dir.y));
            match hit {
                Some(p) if p.z > z_far + 5.0 => {
                    let clip = proj * p.extend(1.0);
                    let depth = clip.z / clip.w;
                    let got = frame.depth_at(x, y).unwrap();
                    assert!(
                        (got - depth).abs() < 1e-4 * depth.max(1e-3) + 1e-6,
                        "depth at ({x}, {y}): {got} vs {depth}"
                    );
                    let px = frame.pixel(x, y).unwrap();
                    assert_close_u8(
                        px[0],
                        srgb_encode(red(p.z)),
                        1,
                        &format!("red at ({x}, {y})"),
                    );
                    checked += 1;
                }
                Some(_) => {} // near the far edge: coverage of the edge itself is not the point here
                None => assert_eq!(
                    frame.depth_at(x, y).unwrap(),
                    1.0,
                    "({x}, {y}) above the horizon"
                ),
            }
        }
    }
    assert!(checked > (w * h / 3) as usize, "{checked}");
}

#[test]
fn viewport_limits_drawing_to_its_rectangle() {
    let mut app = limner::cpu_app(40, 30).unwrap();
    let camera = Camera::orthographic(2.0, 0.1, 100.0)
        .unwrap()
        .with_viewport(Viewport {
            x: 10,
            y: 5,
            width: 20,
            height: 10,
        })
        .with_clear_color(Vec4::new(0.0, 0.0, 0.0, 1.0));
    app.spawn((
        camera,
        Transform::from_xyz(0.0, 10.0, 0.0).looking_at(Vec3::ZERO, Vec3::NEG_Z),
    ));
    let white = unlit(&mut app, 1.0, 1.0, 1.0);
    spawn_plane(&mut app, 100.0, 100.0, 0.0, white);
    let frame = app.render().unwrap();
    for y in 0..30 {
        for x in 0..40 {
            let inside = (10..30).contains(&x) && (5..15).contains(&y);
            assert_eq!(frame.pixel(x, y).unwrap()[0] == 255, inside, "({x}, {y})");
        }
    }
}

#[test]
fn mirrored_transforms_keep_their_front_faces() {
    // A cube scaled by −1 along x occupies the same space as the plain cube; mirroring
    // reverses the winding, which must not turn its outside into back faces.
    let render = |scale: Vec3, shading: ShadingModel| {
        let mut app = limner::cpu_app(48, 48).unwrap();
        app.spawn((
            Camera::perspective(0.9, 0.1, 50.0).unwrap(),
            Transform::from_xyz(2.0, 1.5, 3.0).looking_at(Vec3::ZERO, Vec3::Y),
        ));
        app.spawn((
            Light::directional(1.0),
            Transform::IDENTITY.looking_to(Vec3::new(-0.3, -1.0, -0.5), Vec3::Y),
        ));
        let cube = app.add_mesh(shapes::cube(1.0).unwrap());
        let material = app.add_material(Material {
            shading,
            specular: 0.0,
            ..Material::default()
        });
        app.spawn((
            Mesh3d(cube),
            MeshMaterial(material),
            Transform::from_scale(scale),
        ));
        let frame = app.render().unwrap().clone();
        (frame, app.stats())
    };
    for shading in [ShadingModel::Flat, ShadingModel::Phong] {
        let (plain, plain_stats) = render(Vec3::ONE, shading);
        let (mirrored, mirrored_stats) = render(Vec3::new(-1.0, 1.0, 1.0), shading);
        assert_eq!(
            plain_stats.triangles_backface_culled,
            mirrored_stats.triangles_backface_culled
        );
        assert!(plain_stats.fragments_passed > 200, "{plain_stats:?}");
        for (a, b) in plain.color().iter().zip(mirrored.color()) {
            assert!(a.abs_diff(*b) <= 1, "{shading:?}: {a} vs {b}");
        }
    }
}

#[test]
fn linear_output_encoding_writes_unorm_values() {
    for (encoding, expected) in [
        (OutputEncoding::Srgb, srgb_encode(0.5)),
        (OutputEncoding::Linear, 128),
    ] {
        let mut app = limner::cpu_app(8, 8).unwrap();
        app.world_mut().insert_resource(encoding);
        top_down_ortho(&mut app, 2.0);
        let grey = unlit(&mut app, 0.5, 0.5, 0.5);
        spawn_plane(&mut app, 4.0, 4.0, 0.0, grey);
        let frame = app.render().unwrap();
        assert_eq!(
            frame.pixel(3, 3).unwrap(),
            [expected, expected, expected, 255],
            "{encoding:?}"
        );
    }
}

#[test]
fn gaps_between_objects_on_a_row_show_the_clear_color() {
    // Two squares side by side with empty columns between them: those columns lie inside
    // the rows' drawn spans, and must still be exactly the clear color, frame after frame
    // as the squares move apart.
    let (w, h) = (64, 32);
    let mut app = limner::cpu_app(w, h).unwrap();
    app.spawn((
        Camera::orthographic(2.0, 0.1, 100.0)
            .unwrap()
            .with_clear_color(Vec4::new(0.2, 0.4, 0.6, 1.0)),
        Transform::from_xyz(0.0, 10.0, 0.0).looking_at(Vec3::ZERO, Vec3::NEG_Z),
    ));
    let white = unlit(&mut app, 1.0, 1.0, 1.0);
    let left = spawn_plane(&mut app, 0.5, 0.5, 0.0, white);
    let right = spawn_plane(&mut app, 0.5, 0.5, 0.0, white);
    let clear = [srgb_encode(0.2), srgb_encode(0.4), srgb_encode(0.6), 255];
    for step in 0..3 {
        let apart = 0.6 + 0.5 * step as f32;
        *app.world_mut().get_mut::<Transform>(left).unwrap() =
            Transform::from_xyz(-apart, 0.0, 0.0);
        *app.world_mut().get_mut::<Transform>(right).unwrap() =
            Transform::from_xyz(apart, 0.0, 0.0);
        let frame = app.render().unwrap();
        let mid = h / 2;
        let row: Vec<[u8; 4]> = (0..w).map(|x| frame.pixel(x, mid).unwrap()).collect();
        let white_columns: Vec<u32> = (0..w).filter(|&x| row[x as usize] == [255; 4]).collect();
        let (first, last) = (white_columns[0], *white_columns.last().unwrap());
        let gap: Vec<u32> = (first..last)
            .filter(|&x| row[x as usize] != [255; 4])
            .collect();
        assert!(gap.len() > 4, "step {step}: no gap between the squares");
        for x in gap {
            assert_eq!(row[x as usize], clear, "step {step}, column {x}");
        }
    }
}

#[test]
fn frames_redrawn_where_they_changed_equal_frames_drawn_whole() {
    // Output rewrites only the columns drawn this frame or the last one. Frame after frame,
    // as objects move, leave the view and the clear color changes, and after a user wrote
    // into the frame, each frame must equal the one a fresh app renders of the same scene.
    let (w, h) = (48, 32);
    let clear_of = |step: usize| {
        if step < 3 {
            Vec4::new(0.2, 0.4, 0.6, 1.0)
        } else {
            Vec4::new(0.7, 0.1, 0.3, 1.0)
        }
    };
    // Left and right square positions per step (the right one leaves the view at step 2).
    // The depth buffer a frame is drawn into is the one shown two frames before (Output
    // trades it for the frame's), written into by the user at step 5.
    let places = [
        (-0.9, 0.2),
        (-0.3, 0.8),
        (-0.6, 40.0),
        (0.0, 0.7),
        (0.0, 0.7),
        (0.0, 0.7),
        (0.3, -0.5),
    ];
    let place = |app: &mut App, squares: [Entity; 2], (left, right): (f32, f32)| {
        for (square, x) in squares.into_iter().zip([left, right]) {
            *app.world_mut().get_mut::<Transform>(square).unwrap() =
                Transform::from_xyz(x, 0.0, 0.0);
        }
    };
    let build = |step: usize| {
        let mut app = limner::cpu_app(w, h).unwrap();
        let camera = app.spawn((
            Camera::perspective(0.9, 0.1, 100.0)
                .unwrap()
                .with_clear_color(clear_of(step)),
            Transform::from_xyz(0.0, 3.0, 0.5).looking_at(Vec3::ZERO, Vec3::NEG_Z),
        ));
        let white = unlit(&mut app, 1.0, 0.8, 0.3);
        let squares = [(); 2].map(|_| spawn_plane(&mut app, 0.7, 0.5, 0.0, white));
        place(&mut app, squares, places[step]);
        (app, camera, squares)
    };
    let (mut app, camera, squares) = build(0);
    for (step, &(left, right)) in places.iter().enumerate() {
        place(&mut app, squares, (left, right));
        app.world_mut()
            .get_mut::<Camera>(camera)
            .unwrap()
            .clear_color = clear_of(step);
        // Somebody writes into the frame between two renders.
        let mut written = app.world_mut().resource_mut::<Frame>();
        match step {
            4 => written.color_mut().fill(7),
            5 => written.depth_mut().fill(0.25),
            _ => {}
        }
        let frame = app.render().unwrap().clone();
        let (mut fresh, _, _) = build(step);
        let whole = fresh.render().unwrap();
        assert!(
            frame
                .color()
                .chunks(4)
                .any(|p| p == [255, srgb_encode(0.8), srgb_encode(0.3), 255]),
            "step {step}: nothing drawn"
        );
        assert!(
            frame == *whole,
            "step {step}: the frame differs from a fresh render"
        );
    }
}

#[test]
fn textured_and_untextured_draws_in_one_frame_shade_as_they_do_alone() {
    // Shading writes the lit color of every pixel and keeps diffuse and specular apart only
    // for pixels with a base-color texture, which Texturing then finishes. Side by side in
    // one frame (and again in the next): the untextured plane comes out exactly as it does
    // alone, and every pixel of the textured one is a texel times the diffuse light plus
    // the specular light, computed here from the lighting formula.
    let (w, h) = (64, 32);
    let texel = |k: u32| {
        [
            (40 + 50 * (k % 4)) as u8,
            (40 + 50 * (k / 4)) as u8,
            180,
            255,
        ]
    };
    let data: Vec<u8> = (0..16).flat_map(texel).collect();
    let direction = Vec3::new(-0.3, -1.0, 0.2);
    let (k_d, k_s, shininess, radiance) = (1.0, 0.6, 32.0, 0.9);
    let build = |left: bool, right: bool| {
        let mut app = limner::cpu_app(w, h).unwrap();
        top_down_ortho(&mut app, 2.0);
        app.world_mut().insert_resource(AmbientLight {
            color: Vec3::ONE,
            intensity: 0.0,
        });
        app.spawn((
            Light::directional(radiance),
            Transform::IDENTITY.looking_to(direction, Vec3::Z),
        ));
        let texture = Texture::from_rgba8(4, 4, &data, ColorSpace::Srgb)
            .unwrap()
            .with_sampler(Sampler {
                wrap_u: WrapMode::Repeat,
                wrap_v: WrapMode::Repeat,
                filter: FilterMode::Nearest,
                ..Sampler::default()
            });
        let texture = app.add_texture(texture);
        let lit = Material {
            diffuse: k_d,
            specular: k_s,
            shininess,
            ..Material::default()
        };
        let textured = app.add_material(Material {
            base_color_texture: Some(texture.into()),
            ..lit.clone()
        });
        let plain = app.add_material(Material {
            base_color: Vec4::new(0.3, 0.7, 0.5, 1.0),
            ..lit
        });
        for (wanted, x, material) in [(left, -1.0, textured), (right, 1.0, plain)] {
            if wanted {
                let plane = spawn_plane(&mut app, 1.8, 1.8, 0.0, material);
                *app.world_mut().get_mut::<Transform>(plane).unwrap() =
                    Transform::from_xyz(x, 0.0, 0.0);
            }
        }
        app
    };
    // Blinn-Phong on the +Y plane, seen from straight above.
    let (n, l, v) = (Vec3::Y, -direction.normalize(), Vec3::Y);
    let diffuse = k_d * n.dot(l) * radiance;
    let specular = k_s * radiance * n.dot((l + v).normalize()).powf(shininess);
    let expected: Vec<[u8; 3]> = (0..16)
        .map(|k| texel(k).map(|b| srgb_encode(srgb_decode(b) * diffuse + specular)))
        .map(|c| [c[0], c[1], c[2]])
        .collect();
    let plain_alone = build(false, true).render().unwrap().color().to_vec();
    let mut both = build(true, true);
    for frame in 0..2 {
        let color = both.render().unwrap().color().to_vec();
        let mut textured = 0;
        for (i, px) in color.chunks(4).enumerate() {
            if (i % w as usize) < w as usize / 2 {
                if px == &plain_alone[i * 4..i * 4 + 4] {
                    continue; // the clear color around the plane
                }
                textured += 1;
                let near = expected
                    .iter()
                    .any(|e| (0..3).all(|c| px[c].abs_diff(e[c]) <= 1));
                assert!(near, "frame {frame}, pixel {i}: {px:?} is no lit texel");
            } else {
                assert_eq!(
                    px,
                    &plain_alone[i * 4..i * 4 + 4],
                    "frame {frame}, pixel {i}"
                );
            }
        }
        assert!(textured > 500, "frame {frame}: {textured} textured pixels");
    }
}

#[test]
fn shading_follows_objects_and_light_from_frame_to_frame() {
    // Shading keeps prepared triangles (corner positions and normals, Flat lighting) per
    // worker thread, and triangle ids repeat from frame to frame. As a Phong and a Flat
    // sphere turn and move and the light swings, each frame must equal a fresh app's.
    let (w, h) = (64, 48);
    let pose = |step: usize| {
        let a = step as f32 * 0.7;
        (
            Transform::from_xyz(-0.8 + 0.1 * step as f32, 0.0, 0.0)
                .with_rotation(Quat::from_rotation_y(a)),
            Transform::from_xyz(0.8, 0.0, 0.1 * step as f32)
                .with_rotation(Quat::from_rotation_x(a)),
            Transform::IDENTITY.looking_to(Vec3::new(a.cos(), -1.0, a.sin()), Vec3::Y),
        )
    };
    let place = |app: &mut App, entities: [Entity; 3], step: usize| {
        let (a, b, light) = pose(step);
        for (entity, transform) in entities.into_iter().zip([a, b, light]) {
            *app.world_mut().get_mut::<Transform>(entity).unwrap() = transform;
        }
    };
    let build = |step: usize| {
        let mut app = limner::cpu_app(w, h).unwrap();
        app.spawn((
            Camera::perspective(0.9, 0.1, 100.0).unwrap(),
            Transform::from_xyz(0.0, 1.5, 4.0).looking_at(Vec3::ZERO, Vec3::Y),
        ));
        let sphere = app.add_mesh(shapes::uv_sphere(0.6, 16, 8).unwrap());
        let lit = |shading| Material {
            base_color: Vec4::new(0.8, 0.6, 0.4, 1.0),
            shading,
            specular: 0.5,
            shininess: 32.0,
            ..Material::default()
        };
        let phong = app.add_material(lit(ShadingModel::Phong));
        let flat = app.add_material(lit(ShadingModel::Flat));
        let entities = [
            app.spawn((Mesh3d(sphere), MeshMaterial(phong), Transform::IDENTITY)),
            app.spawn((Mesh3d(sphere), MeshMaterial(flat), Transform::IDENTITY)),
            app.spawn((Light::directional(1.5), Transform::IDENTITY)),
        ];
        place(&mut app, entities, step);
        (app, entities)
    };
    let (mut app, entities) = build(0);
    for step in 0..4 {
        place(&mut app, entities, step);
        let frame = app.render().unwrap().clone();
        let (mut fresh, _) = build(step);
        assert!(
            frame == *fresh.render().unwrap(),
            "step {step}: the frame differs from a fresh render"
        );
    }
}
