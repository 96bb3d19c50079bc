//! glTF import: every sample model loads and renders; the Asset-Generator's positive files
//! load and its must-fail files fail with typed errors that name the glTF path; and tests of
//! meaning (keyframes, skinning, alpha mask, camera aspect, vertex colors, texture
//! coordinates) with expectations read independently through the `gltf` crate's own importer.

mod common;

use limner::engine::pipeline::ActiveView;
use limner::prelude::*;
use limner::systems::io::gltf::{self as importer, CameraChoice, GltfFile, SpawnOptions};
use limner::testing::{self, Tolerance};
use std::path::{Path, PathBuf};

fn asset(rel: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/assets/gltf")
        .join(rel)
}

/// The sample models the issue lists, each in its `glTF` variant.
const MODELS: &[&str] = &[
    "Box",
    "BoxTextured",
    "BoxVertexColors",
    "BoxAnimated",
    "AnimatedCube",
    "Duck",
    "Avocado",
    "CesiumMilkTruck",
    "Fox",
    "Cameras",
    "SimpleMeshes",
    "SimpleSparseAccessor",
    "Triangle",
    "TriangleWithoutIndices",
    "TextureCoordinateTest",
    "TextureSettingsTest",
    "VertexColorTest",
    "OrientationTest",
    "MultiUVTest",
    "NormalTangentTest",
    "AlphaBlendModeTest",
    "MetalRoughSpheresNoTextures",
    "LightsPunctualLamp",
];

fn model_file(name: &str) -> PathBuf {
    let dir = asset(&format!("{name}/glTF"));
    std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .find(|p| p.extension().is_some_and(|e| e == "gltf"))
        .unwrap_or_else(|| panic!("no .gltf in {}", dir.display()))
}

/// Loads a file into a fresh CPU app of the given size with its view set up.
fn load(path: &Path, w: u32, h: u32, camera: CameraChoice) -> (App, importer::SpawnedScene) {
    let mut app = limner::cpu_app(w, h).unwrap();
    let (scene, _) = importer::load(&mut app, path, &SpawnOptions::default(), camera)
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    (app, scene)
}

/// Pixels whose color differs from the first pixel's (the clear color at a corner).
fn drawn_pixels(frame: &Frame) -> usize {
    let c = frame.color();
    let clear = &c[..4];
    c.chunks_exact(4).filter(|p| *p != clear).count()
}

#[test]
fn every_sample_model_loads_and_renders_something() {
    for name in MODELS {
        let path = model_file(name);
        let (mut app, _) = load(&path, 96, 72, CameraChoice::FileOrAuto);
        let frame = app.render().unwrap_or_else(|e| panic!("{name}: {e}"));
        let drawn = drawn_pixels(frame);
        assert!(drawn > 20, "{name}: only {drawn} pixels drawn");
    }
}

#[test]
fn glb_and_embedded_variants_render_like_the_separate_files() {
    let render = |rel: &str| {
        let (mut app, _) = load(&asset(rel), 64, 48, CameraChoice::FileOrAuto);
        app.render().unwrap().color().to_vec()
    };
    let separate = render("Box/glTF/Box.gltf");
    assert_eq!(render("Box/glTF-Binary/Box.glb"), separate);
    assert_eq!(render("Box/glTF-Embedded/Box.gltf"), separate);
    // An image stored in a GLB buffer view decodes like the PNG file next to the .gltf.
    assert_eq!(
        render("BoxTextured/glTF-Binary/BoxTextured.glb"),
        render("BoxTextured/glTF/BoxTextured.gltf")
    );
}

fn generator_files(kind: &str) -> Vec<PathBuf> {
    let mut files = Vec::new();
    for category in std::fs::read_dir(asset(&format!("glTF-Asset-Generator/{kind}"))).unwrap() {
        let dir = category.unwrap().path();
        if !dir.is_dir() {
            continue;
        }
        for f in std::fs::read_dir(&dir).unwrap() {
            let f = f.unwrap().path();
            if f.extension().is_some_and(|e| e == "gltf") {
                files.push(f);
            }
        }
    }
    files.sort();
    files
}

fn scene_error_location(path: &Path) -> String {
    let mut app = limner::cpu_app(32, 32).unwrap();
    match importer::load(&mut app, path, &SpawnOptions::default(), CameraChoice::Auto) {
        Ok(_) => panic!("{} loaded but must fail", path.display()),
        Err(LimnerError::Scene {
            path: p, location, ..
        }) => {
            assert_eq!(p, path, "the error names the file");
            location
        }
        Err(other) => panic!("{}: not a Scene error: {other}", path.display()),
    }
}

#[test]
fn asset_generator_positive_files_load_and_render_except_the_two_that_must_fail() {
    let files = generator_files("Positive");
    assert!(files.len() > 90, "{} files", files.len());
    for path in files {
        let name = path.file_stem().unwrap().to_string_lossy().into_owned();
        match name.as_str() {
            "Compatibility_04" => assert_eq!(scene_error_location(&path), "asset.minVersion"),
            "Compatibility_05" => {
                assert_eq!(scene_error_location(&path), "extensionsRequired[0]")
            }
            _ => {
                let (mut app, _) = load(&path, 48, 48, CameraChoice::FileOrAuto);
                app.render().unwrap_or_else(|e| panic!("{name}: {e}"));
            }
        }
    }
}

#[test]
fn asset_generator_negative_files_fail_with_the_offending_path() {
    let files = generator_files("Negative");
    assert!(files.len() >= 9);
    for path in files {
        let location = scene_error_location(&path);
        assert!(
            location.starts_with("meshes[0].primitives[0]"),
            "{}: {location}",
            path.display()
        );
    }
}

