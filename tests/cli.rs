//! The `limner` binary's `bench` and `demo` commands.

use std::process::Command;

fn limner(args: &[&str]) -> (bool, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_limner"))
        .args(args)
        .output()
        .unwrap();
    (
        out.status.success(),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn bench_prints_one_line_in_the_agreed_format() {
    let (ok, stdout, stderr) = limner(&[
        "bench",
        "spheres",
        "--triangles",
        "10000",
        "--size",
        "96x54",
        "--frames",
        "5",
        "--warmup",
        "1",
        "--threads",
        "2",
    ]);
    assert!(ok, "{stderr}");
    let line = stdout.trim();
    let fields: Vec<(&str, &str)> = line
        .split(' ')
        .map(|f| f.split_once('=').unwrap())
        .collect();
    let keys: Vec<&str> = fields.iter().map(|f| f.0).collect();
    assert_eq!(
        keys,
        ["backend", "tris", "size", "ms_per_frame_median", "ms_p95"],
        "{line}"
    );
    assert_eq!(fields[0].1, "limner-cpu");
    assert_eq!(fields[1].1, "10000"); // seg 10: 100 spheres of 10² triangles
    assert_eq!(fields[2].1, "96x54");
    let median: f64 = fields[3].1.parse().unwrap();
    let p95: f64 = fields[4].1.parse().unwrap();
    assert!(median > 0.0 && p95 >= median, "{line}");
    assert_eq!(
        fields[3].1.split('.').nth(1).map(str::len),
        Some(2),
        "two decimals: {line}"
    );

    let (ok, _, stderr) = limner(&["bench", "teapot"]);
    assert!(!ok && stderr.contains("spheres"), "{stderr}");
    let (ok, _, stderr) = limner(&["bench", "spheres", "--size", "0x10", "--frames", "1"]);
    assert!(!ok && stderr.contains("0x10"), "{stderr}");
}

#[test]
fn demo_writes_a_png() {
    let path = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("demo.png");
    let (ok, stdout, stderr) = limner(&[
        "demo",
        "-o",
        path.to_str().unwrap(),
        "--size",
        "80x60",
        "--time",
        "0.5",
    ]);
    assert!(ok, "{stderr}");
    assert!(stdout.contains("wrote"));
    let img = image::open(&path).unwrap();
    assert_eq!((img.width(), img.height()), (80, 60));
}

fn model(rel: &str) -> String {
    format!("{}/tests/assets/gltf/{rel}", env!("CARGO_MANIFEST_DIR"))
}

#[test]
fn render_writes_a_png_of_a_gltf_file() {
    let out = std::path::Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join(format!("limner-cli-duck-{}.png", std::process::id()));
    let (ok, stdout, stderr) = limner(&[
        "render",
        &model("Duck/glTF/Duck.gltf"),
        "-o",
        out.to_str().unwrap(),
        "--size",
        "160x90",
    ]);
    assert!(ok, "{stderr}");
    assert!(stdout.contains("wrote"), "{stdout}");
    let img = image::open(&out).unwrap().to_rgba8();
    assert_eq!(img.dimensions(), (160, 90));
    // The duck is yellow: many pixels with red and green well above blue.
    let yellow = img
        .pixels()
        .filter(|p| p[0] > 120 && p[1] > 100 && p[2] < 60)
        .count();
    assert!(yellow > 200, "{yellow} yellow pixels");
}

#[test]
fn render_frames_writes_a_gif_and_a_directory() {
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join(format!("limner-cli-anim-{}", std::process::id()));
    let gif = dir.with_extension("gif");
    for out in [&gif, &dir] {
        let (ok, _, stderr) = limner(&[
            "render",
            &model("BoxAnimated/glTF/BoxAnimated.gltf"),
            "-o",
            out.to_str().unwrap(),
            "--size",
            "64x48",
            "--frames",
            "4",
            "--fps",
            "2",
        ]);
        assert!(ok, "{stderr}");
    }
    let decoder = image::codecs::gif::GifDecoder::new(std::io::BufReader::new(
        std::fs::File::open(&gif).unwrap(),
    ))
    .unwrap();
    use image::AnimationDecoder;
    assert_eq!(decoder.into_frames().count(), 4);
    for i in 0..4 {
        assert!(dir.join(format!("frame_{i:06}.png")).exists());
    }
}

#[test]
fn info_prints_the_scene_contents() {
    let (ok, stdout, stderr) =
        limner(&["info", &model("CesiumMilkTruck/glTF/CesiumMilkTruck.gltf")]);
    assert!(ok, "{stderr}");
    for needle in [
        "triangles in the default scene: 3624",
        "materials: 4",
        "animations: 1",
    ] {
        assert!(stdout.contains(needle), "{needle} missing from:\n{stdout}");
    }
}

#[test]
fn render_reports_a_broken_file_with_its_path_and_fails() {
    let (ok, _, stderr) = limner(&["render", "/nonexistent/scene.glb", "-o", "/tmp/x.png"]);
    assert!(!ok);
    assert!(
        stderr.contains("/nonexistent/scene.glb") && stderr.contains("cannot read"),
        "{stderr}"
    );
}

#[test]
fn profile_accepts_a_gltf_file() {
    let (ok, stdout, stderr) = limner(&[
        "profile",
        &model("Fox/glTF/Fox.gltf"),
        "--frames",
        "3",
        "--size",
        "64x48",
    ]);
    assert!(ok, "{stderr}");
    assert!(
        stdout.contains("Fox.gltf") && stdout.contains("shade_pixels"),
        "{stdout}"
    );
}

#[test]
fn render_picks_the_camera() {
    let out = std::path::Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join(format!("limner-cli-cam-{}.png", std::process::id()));
    let duck = model("Duck/glTF/Duck.gltf");
    let args = |camera: &'static str| {
        vec![
            "render".to_owned(),
            duck.clone(),
            "-o".into(),
            out.to_str().unwrap().into(),
            "--size".into(),
            "64x36".into(),
            "--camera".into(),
            camera.into(),
        ]
    };
    let run = |a: Vec<String>| limner(&a.iter().map(String::as_str).collect::<Vec<_>>());
    let (ok, _, stderr) = run(args("0"));
    assert!(ok, "{stderr}");
    let file_camera = image::open(&out).unwrap().to_rgba8();
    let (ok, _, stderr) = run(args("auto"));
    assert!(ok, "{stderr}");
    assert_ne!(image::open(&out).unwrap().to_rgba8(), file_camera);
    let (ok, _, stderr) = run(args("7"));
    assert!(!ok && stderr.contains("camera"), "{stderr}");
}

/// `limner diff`'s exit status and output.
fn diff(args: &[&str]) -> (Option<i32>, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_limner"))
        .arg("diff")
        .args(args)
        .output()
        .unwrap();
    let text =
        String::from_utf8_lossy(&out.stdout).into_owned() + &String::from_utf8_lossy(&out.stderr);
    (out.status.code(), text)
}

#[test]
fn diff_exit_codes_and_metrics_on_known_pairs() {
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("cli_diff");
    std::fs::create_dir_all(&dir).unwrap();
    // 4 of 16 pixels differ: one by 10 in red, three by 3 in blue.
    let a = image::RgbaImage::from_pixel(4, 4, image::Rgba([50, 60, 70, 255]));
    let mut b = a.clone();
    b.get_pixel_mut(0, 0).0[0] = 60;
    for x in 1..4 {
        b.get_pixel_mut(x, 2).0[2] = 73;
    }
    let (pa, pb) = (dir.join("a.png"), dir.join("b.png"));
    a.save(&pa).unwrap();
    b.save(&pb).unwrap();
    let (pa, pb) = (pa.to_str().unwrap(), pb.to_str().unwrap());
    let (code, out) = diff(&[pa, pa]);
    assert_eq!(code, Some(0), "{out}");
    assert!(
        out.contains("max_channel=0") && out.contains("over_0=0 "),
        "{out}"
    );
    let (code, out) = diff(&[pa, pb]);
    assert_eq!(code, Some(1), "{out}");
    assert!(
        out.contains("max_channel=10") && out.contains("over_0=4 (25.0000 %)"),
        "{out}"
    );
    assert!(
        out.contains("over_2=4 ") && out.contains("over_4=1 "),
        "{out}"
    );
    assert!(out.contains("flip_mean="), "{out}");
    assert_eq!(diff(&[pa, pb, "--tolerance", "max_channel:10"]).0, Some(0));
    assert_eq!(diff(&[pa, pb, "--tolerance", "max_channel:9"]).0, Some(1));
    assert_eq!(
        diff(&[pa, pb, "--tolerance", "pixels_over:3:0.0625"]).0,
        Some(0)
    );
    assert_eq!(
        diff(&[pa, pb, "--tolerance", "pixels_over:2:0.0625"]).0,
        Some(1)
    );
    let out_png = dir.join("d.png");
    let (code, out) = diff(&[pa, pb, "-o", out_png.to_str().unwrap()]);
    assert_eq!(code, Some(1), "{out}");
    let d = image::open(&out_png).unwrap().to_rgba8();
    assert_eq!(d.get_pixel(3, 3).0, [0, 0, 0, 255]);
    assert_ne!(d.get_pixel(0, 0).0, [0, 0, 0, 255]);
    // Unreadable input, a size mismatch or a bad tolerance: 2.
    let missing = dir.join("missing.png");
    assert_eq!(diff(&[pa, missing.to_str().unwrap()]).0, Some(2));
    std::fs::write(dir.join("junk.png"), b"not a png").unwrap();
    assert_eq!(
        diff(&[dir.join("junk.png").to_str().unwrap(), pa]).0,
        Some(2)
    );
    let small = dir.join("small.png");
    image::RgbaImage::new(2, 2).save(&small).unwrap();
    assert_eq!(diff(&[pa, small.to_str().unwrap()]).0, Some(2));
    assert_eq!(diff(&[pa, pb, "--tolerance", "roughly"]).0, Some(2));
}

#[test]
fn render_plays_all_animations_or_refuses_a_bad_choice() {
    let fox = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/assets/gltf/Fox/glTF/Fox.gltf"
    );
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("cli_animation_all");
    std::fs::create_dir_all(&dir).unwrap();
    let out = dir.join("fox.png");
    let args = ["render", fox, "--size", "48x32", "--time", "0.5", "-o"];
    let (ok, _, stderr) =
        limner(&[&args[..], &[out.to_str().unwrap(), "--animation", "all"]].concat());
    assert!(ok, "{stderr}");
    assert_eq!(image::open(&out).unwrap().width(), 48);
    let (ok, _, stderr) =
        limner(&[&args[..], &[out.to_str().unwrap(), "--animation", "most"]].concat());
    assert!(!ok && stderr.contains("`all`"), "{stderr}");
}

