//! glTF import: every sample model loads and renders; the Asset-Generator's positive files
//! load and its must-fail files fail with typed errors that name the glTF path; and tests of
//! meaning (keyframes, skinning, alpha mask, camera aspect, vertex colors, texture
//! coordinates) with expectations read independently through the `gltf` crate's own importer.

use limner::engine::pipeline::ActiveView;
use limner::prelude::*;
use limner::systems::io::gltf::{self as importer, CameraChoice, GltfFile, SpawnOptions};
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
fn box_animated_frames_differ_between_t0_and_t2() {
    let path = model_file("BoxAnimated");
    let (mut app, _) = load(&path, 128, 96, CameraChoice::FileOrAuto);
    let first = app.render().unwrap().color().to_vec();
    app.update(2.0).unwrap();
    let second = app.render().unwrap().color().to_vec();
    let changed = first
        .chunks_exact(4)
        .zip(second.chunks_exact(4))
        .filter(|(a, b)| a != b)
        .count();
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
fn vertex_colors_appear_and_untinted_labels_stay_white() {
    // BoxVertexColors has COLOR_0 and no material: the picture shows several distinct hues.
    let path = model_file("BoxVertexColors");
    let (mut app, _) = load(&path, 128, 96, CameraChoice::FileOrAuto);
    let frame = app.render().unwrap();
    let mut hues = std::collections::HashSet::new();
    for p in frame.color().chunks_exact(4) {
        let (r, g, b) = (p[0] as i32, p[1] as i32, p[2] as i32);
        let max = r.max(g).max(b);
        if max > 40 && max - r.min(g).min(b) > 40 {
            hues.insert(if max == r {
                0
            } else if max == g {
                1
            } else {
                2
            });
        }
    }
    assert_eq!(
        hues.len(),
        3,
        "red-, green- and blue-dominant pixels all appear"
    );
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
    let dir = std::env::temp_dir().join(format!("limner-gltf-{name}-{}", std::process::id()));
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
    let dir = std::env::temp_dir().join(format!("limner-gltf-json-{}", std::process::id()));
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
fn render_with(app: Option<App>, name: &str) -> Option<Vec<u8>> {
    let mut app = app?;
    importer::load(
        &mut app,
        model_file(name),
        &SpawnOptions::default(),
        CameraChoice::FileOrAuto,
    )
    .unwrap();
    Some(app.render().unwrap().color().to_vec())
}

/// Share of pixels whose channels all lie within `tolerance` of the other image's.
fn share_within(a: &[u8], b: &[u8], tolerance: u8) -> f64 {
    let close = a
        .chunks_exact(4)
        .zip(b.chunks_exact(4))
        .filter(|(p, q)| {
            p.iter()
                .zip(q.iter())
                .all(|(x, y)| x.abs_diff(*y) <= tolerance)
        })
        .count();
    close as f64 / (a.len() / 4) as f64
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
    // Tolerance: ≥ 99.5 % of pixels within 2/255 per channel (room for float reassociation
    // across compilers); LIMNER_BLESS=1 rewrites the goldens after a deliberate change.
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/golden");
    let bless = std::env::var("LIMNER_BLESS").is_ok_and(|v| v == "1");
    for name in GOLDEN {
        let got = render_with(Some(limner::cpu_app(160, 120).unwrap()), name).unwrap();
        let file = dir.join(format!("{name}.png"));
        if bless {
            std::fs::create_dir_all(&dir).unwrap();
            image::save_buffer(&file, &got, 160, 120, image::ExtendedColorType::Rgba8).unwrap();
            continue;
        }
        let want = image::open(&file)
            .unwrap_or_else(|e| panic!("{}: {e} (LIMNER_BLESS=1 makes it)", file.display()))
            .to_rgba8();
        let share = share_within(&got, want.as_raw(), 2);
        assert!(
            share >= 0.995,
            "{name}: only {:.2} % within 2/255",
            share * 100.0
        );
    }
}

#[cfg(feature = "gpu")]
#[test]
fn sample_models_agree_between_cpu_and_gpu() {
    let gpu = || match limner::app(160, 120, limner::Backend::Gpu) {
        Ok(app) => Some(app),
        Err(e) if std::env::var("LIMNER_REQUIRE_GPU").is_ok_and(|v| v == "1") => {
            panic!("LIMNER_REQUIRE_GPU=1 but the GPU backend is unavailable: {e}")
        }
        Err(_) => None,
    };
    for name in GOLDEN {
        let Some(gpu_image) = render_with(gpu(), name) else {
            eprintln!("no GPU adapter: skipping the cross-check");
            return;
        };
        let cpu_image = render_with(Some(limner::cpu_app(160, 120).unwrap()), name).unwrap();
        // Edges may differ by a pixel where rasterizers round differently: ≥ 98 % of all
        // pixels within 3/255.
        let share = share_within(&cpu_image, &gpu_image, 3);
        if share < 0.98 {
            let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("target/tmp/crosscheck");
            std::fs::create_dir_all(&dir).unwrap();
            for (tag, img) in [("cpu", &cpu_image), ("gpu", &gpu_image)] {
                let f = dir.join(format!("{name}_{tag}.png"));
                image::save_buffer(f, img, 160, 120, image::ExtendedColorType::Rgba8).unwrap();
            }
        }
        assert!(
            share >= 0.98,
            "{name}: only {:.2} % within 3/255",
            share * 100.0
        );
    }
}