/// The file's keyframes read by the `gltf` crate's own importer: (node, times, values as
/// 4-vectors, interpolation, path).
type Track = (usize, Vec<f32>, Vec<[f32; 4]>, String, String);

fn reference_tracks(path: &Path) -> Vec<Track> {
    let (doc, buffers, _) = gltf::import(path).unwrap();
    let mut tracks = Vec::new();
    for anim in doc.animations().take(1) {
        for ch in anim.channels() {
            let reader = ch.reader(|b| Some(&buffers[b.index()]));
            let times: Vec<f32> = reader.read_inputs().unwrap().collect();
            use gltf::animation::util::ReadOutputs;
            let values: Vec<[f32; 4]> = match reader.read_outputs().unwrap() {
                ReadOutputs::Translations(v) | ReadOutputs::Scales(v) => {
                    v.map(|t| [t[0], t[1], t[2], 0.0]).collect()
                }
                ReadOutputs::Rotations(r) => r.into_f32().collect(),
                ReadOutputs::MorphTargetWeights(_) => continue,
            };
            tracks.push((
                ch.target().node().index(),
                times,
                values,
                format!("{:?}", ch.sampler().interpolation()),
                format!("{:?}", ch.target().property()),
            ));
        }
    }
    tracks
}

fn property(t: &Transform, path: &str) -> [f32; 4] {
    match path {
        "Translation" => t.translation.extend(0.0).to_array(),
        "Scale" => t.scale.extend(0.0).to_array(),
        _ => t.rotation.to_array(),
    }
}

/// Plays the first animation (not looping) and checks each channel's target at every
/// keyframe time against the file's values, and between two keyframes against the
/// interpolation rule.
fn check_keyframes(path: &Path) {
    let tracks = reference_tracks(path);
    assert!(!tracks.is_empty());
    for (node, times, values, interpolation, path_name) in &tracks {
        // A fresh app per channel, stepped through its keyframes in order.
        let (mut app, scene) = load(path, 32, 32, CameraChoice::Auto);
        let player = scene.player.expect("the file has an animation");
        app.world_mut()
            .get_mut::<AnimationPlayer>(player)
            .unwrap()
            .looping = false;
        let entity = scene.nodes[node];
        let per_key = if interpolation == "CubicSpline" { 3 } else { 1 };
        let mut now = 0.0f32;
        for (k, &t) in times.iter().enumerate() {
            app.update(t - now).unwrap();
            now = t;
            app.render().unwrap();
            let got = property(app.world().get::<Transform>(entity).unwrap(), path_name);
            let want = values[k * per_key + per_key / 2];
            let sign = if path_name == "Rotation" && got[3] * want[3] < 0.0 {
                -1.0
            } else {
                1.0
            };
            for c in 0..4 {
                assert!(
                    (got[c] - sign * want[c]).abs() < 1e-4,
                    "{}: node {node} {path_name} at t={t}: {got:?} vs {want:?}",
                    path.display()
                );
            }
        }
        // Halfway between the first two keyframes (checked on a fresh app from t = 0).
        if times.len() >= 2 && interpolation != "CubicSpline" {
            let (mut app2, scene2) = load(path, 32, 32, CameraChoice::Auto);
            let mid = 0.5 * (times[0] + times[1]);
            app2.update(mid).unwrap();
            app2.render().unwrap();
            let got = property(
                app2.world().get::<Transform>(scene2.nodes[node]).unwrap(),
                path_name,
            );
            let (a, b) = (values[0], values[1]);
            let want: [f32; 4] = match (interpolation.as_str(), path_name.as_str()) {
                ("Step", _) => a,
                (_, "Rotation") => Quat::from_array(a)
                    .slerp(Quat::from_array(b), 0.5)
                    .to_array(),
                _ => std::array::from_fn(|c| 0.5 * (a[c] + b[c])),
            };
            let sign = if path_name == "Rotation" && got[3] * want[3] < 0.0 {
                -1.0
            } else {
                1.0
            };
            for c in 0..4 {
                assert!(
                    (got[c] - sign * want[c]).abs() < 1e-4,
                    "{}: node {node} {path_name} {interpolation} halfway: {got:?} vs {want:?}",
                    path.display()
                );
            }
        }
    }
}

#[test]
fn animations_hit_their_keyframes_linear_step_and_cubic() {
    for f in [
        "Animation_Node_00",
        "Animation_Node_01",
        "Animation_Node_02",
        "Animation_Node_03",
        "Animation_Node_04",
        "Animation_Node_05",
    ] {
        check_keyframes(&asset(&format!(
            "glTF-Asset-Generator/Positive/Animation_Node/{f}.gltf"
        )));
    }
    check_keyframes(&model_file("BoxAnimated"));
}

#[test]
fn box_animated_frames_differ_between_t0_and_t_half() {
    // The inner box rises out of the outer one and back within the clip: at 0.5 s its top
    // shows above the outer box (the default camera frames the bounds at load, t = 0).
    let path = model_file("BoxAnimated");
    let (mut app, _) = load(&path, 128, 96, CameraChoice::FileOrAuto);
    let first = app.render().unwrap().clone();
    app.update(0.5).unwrap();
    let second = app.render().unwrap();
    let changed = testing::Comparison::measure(second.into(), (&first).into())
        .unwrap()
        .pixels_over(0);
    assert!(changed > 30, "{changed} pixels changed");
}