/// `render --shadows` turns shadows on for the file's lights (here the Box sample has none:
/// the default key light casts them), darkening part of the picture; a bad map size is a
/// typed error naming the setting.
#[test]
fn render_with_shadows_darkens_the_picture_and_checks_the_map_size() {
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join(format!("limner-cli-shadows-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/assets/gltf/Fox/glTF/Fox.gltf"
    );
    let plain = dir.join("plain.png");
    let shadowed = dir.join("shadowed.png");
    for (out, extra) in [
        (&plain, &[][..]),
        (&shadowed, &["--shadows", "--shadow-size", "512"][..]),
    ] {
        let mut args = vec![
            "render",
            file,
            "-o",
            out.to_str().unwrap(),
            "--size",
            "160x120",
        ];
        args.extend_from_slice(extra);
        let (ok, _, stderr) = limner(&args);
        assert!(ok, "{stderr}");
    }
    let luma = |path: &std::path::Path| -> u64 {
        let img = image::open(path).unwrap().to_rgba8();
        img.pixels()
            .map(|p| u64::from(p[0]) + u64::from(p[1]) + u64::from(p[2]))
            .sum()
    };
    let (a, b) = (luma(&plain), luma(&shadowed));
    assert!(b < a, "the fox shadows itself: {b} < {a}");
    let (ok, _, stderr) = limner(&[
        "render",
        file,
        "-o",
        shadowed.to_str().unwrap(),
        "--shadows",
        "--shadow-size",
        "8",
    ]);
    assert!(!ok && stderr.contains("shadows.map_size"), "{stderr}");
    std::fs::remove_dir_all(&dir).ok();
}

/// `render --tonemap NAME --exposure EV` changes the picture, is recorded in the farm's
/// manifests (so `assemble --check` re-renders the same bytes) and refuses unknown names
/// and absurd exposures with a typed error.
#[test]
fn render_tone_maps_records_it_for_assemble_and_checks_the_flags() {
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join(format!("limner-cli-tone-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let plain = dir.join("plain.png");
    let mapped = dir.join("mapped.png");
    for (out, extra) in [
        (&plain, &[][..]),
        (&mapped, &["--tonemap", "aces", "--exposure", "-1.5"][..]),
    ] {
        let mut args = vec![
            "render",
            "--scene",
            "spinning_cube",
            "-o",
            out.to_str().unwrap(),
            "--size",
            "64x48",
        ];
        args.extend_from_slice(extra);
        let (ok, _, stderr) = limner(&args);
        assert!(ok, "{stderr}");
    }
    let bytes = |p: &std::path::Path| image::open(p).unwrap().to_rgba8().into_raw();
    assert_ne!(bytes(&plain), bytes(&mapped));

    let frames = dir.join("frames");
    let frames_arg = format!("{}/", frames.display());
    let (ok, _, stderr) = limner(&[
        "render",
        "--scene",
        "spinning_cube",
        "-o",
        &frames_arg,
        "--size",
        "32x24",
        "--frames",
        "3",
        "--tonemap",
        "neutral",
        "--exposure",
        "0.5",
    ]);
    assert!(ok, "{stderr}");
    let manifest: String = std::fs::read_dir(&frames)
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| e.path().extension().is_some_and(|x| x == "json"))
        .map(|e| std::fs::read_to_string(e.path()).unwrap())
        .collect();
    assert!(
        manifest.contains("\"tonemap\"") && manifest.contains("neutral"),
        "{manifest}"
    );
    let (ok, stdout, stderr) = limner(&["assemble", frames.to_str().unwrap(), "--check"]);
    assert!(ok, "{stdout}{stderr}");

    let out = dir.join("bad.png");
    let out = out.to_str().unwrap();
    let (ok, _, stderr) = limner(&[
        "render",
        "--scene",
        "spinning_cube",
        "-o",
        out,
        "--tonemap",
        "filmic",
    ]);
    assert!(!ok && stderr.contains("filmic"), "{stderr}");
    let (ok, _, stderr) = limner(&[
        "render",
        "--scene",
        "spinning_cube",
        "-o",
        out,
        "--exposure",
        "100",
    ]);
    assert!(!ok && stderr.contains("exposure"), "{stderr}");
    std::fs::remove_dir_all(&dir).ok();
}