#[test]
fn fox_skin_moves_vertices_with_time() {
    let path = model_file("Fox");
    let (mut app, scene) = load(&path, 96, 72, CameraChoice::FileOrAuto);
    let skinned_positions = |app: &App| -> Vec<Vec3> {
        let meshes = app.world().resource::<Assets<Mesh>>();
        let mut q = app
            .world()
            .iter_entities()
            .filter_map(|e| e.get::<limner::engine::SkinnedMesh>().copied())
            .collect::<Vec<_>>();
        q.sort_by_key(|s| s.skinned);
        meshes.get(q[0].skinned).unwrap().positions().to_vec()
    };
    assert!(scene.player.is_some());
    let image0 = app.render().unwrap().color().to_vec();
    let pose0 = skinned_positions(&app);
    app.update(0.7).unwrap();
    let image1 = app.render().unwrap().color().to_vec();
    let pose1 = skinned_positions(&app);
    let moved = pose0
        .iter()
        .zip(&pose1)
        .filter(|(a, b)| a.distance(**b) > 1e-3)
        .count();
    assert!(
        moved > pose0.len() / 10,
        "{moved} of {} vertices moved",
        pose0.len()
    );
    assert_ne!(image0, image1);
    // The skinned pose stays the size of a fox: within twice the bind-pose bounds.
    let extent = |p: &[Vec3]| {
        let (lo, hi) = p
            .iter()
            .fold((Vec3::MAX, Vec3::MIN), |(l, h), v| (l.min(*v), h.max(*v)));
        (hi - lo).length()
    };
    assert!(extent(&pose1) < 2.0 * extent(&pose0) && extent(&pose1) > 0.5 * extent(&pose0));
}

#[test]
fn cameras_file_perspective_camera_keeps_its_declared_aspect() {
    // Cameras.gltf: camera 0 is perspective with aspectRatio 1.0; at 320x180 the view is the
    // centered 180x180 square and nothing is drawn outside it.
    let path = model_file("Cameras");
    let (mut app, _) = load(&path, 320, 180, CameraChoice::Index(0));
    app.render().unwrap();
    let view = app.world().resource::<ActiveView>().0.unwrap();
    assert_eq!(
        (
            view.viewport.x,
            view.viewport.y,
            view.viewport.width,
            view.viewport.height
        ),
        (70, 0, 180, 180)
    );
    let frame = app.render().unwrap();
    let c = frame.color();
    let clear = c[..4].to_vec();
    let mut inside = 0;
    for y in 0..180 {
        for x in 0..320 {
            let i = (y * 320 + x) * 4;
            if c[i..i + 4] != clear[..] {
                assert!(
                    (70..250).contains(&x),
                    "pixel ({x}, {y}) drawn outside the view"
                );
                inside += 1;
            }
        }
    }
    assert!(inside > 100);
}

#[test]
fn box_vertex_colors_show_three_hues() {
    // BoxVertexColors has COLOR_0 and no material: the picture shows a spread of hues (the
    // default camera sees its front face, cyan through blue to magenta, most of the frame).
    let path = model_file("BoxVertexColors");
    let (mut app, _) = load(&path, 128, 96, CameraChoice::FileOrAuto);
    let frame = app.render().unwrap();
    let mut hues = Vec::new();
    for p in frame.color().chunks_exact(4) {
        let rgb = Vec3::new(p[0] as f32, p[1] as f32, p[2] as f32) / 255.0;
        let hsv = limner::engine::rgb_to_hsv(rgb);
        if hsv.y > 0.3 && hsv.z > 0.15 {
            hues.push(hsv.x);
        }
    }
    assert!(hues.len() > 1000, "{} saturated pixels", hues.len());
    hues.sort_by(f32::total_cmp);
    // The 5th to 95th percentile of hue: vertex colors interpolated across the face.
    let (low, high) = (hues[hues.len() / 20], hues[hues.len() * 19 / 20]);
    assert!(high - low > 90.0, "hues span {low}..{high} degrees");
}

#[test]
fn alpha_mask_cutoff_hides_texels_below_it() {
    // Material_AlphaMask_04: cutoff 0.0 draws everything; _01 (cutoff 0.4) and _02 (0.7)
    // draw less of the same textured quad, and the higher cutoff draws least.
    let dir = "glTF-Asset-Generator/Positive/Material_AlphaMask";
    let count = |f: &str| {
        let (mut app, _) = load(
            &asset(&format!("{dir}/{f}.gltf")),
            96,
            96,
            CameraChoice::Auto,
        );
        drawn_pixels(app.render().unwrap())
    };
    let (all, low, high) = (
        count("Material_AlphaMask_04"),
        count("Material_AlphaMask_01"),
        count("Material_AlphaMask_02"),
    );
    assert!(
        all > low && low > high && high > 0,
        "{all} > {low} > {high}"
    );
}

#[test]
fn texture_coordinates_put_the_image_top_left_at_uv_origin() {
    // BoxTextured's texture shows the Cesium logo; sampling at uv (0,0) must read the top-left
    // texel of the PNG (v points down), which the renderer shows on the box: compare the
    // importer's texture with the image decoded independently.
    let path = model_file("BoxTextured");
    let file = GltfFile::open(&path).unwrap();
    let mut app = limner::cpu_app(8, 8).unwrap();
    file.spawn(&mut app, &SpawnOptions::default()).unwrap();
    let textures = app.world().resource::<Assets<Texture>>();
    let (_, texture) = textures.iter().next().unwrap();
    let png = image::open(path.with_file_name("CesiumLogoFlat.png"))
        .unwrap()
        .to_rgba8();
    assert_eq!((texture.width(), texture.height()), png.dimensions());
    assert_eq!(texture.texel(0, 0), png.get_pixel(0, 0).0);
    let (w, h) = png.dimensions();
    assert_eq!(texture.texel(w - 1, h - 1), png.get_pixel(w - 1, h - 1).0);
}

#[test]
fn info_describes_the_file() {
    let info = GltfFile::open(model_file("CesiumMilkTruck"))
        .unwrap()
        .info();
    assert_eq!(
        info.scene_triangles, 3624,
        "the README's triangle count (wheels instanced)"
    );
    assert_eq!(info.materials.len(), 4);
    assert_eq!(info.animations.len(), 1);
    let fox = GltfFile::open(model_file("Fox")).unwrap().info();
    assert_eq!(fox.skins.len(), 1);
    assert!(fox.skins[0].contains("24 joints"));
    assert_eq!(fox.animations.len(), 3);
    let text = fox.to_string();
    assert!(
        text.contains("triangles in the default scene: 576"),
        "{text}"
    );
}

/// Writes a modified copy of Box.gltf (and its .bin) into a temp dir.
fn broken_box(name: &str, edit: impl FnOnce(&mut serde_json::Value, &mut Vec<u8>)) -> PathBuf {
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join(format!("limner-gltf-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let mut json: serde_json::Value =
        serde_json::from_slice(&std::fs::read(asset("Box/glTF/Box.gltf")).unwrap()).unwrap();
    let mut bin = std::fs::read(asset("Box/glTF/Box0.bin")).unwrap();
    edit(&mut json, &mut bin);
    std::fs::write(dir.join("Box0.bin"), &bin).unwrap();
    let path = dir.join("Box.gltf");
    std::fs::write(&path, serde_json::to_vec(&json).unwrap()).unwrap();
    path
}

#[test]
fn broken_files_fail_with_the_file_and_the_json_path() {
    let open = |p: &Path| GltfFile::open(p).map(|_| ()).unwrap_err();
    let location = |e: LimnerError| match e {
        LimnerError::Scene { location, .. } => location,
        other => panic!("not a Scene error: {other}"),
    };
    // Not there at all.
    assert_eq!(location(open(Path::new("/nonexistent/x.gltf"))), "(file)");
    // Bad JSON.
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join(format!("limner-gltf-json-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let bad = dir.join("bad.gltf");
    std::fs::write(&bad, b"{ \"asset\": { \"version\": \"2.0\" }, ").unwrap();
    let e = open(&bad);
    assert!(e.to_string().contains("line 1"), "{e}");
    assert_eq!(location(e), "(json)");
    // Truncated GLB.
    let glb = std::fs::read(asset("Box/glTF-Binary/Box.glb")).unwrap();
    let cut = dir.join("cut.glb");
    std::fs::write(&cut, &glb[..glb.len() / 2]).unwrap();
    assert_eq!(location(open(&cut)), "(glb)");
    // Missing buffer file.
    let missing = broken_box("missing", |j, _| {
        j["buffers"][0]["uri"] = "nothere.bin".into()
    });
    assert_eq!(location(open(&missing)), "buffers[0]");
    // Short buffer.
    let short = broken_box("short", |_, bin| bin.truncate(100));
    assert_eq!(location(open(&short)), "buffers[0]");
    // Accessor past its view.
    let past = broken_box("past", |j, _| j["accessors"][0]["count"] = 10_000.into());
    assert_eq!(location(open(&past)), "accessors[0]");
    // An index out of range (bytes of the index buffer overwritten).
    let wild = broken_box("wild", |j, bin| {
        let view = j["accessors"][0]["bufferView"].as_u64().unwrap() as usize;
        let offset = j["bufferViews"][view]["byteOffset"].as_u64().unwrap_or(0) as usize;
        bin[offset..offset + 2].copy_from_slice(&500u16.to_le_bytes());
    });
    let mut app = limner::cpu_app(8, 8).unwrap();
    let e = importer::load(
        &mut app,
        &wild,
        &SpawnOptions::default(),
        CameraChoice::Auto,
    )
    .unwrap_err();
    assert_eq!(location(e), "meshes[0].primitives[0].indices");
    // An unsupported image format.
    let gif = broken_box("image", |j, _| {
        j["images"] = serde_json::json!([{ "uri": "data:image/gif;base64,R0lGODlhAQABAAAAACw=" }]);
    });
    assert_eq!(location(open(&gif)), "images[0]");
}

/// Renders a model with a backend at 160x120 (default view).
fn render_with(app: Option<App>, name: &str) -> Option<Frame> {
    let mut app = app?;
    importer::load(
        &mut app,
        model_file(name),
        &SpawnOptions::default(),
        CameraChoice::FileOrAuto,
    )
    .unwrap();
    Some(app.render().unwrap().clone())
}

/// Models whose pictures are compared against golden images and across backends.
const GOLDEN: &[&str] = &[
    "Box",
    "BoxTextured",
    "BoxVertexColors",
    "Duck",
    "AlphaBlendModeTest",
    "TextureSettingsTest",
];

#[test]
fn golden_images_match_within_tolerance() {
    // Tolerance: at most 0.5 % of pixels over 2/255 per channel (room for float
    // reassociation across compilers); LIMNER_BLESS=1 rewrites the goldens after a
    // deliberate change.
    for name in GOLDEN {
        let frame = render_with(Some(limner::cpu_app(160, 120).unwrap()), name).unwrap();
        testing::assert_golden(
            &frame,
            format!("tests/golden/{name}.png"),
            Tolerance::pixels_over(2, 0.005),
        );
    }
}

#[cfg(feature = "gpu")]
#[test]
fn sample_models_agree_between_cpu_and_gpu() {
    for name in GOLDEN {
        let Some(gpu_frame) = render_with(common::gpu::gpu_app(160, 120), name) else {
            return;
        };
        let cpu_frame = render_with(Some(limner::cpu_app(160, 120).unwrap()), name).unwrap();
        // Edges may differ by a pixel where rasterizers round differently: at most 2 % of
        // all pixels over 3/255.
        common::gpu::assert_within(
            name,
            &cpu_frame,
            &gpu_frame,
            &Tolerance::pixels_over(3, 0.02),
        );
    }
}

/// Replaces the loaded scene's camera by an orthographic one on +Z looking at the origin,
/// showing `height` world units.
fn front_ortho(app: &mut App, camera: Entity, height: f32) {
    let mut e = app.world_mut().entity_mut(camera);
    e.insert((
        Camera::orthographic(height, 0.1, 100.0).unwrap(),
        Transform::from_xyz(0.0, 0.0, 10.0).looking_at(Vec3::ZERO, Vec3::Y),
    ));
}

/// The entity of node `node`'s first primitive and its mesh.
fn node_mesh(app: &App, scene: &importer::SpawnedScene, node: usize) -> (Entity, Handle<Mesh>) {
    let child = app.world().get::<Children>(scene.nodes[&node]).unwrap()[0];
    (child, app.world().get::<Mesh3d>(child).unwrap().0)
}

fn load_with_camera(path: &Path, w: u32, h: u32) -> (App, importer::SpawnedScene, Entity) {
    let mut app = limner::cpu_app(w, h).unwrap();
    let (scene, camera) =
        importer::load(&mut app, path, &SpawnOptions::default(), CameraChoice::Auto).unwrap();
    (app, scene, camera)
}

#[test]
fn texture_coordinate_test_squares_show_the_image_parts_their_uvs_name() {
    // Orthographic view of the z = 0 plane, 100 px per unit. Each square's uvs are affine
    // in (x, y); the expected texel for a pixel is read from the PNG at those uvs (image
    // top-left = uv (0, 0)). The render must agree on dark/bright for ≥ 95 % of pixels,
    // clearly better than with v flipped inside the square.
    let path = model_file("TextureCoordinateTest");
    let (mut app, _, camera) = load_with_camera(&path, 300, 300);
    front_ortho(&mut app, camera, 3.0);
    let frame = app.render().unwrap().color().to_vec();
    let png = image::open(path.with_file_name("TextureCoordinateTemplate.png"))
        .unwrap()
        .to_rgba8();
    let (doc, buffers, _) = gltf::import(&path).unwrap();
    let mut checked = 0;
    for node in doc.nodes().filter(|n| n.name() != Some("BackPlane")) {
        let prim = node.mesh().unwrap().primitives().next().unwrap();
        let r = prim.reader(|b| Some(&buffers[b.index()]));
        let pos: Vec<[f32; 3]> = r.read_positions().unwrap().collect();
        let uv: Vec<[f32; 2]> = r.read_tex_coords(0).unwrap().into_f32().collect();
        // Solve uv = A·(x, y, 1) from three corners.
        let m = glam::Mat3::from_cols(
            Vec3::new(pos[0][0], pos[1][0], pos[2][0]),
            Vec3::new(pos[0][1], pos[1][1], pos[2][1]),
            Vec3::ONE,
        );
        let inv = m.inverse();
        let cu = inv * Vec3::new(uv[0][0], uv[1][0], uv[2][0]);
        let cv = inv * Vec3::new(uv[0][1], uv[1][1], uv[2][1]);
        let (lo, hi) = pos.iter().fold((Vec2::MAX, Vec2::MIN), |(l, h), p| {
            (l.min(Vec2::new(p[0], p[1])), h.max(Vec2::new(p[0], p[1])))
        });
        let (vmin, vmax) = uv
            .iter()
            .fold((f32::MAX, f32::MIN), |(a, b), t| (a.min(t[1]), b.max(t[1])));
        let texel_dark = |u: f32, v: f32| -> Option<bool> {
            let (w, h) = png.dimensions();
            let p = png.get_pixel(
                ((u * w as f32) as u32).min(w - 1),
                ((v * h as f32) as u32).min(h - 1),
            );
            let l = p[0].max(p[1]).max(p[2]);
            (!(64..=192).contains(&l)).then_some(l < 64)
        };
        let (mut agree, mut agree_flipped, mut total) = (0, 0, 0);
        for py in 0..300 {
            for px in 0..300 {
                let (x, y) = (
                    -1.5 + (px as f32 + 0.5) / 100.0,
                    1.5 - (py as f32 + 0.5) / 100.0,
                );
                let margin = 0.05 * (hi - lo);
                if x < lo.x + margin.x
                    || x > hi.x - margin.x
                    || y < lo.y + margin.y
                    || y > hi.y - margin.y
                {
                    continue;
                }
                let (u, v) = (cu.dot(Vec3::new(x, y, 1.0)), cv.dot(Vec3::new(x, y, 1.0)));
                let (Some(want), Some(flipped)) =
                    (texel_dark(u, v), texel_dark(u, vmin + vmax - v))
                else {
                    continue;
                };
                let i = (py * 300 + px) * 4;
                let shown_dark = frame[i].max(frame[i + 1]).max(frame[i + 2]) < 50;
                total += 1;
                agree += usize::from(shown_dark == want);
                agree_flipped += usize::from(shown_dark == flipped);
            }
        }
        let name = node.name().unwrap_or("?");
        assert!(total > 500, "{name}: {total} pixels checked");
        let (a, f) = (
            agree as f64 / total as f64,
            agree_flipped as f64 / total as f64,
        );
        assert!(
            a >= 0.95 && a > f + 0.02,
            "{name}: {a:.3} agree, {f:.3} with v flipped"
        );
        checked += 1;
    }
    assert_eq!(checked, 4);
}

#[test]
fn orientation_test_arrows_point_at_their_targets() {
    // Each arrow's long axis (world space, after the node's quaternion or matrix) must point
    // at the center of its same-named target, whose geometry is baked in world space.
    let path = model_file("OrientationTest");
    let (mut app, scene, _) = load_with_camera(&path, 32, 32);
    app.render().unwrap();
    let (doc, _, _) = gltf::import(&path).unwrap();
    let world_vertices = |app: &App, node: usize| -> Vec<Vec3> {
        let (child, mesh) = node_mesh(app, &scene, node);
        let global = app.world().get::<GlobalTransform>(child).unwrap();
        let meshes = app.world().resource::<Assets<Mesh>>();
        meshes
            .get(mesh)
            .unwrap()
            .positions()
            .iter()
            .map(|p| global.transform_point3(*p))
            .collect()
    };
    let centroid = |v: &[Vec3]| v.iter().copied().sum::<Vec3>() / v.len() as f32;
    let mut checked = 0;
    for arrow in doc
        .nodes()
        .filter(|n| n.name().is_some_and(|s| s.starts_with("Arrow")))
    {
        let suffix = &arrow.name().unwrap()["Arrow".len()..];
        let target = doc
            .nodes()
            .find(|n| n.name() == Some(&format!("Target{suffix}")))
            .unwrap();
        let a = world_vertices(&app, arrow.index());
        let t = centroid(&world_vertices(&app, target.index()));
        let c = centroid(&a);
        // Long axis: from the centroid to the farthest vertex.
        let far = a
            .iter()
            .copied()
            .max_by(|p, q| p.distance(c).total_cmp(&q.distance(c)))
            .unwrap();
        let axis = (far - c).normalize();
        let to_target = (t - c).normalize();
        let cos = axis.dot(to_target).abs();
        assert!(
            cos > 0.97,
            "Arrow{suffix}: axis {axis} vs direction to target {to_target} (cos {cos})"
        );
        checked += 1;
    }
    assert_eq!(checked, 6);
}

#[test]
fn vertex_color_test_colors_appear_and_labels_stay_untinted() {
    // Rendered as loaded and again with the test mesh's COLOR_0 set to white. The texture
    // hides crosses that only the vertex colors turn into check marks: with them, each top
    // mark matches the "Sample pass" mark below it; without, they differ. The label mesh
    // (no COLOR_0) stays black and white.
    let path = model_file("VertexColorTest");
    let render = |strip: bool| {
        let (mut app, scene, camera) = load_with_camera(&path, 256, 256);
        front_ortho(&mut app, camera, 2.2);
        if strip {
            let (_, handle) = node_mesh(&app, &scene, 1);
            let mut meshes = app.world_mut().resource_mut::<Assets<Mesh>>();
            let mesh = meshes.get(handle).unwrap().clone();
            let n = mesh.positions().len();
            meshes.replace(handle, mesh.with_colors(vec![Vec4::ONE; n]).unwrap());
        }
        app.render().unwrap().color().to_vec()
    };
    let (colored, plain) = (render(false), render(true));
    if std::env::var("LIMNER_DUMP").is_ok() {
        for (n, img) in [("vc_colored", &colored), ("vc_plain", &plain)] {
            image::save_buffer(
                format!("/tmp/{n}.png"),
                img,
                256,
                256,
                image::ExtendedColorType::Rgba8,
            )
            .unwrap();
        }
    }
    // The "Red / Green / Blue" labels (no COLOR_0; rows 121..137 at this camera) stay
    // black and white: every pixel there that is not the blue backdrop is neutral.
    let tinted = (121..137)
        .flat_map(|y| (0..256).map(move |x| (y * 256 + x) * 4))
        .map(|i| &colored[i..i + 3])
        .filter(|p| u32::from(p[2]) <= u32::from(p[0].max(p[1])) + 30)
        .filter(|p| p.iter().max().unwrap() - p.iter().min().unwrap() > 16)
        .count();
    assert!(tinted < 20, "{tinted} tinted label pixels");
    // With vertex colors the top marks look like the "Sample pass" marks below them (each
    // box's mean color within 12/255); without, the hidden crosses show.
    let mean = |img: &[u8], x0: usize, y0: usize| -> [f64; 3] {
        let mut sum = [0.0; 3];
        for y in y0..y0 + 36 {
            for x in x0..x0 + 36 {
                for c in 0..3 {
                    sum[c] += f64::from(img[(y * 256 + x) * 4 + c]);
                }
            }
        }
        sum.map(|v| v / (36.0 * 36.0))
    };
    let worst = |img: &[u8]| {
        [46usize, 111, 177]
            .iter()
            .flat_map(|&x| {
                let (top, bottom) = (mean(img, x, 70), mean(img, x, 172));
                (0..3).map(move |c| (top[c] - bottom[c]).abs())
            })
            .fold(0.0, f64::max)
    };
    let (good, bad) = (worst(&colored), worst(&plain));
    assert!(good < 12.0 && bad > 20.0, "{good} / {bad}");
    assert_ne!(colored, plain);
}

#[test]
fn a_scene_is_picked_by_index_or_name() {
    // Box.gltf with a second scene "empty" holding no nodes: index 0 / default draws the box,
    // the named empty scene draws nothing, and an unknown name is an error naming `scenes`.
    let path = broken_box("scenes", |j, _| {
        j["scenes"]
            .as_array_mut()
            .unwrap()
            .push(serde_json::json!({"name": "empty", "nodes": []}));
    });
    let drawn = |choice: importer::SceneChoice| {
        let mut app = limner::cpu_app(48, 48).unwrap();
        let options = SpawnOptions {
            scene: choice,
            animation: None,
            all_animations: false,
        };
        importer::load(&mut app, &path, &options, CameraChoice::Auto)
            .map(|_| drawn_pixels(app.render().unwrap()))
    };
    assert!(drawn(importer::SceneChoice::Default).unwrap() > 100);
    assert!(drawn(importer::SceneChoice::Index(0)).unwrap() > 100);
    assert_eq!(
        drawn(importer::SceneChoice::Name("empty".into())).unwrap(),
        0
    );
    match drawn(importer::SceneChoice::Name("nope".into())) {
        Err(LimnerError::Scene { location, .. }) => assert_eq!(location, "scenes"),
        other => panic!("{other:?}"),
    }
}

fn primitive_mode_file(n: u32) -> PathBuf {
    asset(&format!(
        "glTF-Asset-Generator/Positive/Mesh_PrimitiveMode/Mesh_PrimitiveMode_{n:02}.gltf"
    ))
}

/// Per row of a `size`² frame, how many pixels differ from the clear color.
fn row_counts(frame: &Frame, size: usize) -> Vec<usize> {
    let c = frame.color();
    let clear = &c[..4];
    (0..size)
        .map(|y| {
            (0..size)
                .filter(|x| &c[(y * size + x) * 4..(y * size + x) * 4 + 4] != clear)
                .count()
        })
        .collect()
}

#[test]
fn points_and_lines_draw_thin_outlines_not_surfaces() {
    // Mesh_PrimitiveMode_00 places 1024 POINTS along a quadrilateral's outline; _03 draws
    // it as a LINE_LOOP. Each point covers at most one pixel, and both pictures are thin
    // outlines with an empty middle.
    let (doc, _, _) = gltf::import(primitive_mode_file(0)).unwrap();
    let primitive = doc.meshes().next().unwrap().primitives().next().unwrap();
    let count = primitive.get(&gltf::Semantic::Positions).unwrap().count();
    for (n, what) in [(0, "points"), (3, "line loop")] {
        let (mut app, _) = load(&primitive_mode_file(n), 200, 200, CameraChoice::FileOrAuto);
        let frame = app.render().unwrap();
        let rows = row_counts(frame, 200);
        let drawn: usize = rows.iter().sum();
        assert!(drawn <= count && drawn > 300, "{what}: {drawn} pixels");
        assert!(
            rows.iter().filter(|&&r| r > 0).count() > 100,
            "{what}: too few rows"
        );
        // The middle of the quadrilateral stays empty.
        let c = frame.color();
        for y in 80..120 {
            for x in 80..120 {
                let i = (y * 200 + x) * 4;
                assert_eq!(&c[i..i + 4], &c[..4], "{what}: ({x}, {y}) drawn");
            }
        }
    }
}

#[cfg(feature = "gpu")]
#[test]
fn primitive_modes_agree_between_cpu_and_gpu() {
    for n in 0..=6 {
        let Some(gpu) = common::gpu::gpu_app(160, 160) else {
            return;
        };
        let render = |mut app: App| {
            importer::load(
                &mut app,
                primitive_mode_file(n),
                &SpawnOptions::default(),
                CameraChoice::FileOrAuto,
            )
            .unwrap();
            app.render().unwrap().clone()
        };
        let (cpu_frame, gpu_frame) = (render(limner::cpu_app(160, 160).unwrap()), render(gpu));
        common::gpu::assert_within(
            &format!("Mesh_PrimitiveMode_{n:02}"),
            &cpu_frame,
            &gpu_frame,
            // Lines and points differ where lavapipe's line rasterization does (one endpoint
            // pixel, pixel-corner crossings: tests/lines.rs holds both to exactly that); framed
            // to 90 % of the frame, the strips and loops of modes 1-3 make up to ~0.6 %.
            &Tolerance::pixels_over(3, 0.01),
        );
    }
}

#[test]
fn sparse_substitutions_reach_the_mesh() {
    // SimpleSparseAccessor's POSITION accessor takes three vertices from its sparse part; the
    // accessor's min/max (written by the file's author) describe the substituted data, so
    // the mesh's bounds must equal them (without the substitutions the top would be lower).
    let path = model_file("SimpleSparseAccessor");
    let json: serde_json::Value = serde_json::from_slice(&std::fs::read(&path).unwrap()).unwrap();
    let accessor = json["accessors"]
        .as_array()
        .unwrap()
        .iter()
        .find(|a| a.get("sparse").is_some())
        .unwrap();
    let v = |k: &str| -> Vec3 {
        let a: Vec<f32> = accessor[k]
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap() as f32)
            .collect();
        Vec3::new(a[0], a[1], a[2])
    };
    let mut app = limner::cpu_app(8, 8).unwrap();
    GltfFile::open(&path)
        .unwrap()
        .spawn(&mut app, &SpawnOptions::default())
        .unwrap();
    let meshes = app.world().resource::<Assets<Mesh>>();
    let (_, mesh) = meshes.iter().next().unwrap();
    let aabb = mesh.aabb().unwrap();
    assert!(
        (aabb.min - v("min")).abs().max_element() < 1e-5,
        "{:?}",
        aabb
    );
    assert!(
        (aabb.max - v("max")).abs().max_element() < 1e-5,
        "{:?}",
        aabb
    );
}

#[test]
fn all_animations_play_at_once_and_blend_by_weight() {
    let path = asset("Fox/glTF/Fox.gltf");
    let mut app = limner::cpu_app(32, 32).unwrap();
    let options = SpawnOptions {
        all_animations: true,
        ..SpawnOptions::default()
    };
    let (scene, _) = importer::load(&mut app, &path, &options, CameraChoice::Auto).unwrap();
    assert_eq!(scene.animations.len(), 3);
    assert_eq!(scene.players.len(), 3);
    assert_eq!(scene.player, Some(scene.root));
    for (player, clip) in scene.players.iter().zip(&scene.animations) {
        assert_eq!(
            app.world().get::<AnimationPlayer>(*player).unwrap().clip,
            *clip
        );
    }
    // Survey and Walk at weight ½ each (the weights are normalized), Run left out.
    for (player, weight) in scene.players.iter().zip([3.0, 3.0, 0.0]) {
        app.world_mut()
            .get_mut::<AnimationPlayer>(*player)
            .unwrap()
            .weight = weight;
    }
    app.update(0.7).unwrap();
    app.render().unwrap();
    let clips = app.world().resource::<Assets<AnimationClip>>();
    let values = |i: usize| {
        let clip = clips.get(scene.animations[i]).unwrap();
        let t = app
            .world()
            .get::<AnimationPlayer>(scene.players[i])
            .unwrap()
            .local_time(0.7, clip.duration());
        clip.channels
            .iter()
            .map(move |c| (c.target, c.sample(t).unwrap()))
            .collect::<Vec<_>>()
    };
    use limner::engine::ChannelValue::{Rotation, Scale, Translation};
    let (survey, walk) = (values(0), values(1));
    let mut checked = 0;
    for (target, a) in &survey {
        for (_, b) in walk
            .iter()
            .filter(|(t, b)| t == target && std::mem::discriminant(a) == std::mem::discriminant(b))
        {
            let tr = app.world().get::<Transform>(*target).unwrap();
            match (a, b) {
                (Translation(a), Translation(b)) => {
                    assert!(tr.translation.distance((*a + *b) / 2.0) < 1e-4)
                }
                (Scale(a), Scale(b)) => assert!(tr.scale.distance((*a + *b) / 2.0) < 1e-5),
                (Rotation(a), Rotation(b)) => {
                    let half = a.slerp(*b, 0.5);
                    assert!(
                        tr.rotation.dot(half).abs() > 1.0 - 1e-6,
                        "{} vs {half}",
                        tr.rotation
                    );
                }
                _ => unreachable!("same kind"),
            }
            checked += 1;
        }
    }
    assert!(checked > 10, "{checked} shared properties");
}

/// A one-triangle glTF file whose mesh has one morph target (every vertex +1 in z),
/// default weight 0.5, and an animation of that weight from 0 at t = 0 to 1 at t = 1.
fn morph_file() -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("gltf_morph");
    std::fs::create_dir_all(&dir).unwrap();
    let floats: [f32; 22] = [
        0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0, // positions
        0.0, 0.0, 1.0, 0.0, 0.0, 1.0, 0.0, 0.0, 1.0, // target offsets
        0.0, 1.0, // times
        0.0, 1.0, // weights
    ];
    let bytes: Vec<u8> = floats.iter().flat_map(|f| f.to_le_bytes()).collect();
    std::fs::write(dir.join("morph.bin"), &bytes).unwrap();
    let view = |offset: usize, len: usize| serde_json::json!({"buffer": 0, "byteOffset": offset, "byteLength": len});
    let json = serde_json::json!({
        "asset": {"version": "2.0"},
        "buffers": [{"uri": "morph.bin", "byteLength": bytes.len()}],
        "bufferViews": [view(0, 36), view(36, 36), view(72, 8), view(80, 8)],
        "accessors": [
            {"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3", "min": [0.0, 0.0, 0.0], "max": [1.0, 1.0, 0.0]},
            {"bufferView": 1, "componentType": 5126, "count": 3, "type": "VEC3", "min": [0.0, 0.0, 1.0], "max": [0.0, 0.0, 1.0]},
            {"bufferView": 2, "componentType": 5126, "count": 2, "type": "SCALAR", "min": [0.0], "max": [1.0]},
            {"bufferView": 3, "componentType": 5126, "count": 2, "type": "SCALAR"}
        ],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "targets": [{"POSITION": 1}]}], "weights": [0.5]}],
        "nodes": [{"mesh": 0}],
        "scenes": [{"nodes": [0]}],
        "scene": 0,
        "animations": [{
            "samplers": [{"input": 2, "output": 3, "interpolation": "LINEAR"}],
            "channels": [{"sampler": 0, "target": {"node": 0, "path": "weights"}}]
        }]
    });
    let path = dir.join("morph.gltf");
    std::fs::write(&path, serde_json::to_vec_pretty(&json).unwrap()).unwrap();
    path
}

/// The z of every drawn vertex of the morph file's triangle at time `t`.
fn morph_z(animation: Option<usize>, t: f32) -> Vec<f32> {
    let mut app = limner::cpu_app(16, 16).unwrap();
    let options = SpawnOptions {
        animation,
        ..SpawnOptions::default()
    };
    let (scene, _) = importer::load(&mut app, morph_file(), &options, CameraChoice::Auto).unwrap();
    app.update(t).unwrap();
    app.render().unwrap();
    let primitive = app.world().get::<Children>(scene.nodes[&0]).unwrap()[0];
    let handle = app.world().get::<Mesh3d>(primitive).unwrap().0;
    let meshes = app.world().resource::<Assets<Mesh>>();
    meshes
        .get(handle)
        .unwrap()
        .positions()
        .iter()
        .map(|p| p.z)
        .collect()
}

#[test]
fn gltf_morph_targets_use_default_and_animated_weights() {
    assert_eq!(
        morph_z(None, 0.0),
        vec![0.5; 3],
        "the mesh's default weight"
    );
    assert_eq!(morph_z(Some(0), 0.25), vec![0.25; 3], "the animated weight");
    assert_eq!(morph_z(Some(0), 1.75), vec![0.75; 3], "looping");
}
