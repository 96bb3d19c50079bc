//! `limner render --frames A..B --shard I/N -o DIR/` and `limner assemble`: shards cover the
//! range once, the scheduler's environment picks the shard, frames are written atomically
//! and resumed, manifests record them, and `assemble` finds missing, duplicate and
//! tampered frames. Farm frames must be byte-identical to one process's.

use sha2::{Digest, Sha256};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

/// The scheduler variables a farm task reads; removed from every run unless a test sets
/// them, so that running the tests inside a Slurm job changes nothing.
const SCHEDULER_VARS: [&str; 5] = [
    "SLURM_ARRAY_TASK_ID",
    "SLURM_ARRAY_TASK_COUNT",
    "SLURM_ARRAY_TASK_MIN",
    "SLURM_ARRAY_TASK_MAX",
    "JOB_COMPLETION_INDEX",
];

fn command(args: &[&str], env: &[(&str, &str)]) -> Command {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_limner"));
    cmd.args(args);
    for var in SCHEDULER_VARS {
        cmd.env_remove(var);
    }
    for (k, v) in env {
        cmd.env(k, v);
    }
    cmd
}

fn limner_env(args: &[&str], env: &[(&str, &str)]) -> (bool, String, String) {
    let out = command(args, env).output().unwrap();
    (
        out.status.success(),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

fn limner(args: &[&str]) -> (bool, String, String) {
    limner_env(args, &[])
}

/// A fresh directory under the target's temporary directory.
fn fresh_dir(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join("farm")
        .join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

fn model(rel: &str) -> String {
    format!("{}/tests/assets/gltf/{rel}", env!("CARGO_MANIFEST_DIR"))
}

/// The `frame_*.png` files of `dir`, by name.
fn frame_files(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .filter(|n| n.starts_with("frame_") && n.ends_with(".png"))
        .collect();
    names.sort();
    names
}

/// SHA-256 of width, height (u32 little-endian) and the RGBA8 pixels, computed here
/// independently of limner's own function.
fn pixel_hash(path: &Path) -> String {
    let img = image::open(path).unwrap().to_rgba8();
    let mut h = Sha256::new();
    h.update(img.width().to_le_bytes());
    h.update(img.height().to_le_bytes());
    h.update(img.as_raw());
    h.finalize().iter().map(|b| format!("{b:02x}")).collect()
}

fn manifest(dir: &Path, index: u32) -> serde_json::Value {
    let text = std::fs::read_to_string(dir.join(format!("manifest-{index}.json"))).unwrap();
    serde_json::from_str(&text).unwrap()
}

fn cube_args<'a>(frames: &'a str, size: &'a str, out: &'a Path) -> Vec<&'a str> {
    vec![
        "render",
        "--scene",
        "spinning_cube",
        "--frames",
        frames,
        "--size",
        size,
        "-o",
        s(out),
    ]
}

fn with<'a>(mut args: Vec<&'a str>, more: &[&'a str]) -> Vec<&'a str> {
    args.extend_from_slice(more);
    args
}

/// Asserts that `a` and `b` hold the same frame files with the same bytes.
fn assert_same_frames(a: &Path, b: &Path, expected: usize) {
    let (fa, fb) = (frame_files(a), frame_files(b));
    assert_eq!(fa.len(), expected, "{}", a.display());
    assert_eq!(fa, fb);
    for name in &fa {
        assert!(
            std::fs::read(a.join(name)).unwrap() == std::fs::read(b.join(name)).unwrap(),
            "{name} differs between {} and {}",
            a.display(),
            b.display()
        );
    }
}

#[test]
fn shards_from_options_and_schedulers_are_byte_identical_to_one_process() {
    // Three scenes, three ways of moving to a shard's first frame: the spinning cube
    // replays (its Spin integrates time steps), the glTF animation seeks by elapsed time,
    // the spheres camera by frame number.
    let fox = model("Fox/glTF/Fox.gltf");
    // The cube at 640x480: at much smaller sizes, skipping the replay happens to give the
    // same pixels (at this size 3 of the 13 frames after shard 0 differ without it).
    let scenes: [(&str, Vec<&str>, &str); 3] = [
        ("cube", vec!["--scene", "spinning_cube"], "640x480"),
        ("fox", vec![fox.as_str()], "64x48"),
        (
            "spheres",
            vec!["--scene", "spheres", "--triangles", "2000"],
            "64x48",
        ),
    ];
    for (name, scene, size) in scenes {
        let one = fresh_dir(&format!("ident-{name}-one"));
        let farm = fresh_dir(&format!("ident-{name}-farm"));
        let base = |out: &Path| -> Vec<String> {
            let mut a: Vec<String> = vec!["render".into()];
            a.extend(scene.iter().map(|s| s.to_string()));
            a.extend(
                [
                    "--frames",
                    "3..20",
                    "--fps",
                    "12",
                    "--size",
                    size,
                    "-o",
                    s(out),
                ]
                .map(String::from),
            );
            a
        };
        let run = |a: Vec<String>, more: &[&str], env: &[(&str, &str)]| {
            let mut a = a;
            a.extend(more.iter().map(|s| s.to_string()));
            let (ok, stdout, stderr) =
                limner_env(&a.iter().map(String::as_str).collect::<Vec<_>>(), env);
            assert!(ok, "{name}: {stderr}");
            stdout
        };
        let stdout = run(base(&one), &["--threads", "2"], &[]);
        assert!(stdout.contains("17 rendered, 0 reused"), "{stdout}");
        // Shard 0 of 4 by option, 1 by a Slurm array (ids 1..=4), 2 by Kubernetes, 3 by
        // option: each task on one thread.
        let out = run(base(&farm), &["--shard", "0/4", "--threads", "1"], &[]);
        assert!(
            out.contains("shard 0/4 (from --shard") && out.contains("frames 3..7"),
            "{out}"
        );
        let slurm = [
            ("SLURM_ARRAY_TASK_ID", "2"),
            ("SLURM_ARRAY_TASK_MIN", "1"),
            ("SLURM_ARRAY_TASK_MAX", "4"),
            ("SLURM_ARRAY_TASK_COUNT", "4"),
        ];
        let out = run(base(&farm), &["--threads", "1"], &slurm);
        assert!(
            out.contains("shard 1/4 (from SLURM_ARRAY_TASK_ID") && out.contains("frames 7..11"),
            "{out}"
        );
        let k8s = [("JOB_COMPLETION_INDEX", "2")];
        let out = run(base(&farm), &["--shards", "4", "--threads", "1"], &k8s);
        assert!(
            out.contains("shard 2/4 (from JOB_COMPLETION_INDEX") && out.contains("frames 11..15"),
            "{out}"
        );
        run(base(&farm), &["--shard", "3/4", "--threads", "1"], &[]);
        assert_same_frames(&one, &farm, 17);
        // The frames are not all alike (the animation moves).
        let hashes: std::collections::BTreeSet<String> = frame_files(&one)
            .iter()
            .map(|f| pixel_hash(&one.join(f)))
            .collect();
        assert!(
            hashes.len() > 10,
            "{name}: only {} distinct frames",
            hashes.len()
        );
    }
}

#[test]
fn a_single_png_and_a_gif_show_the_frames_of_the_directory() {
    let dir = fresh_dir("single");
    let (ok, _, stderr) = limner(&with(cube_args("6", "48x32", &dir.join("frames")), &[]));
    assert!(ok, "{stderr}");
    let png = dir.join("five.png");
    let (ok, _, stderr) = limner(&cube_args("5..6", "48x32", &png));
    assert!(ok, "{stderr}");
    assert_eq!(
        pixel_hash(&png),
        pixel_hash(&dir.join("frames").join("frame_000005.png"))
    );
    let gif = dir.join("anim.gif");
    let (ok, _, stderr) = limner(&cube_args("2..=5", "48x32", &gif));
    assert!(ok, "{stderr}");
    use image::AnimationDecoder;
    let decoder = image::codecs::gif::GifDecoder::new(std::io::BufReader::new(
        std::fs::File::open(&gif).unwrap(),
    ))
    .unwrap();
    assert_eq!(decoder.into_frames().count(), 4);
}

#[test]
fn more_shards_than_frames_leave_some_empty_and_assemble_the_rest() {
    let dir = fresh_dir("many-shards");
    let mut sizes = Vec::new();
    for i in 0..8 {
        let shard = format!("{i}/8");
        let (ok, stdout, stderr) = limner(&with(
            cube_args("0..3", "32x24", &dir),
            &["--shard", &shard],
        ));
        assert!(ok, "{stderr}");
        sizes.push(manifest(&dir, i)["frames"].as_array().unwrap().len());
        if sizes[i as usize] == 0 {
            assert!(stdout.contains("frames none of 0..3"), "{stdout}");
        }
    }
    assert_eq!(sizes.iter().sum::<usize>(), 3);
    assert_eq!(sizes.iter().filter(|&&n| n == 0).count(), 5);
    let (ok, stdout, stderr) = limner(&["assemble", s(&dir), "--check", "--sample", "3"]);
    assert!(ok, "{stdout}{stderr}");
    assert!(
        stdout.contains("verdict: OK (3 of 3 frames present"),
        "{stdout}"
    );
}

#[test]
fn the_manifest_records_frames_pixel_hashes_times_version_and_settings() {
    let dir = fresh_dir("manifest");
    let duck = model("Duck/glTF/Duck.gltf");
    let (ok, _, stderr) = limner(&[
        "render",
        &duck,
        "--frames",
        "0..6",
        "--shard",
        "1/2",
        "--size",
        "40x30",
        "--camera",
        "auto",
        "--fps",
        "10",
        "--time",
        "0.5",
        "-o",
        s(&dir),
    ]);
    assert!(ok, "{stderr}");
    assert_eq!(
        frame_files(&dir),
        ["frame_000003.png", "frame_000004.png", "frame_000005.png"]
    );
    assert!(!dir.join("manifest-0.json").exists());
    let m = manifest(&dir, 1);
    assert_eq!(m["format"], "limner-farm-manifest/1");
    assert_eq!(m["limner_version"], env!("CARGO_PKG_VERSION"));
    assert_eq!(m["shard"], serde_json::json!({"index": 1, "count": 2}));
    assert_eq!(m["split"], "contiguous");
    assert_eq!(m["complete"], true);
    let settings = &m["settings"];
    assert_eq!(settings["width"], 40);
    assert_eq!(settings["height"], 30);
    assert_eq!(settings["fps"], 10.0);
    assert_eq!(settings["time"], 0.5);
    assert_eq!(settings["backend"], "cpu");
    assert_eq!(
        settings["frames"],
        serde_json::json!({"start": 0, "end": 6})
    );
    let file = &settings["source"]["file"];
    assert_eq!(file["camera"], "auto");
    let path = file["path"].as_str().unwrap();
    assert!(
        Path::new(path).is_absolute() && path.ends_with("Duck.gltf"),
        "{path}"
    );
    let frames = m["frames"].as_array().unwrap();
    assert_eq!(frames.len(), 3);
    for (entry, number) in frames.iter().zip(3..) {
        assert_eq!(entry["frame"], number);
        let name = format!("frame_{number:06}.png");
        assert_eq!(entry["file"], name.as_str());
        assert_eq!(entry["sha256"], pixel_hash(&dir.join(&name)).as_str());
        assert!(entry["render_ms"].as_f64().unwrap() > 0.0);
        assert!(entry["write_ms"].as_f64().unwrap() >= 0.0);
        assert_eq!(entry["reused"], false);
    }
    assert_eq!(m["failed"], serde_json::json!([]));
}

#[test]
fn resume_redoes_only_missing_or_broken_frames() {
    let reference = fresh_dir("resume-reference");
    let dir = fresh_dir("resume");
    fn args(out: &Path) -> Vec<&str> {
        with(cube_args("0..10", "48x36", out), &["--shard", "0/1"])
    }
    let (ok, _, stderr) = limner(&args(&reference));
    assert!(ok, "{stderr}");
    let (ok, _, stderr) = limner(&args(&dir));
    assert!(ok, "{stderr}");
    // Frame 2 gone, frame 4 truncated (what a non-atomic writer leaves), frame 6 a valid
    // PNG of other pixels, frame 8 a PNG of another size.
    std::fs::remove_file(dir.join("frame_000002.png")).unwrap();
    let four = std::fs::read(dir.join("frame_000004.png")).unwrap();
    std::fs::write(dir.join("frame_000004.png"), &four[..four.len() / 2]).unwrap();
    std::fs::copy(dir.join("frame_000000.png"), dir.join("frame_000006.png")).unwrap();
    image::RgbaImage::new(8, 8)
        .save(dir.join("frame_000008.png"))
        .unwrap();
    let kept = ["frame_000001.png", "frame_000005.png", "frame_000009.png"];
    let modified = |name: &str| {
        std::fs::metadata(dir.join(name))
            .unwrap()
            .modified()
            .unwrap()
    };
    let before: Vec<_> = kept.iter().map(|n| modified(n)).collect();

    let (ok, stdout, stderr) = limner(&with(args(&dir), &["--resume"]));
    assert!(ok, "{stderr}");
    assert!(stdout.contains("4 rendered, 6 reused"), "{stdout}");
    for frame in [4, 6, 8] {
        assert!(stderr.contains(&format!("frame {frame}: ")), "{stderr}");
    }
    assert!(
        stderr.contains("SHA-256") && stderr.contains("is 8x8"),
        "{stderr}"
    );
    assert_same_frames(&reference, &dir, 10);
    let after: Vec<_> = kept.iter().map(|n| modified(n)).collect();
    assert_eq!(before, after, "kept frames were not rewritten");
    let m = manifest(&dir, 0);
    let reused: Vec<u64> = m["frames"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|e| e["reused"] == true)
        .map(|e| e["frame"].as_u64().unwrap())
        .collect();
    assert_eq!(reused, [0, 1, 3, 5, 7, 9]);

    // A finished shard resumes without rendering anything.
    let (ok, stdout, stderr) = limner(&with(args(&dir), &["--resume"]));
    assert!(
        ok && stdout.contains("0 rendered, 10 reused"),
        "{stdout}{stderr}"
    );
    // Other settings than the manifest's: refused, not silently mixed.
    let (ok, _, stderr) = limner(&with(
        cube_args("0..10", "64x36", &dir),
        &["--shard", "0/1", "--resume"],
    ));
    assert!(
        !ok && stderr.contains("manifest-0.json") && stderr.contains("other settings"),
        "{stderr}"
    );
}

#[test]
fn a_frame_that_cannot_be_written_fails_the_shard_but_not_the_other_frames() {
    let dir = fresh_dir("failed-frame");
    // A directory where frame 2's file should go: renaming the frame over it fails.
    std::fs::create_dir_all(dir.join("frame_000002.png").join("blocked")).unwrap();
    let (ok, stdout, stderr) = limner(&cube_args("0..4", "32x24", &dir));
    assert!(!ok, "{stdout}");
    assert!(
        stderr.contains("1 of 4 frames failed, the first, frame 2:")
            && stderr.contains("manifest-0.json"),
        "{stderr}"
    );
    let m = manifest(&dir, 0);
    assert_eq!(m["complete"], false);
    let listed: Vec<u64> = m["frames"]
        .as_array()
        .unwrap()
        .iter()
        .map(|e| e["frame"].as_u64().unwrap())
        .collect();
    assert_eq!(listed, [0, 1, 3]);
    assert_eq!(m["failed"][0]["frame"], 2);
    assert!(
        m["failed"][0]["error"]
            .as_str()
            .unwrap()
            .contains("frame_000002.png")
    );
    let (ok, stdout, _) = limner(&["assemble", s(&dir)]);
    assert!(!ok, "{stdout}");
    assert!(
        stdout.contains("missing frames (1): 2")
            && stdout.contains("frame 2: failed in manifest-0.json"),
        "{stdout}"
    );
    // Once the obstacle is gone, --resume renders just that frame.
    std::fs::remove_dir_all(dir.join("frame_000002.png")).unwrap();
    let (ok, stdout, stderr) = limner(&with(cube_args("0..4", "32x24", &dir), &["--resume"]));
    assert!(
        ok && stdout.contains("1 rendered, 3 reused"),
        "{stdout}{stderr}"
    );
    assert_eq!(manifest(&dir, 0)["complete"], true);
}

#[test]
fn a_killed_render_leaves_only_complete_frames_and_resumes_to_the_same_result() {
    let reference = fresh_dir("kill-reference");
    let dir = fresh_dir("kill");
    fn args(out: &Path) -> Vec<&str> {
        vec![
            "render",
            "--scene",
            "spheres",
            "--triangles",
            "20000",
            "--frames",
            "0..30",
            "--size",
            "320x240",
            "--threads",
            "1",
            "-o",
            s(out),
        ]
    }
    let mut child = command(&args(&dir), &[])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    // Kill it once a few frames are written, wherever it is in the next one (polling the
    // directory, giving the child the processor in between: no clock involved).
    while frame_files(&dir).len() < 3 {
        if child.try_wait().unwrap().is_some() {
            break;
        }
        std::thread::yield_now();
    }
    let _ = child.kill();
    let status = child.wait().unwrap();
    // It died mid-run (30 frames take far longer than noticing 3 and killing it).
    assert!(
        !status.success(),
        "the render finished before it was killed"
    );
    let written = frame_files(&dir);
    for name in &written {
        let img = image::open(dir.join(name)).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_eq!((img.width(), img.height()), (320, 240), "{name}");
    }
    let (ok, stdout, stderr) = limner(&with(args(&dir), &["--resume"]));
    assert!(ok, "{stderr}");
    assert!(
        stdout.contains(&format!("{} reused", written.len())),
        "{} frames were there: {stdout}",
        written.len()
    );
    let (ok, _, stderr) = limner(&args(&reference));
    assert!(ok, "{stderr}");
    assert_same_frames(&reference, &dir, 30);
    // No partial file is left once the shard has finished.
    let leftovers: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .filter(|n| n.ends_with(".partial"))
        .collect();
    assert!(leftovers.is_empty(), "{leftovers:?}");
}

#[test]
fn assemble_detects_missing_duplicate_and_tampered_frames() {
    let dir = fresh_dir("assemble");
    let base = |more: &[&'static str]| {
        let mut a = vec![
            "render",
            "--scene",
            "spinning_cube",
            "--frames",
            "0..12",
            "--size",
            "40x30",
        ];
        a.extend_from_slice(more);
        a
    };
    for i in ["0/3", "1/3", "2/3"] {
        let mut a = base(&["--shard"]);
        a.push(i);
        a.extend(["-o", s(&dir)]);
        let (ok, _, stderr) = limner(&a);
        assert!(ok, "{stderr}");
    }
    let assemble = |more: &[&str]| {
        let mut a = vec!["assemble", s(&dir)];
        a.extend_from_slice(more);
        limner(&a)
    };
    let (ok, stdout, stderr) = assemble(&["--check", "--sample", "3"]);
    assert!(ok, "{stdout}{stderr}");
    assert!(stdout.contains("3 manifests"), "{stdout}");
    assert_eq!(stdout.matches(": identical").count(), 3, "{stdout}");
    assert!(
        stdout.contains("verdict: OK (12 of 12 frames present"),
        "{stdout}"
    );

    // Missing.
    let five = dir.join("frame_000005.png");
    let saved = std::fs::read(&five).unwrap();
    std::fs::remove_file(&five).unwrap();
    let (ok, stdout, stderr) = assemble(&[]);
    assert!(!ok && stderr.contains("not complete"), "{stderr}");
    assert!(
        stdout.contains("missing frames (1): 5") && stdout.contains("verdict: FAILED"),
        "{stdout}"
    );
    std::fs::write(&five, &saved).unwrap();

    // Tampered: one pixel changed, the PNG still valid.
    let seven = dir.join("frame_000007.png");
    let saved = std::fs::read(&seven).unwrap();
    let mut img = image::open(&seven).unwrap().to_rgba8();
    img.get_pixel_mut(20, 15).0[0] ^= 0x40;
    img.save(&seven).unwrap();
    let (ok, stdout, _) = assemble(&[]);
    assert!(
        !ok && stdout.contains("mismatched frame 7: the pixels of frame_000007.png hash to"),
        "{stdout}"
    );
    // Tampered along with its manifest entry: only re-rendering finds it.
    let path = dir.join("manifest-1.json");
    let honest = std::fs::read_to_string(&path).unwrap();
    let recorded = manifest(&dir, 1)["frames"][3]["sha256"]
        .as_str()
        .unwrap()
        .to_owned();
    std::fs::write(&path, honest.replace(&recorded, &pixel_hash(&seven))).unwrap();
    let (ok, stdout, _) = assemble(&[]);
    assert!(
        ok,
        "without --check the files agree with the manifests: {stdout}"
    );
    let (ok, stdout, _) = assemble(&["--check", "--sample", "12"]);
    assert!(
        !ok && stdout.contains("check frame 7: DIFFERENT"),
        "{stdout}"
    );
    assert!(
        stdout.contains("1 of 12 re-rendered samples differ"),
        "{stdout}"
    );
    std::fs::write(&path, honest).unwrap();
    std::fs::write(&seven, &saved).unwrap();

    // Duplicated: a shard of an earlier split into 2 left in the same directory.
    let mut a = base(&["--shard", "1/2", "-o"]);
    a.push(s(&dir));
    let stale = dir.join("manifest-1.json");
    let kept = std::fs::read(&stale).unwrap();
    let (ok, _, stderr) = limner(&a);
    assert!(ok, "{stderr}");
    // manifest-1.json now says 1/2 (frames 6..12): keep it as manifest-9.json, and put
    // the 3-way shard 1 back.
    std::fs::rename(&stale, dir.join("manifest-9.json")).unwrap();
    std::fs::write(&stale, &kept).unwrap();
    let (ok, stdout, _) = assemble(&[]);
    assert!(!ok, "{stdout}");
    assert!(stdout.contains("different shard counts"), "{stdout}");
    for frame in 6..8 {
        assert!(
            stdout.contains(&format!(
                "duplicate frame {frame}: listed in manifest-1.json, manifest-9.json (same pixels)"
            )),
            "{stdout}"
        );
    }
    assert!(stdout.contains("6 duplicate"), "{stdout}");
    std::fs::remove_file(dir.join("manifest-9.json")).unwrap();

    // A manifest of another render does not mix in.
    let other = fresh_dir("assemble-other");
    let (ok, _, stderr) = limner(&[
        "render",
        "--scene",
        "spinning_cube",
        "--frames",
        "0..12",
        "--size",
        "40x31",
        "--shard",
        "0/3",
        "-o",
        s(&other),
    ]);
    assert!(ok, "{stderr}");
    std::fs::copy(other.join("manifest-0.json"), dir.join("manifest-7.json")).unwrap();
    let (ok, _, stderr) = assemble(&[]);
    assert!(
        !ok && stderr.contains("manifest-7.json") && stderr.contains("another render"),
        "{stderr}"
    );
    std::fs::remove_file(dir.join("manifest-7.json")).unwrap();

    // Outputs, once all is well.
    let gif = dir.join("anim.gif");
    let (ok, stdout, stderr) = assemble(&["-o", s(&gif)]);
    assert!(ok && stdout.contains("(12 frames)"), "{stdout}{stderr}");
    use image::AnimationDecoder;
    let decoder = image::codecs::gif::GifDecoder::new(std::io::BufReader::new(
        std::fs::File::open(&gif).unwrap(),
    ))
    .unwrap();
    assert_eq!(decoder.into_frames().count(), 12);
    let sheet = dir.join("sheet.png");
    let (ok, stdout, stderr) =
        assemble(&["-o", s(&sheet), "--columns", "4", "--thumb-width", "20"]);
    assert!(ok, "{stdout}{stderr}");
    // 4 × 3 thumbnails of 20×15 with 2-pixel gaps.
    let img = image::open(&sheet).unwrap();
    assert_eq!((img.width(), img.height()), (4 * 22 + 2, 3 * 17 + 2));
    let (ok, _, stderr) = assemble(&["-o", s(&dir.join("anim.txt"))]);
    assert!(
        !ok && stderr.contains(".gif") && stderr.contains(".png"),
        "{stderr}"
    );
}

#[test]
fn farm_mistakes_are_reported_not_panicked_on() {
    let dir = fresh_dir("errors");
    let one_png = dir.join("one.png");
    // Arguments, environment, and what the error message must name.
    type Case<'a> = (Vec<&'a str>, &'a [(&'a str, &'a str)], &'a str);
    let cases: Vec<Case> = vec![
        (vec!["render", "-o", s(&dir)], &[], "--scene NAME"),
        (
            cube_args("0..4", "32x24", &dir)
                .into_iter()
                .map(|a| if a == "spinning_cube" { "teapot" } else { a })
                .collect(),
            &[],
            "teapot",
        ),
        (cube_args("5..2", "32x24", &dir), &[], "5..2"),
        (cube_args("0..x", "32x24", &dir), &[], "0..x"),
        (
            with(cube_args("0..4", "32x24", &dir), &["--shard", "4/4"]),
            &[],
            "4/4",
        ),
        (
            with(
                cube_args("0..4", "32x24", &dir),
                &["--shard", "1/2", "--shards", "3"],
            ),
            &[],
            "disagree",
        ),
        (
            with(cube_args("0..4", "32x24", &dir), &["--shards", "4"]),
            &[],
            "--shard I/4",
        ),
        (
            cube_args("0..4", "32x24", &dir),
            &[("JOB_COMPLETION_INDEX", "1")],
            "--shards",
        ),
        (
            cube_args("0..4", "32x24", &dir),
            &[
                ("SLURM_ARRAY_TASK_ID", "one"),
                ("SLURM_ARRAY_TASK_COUNT", "4"),
            ],
            "SLURM_ARRAY_TASK_ID",
        ),
        (
            cube_args("0..4", "32x24", &dir),
            &[
                ("SLURM_ARRAY_TASK_ID", "6"),
                ("SLURM_ARRAY_TASK_COUNT", "4"),
            ],
            "not a dense",
        ),
        (
            with(cube_args("0..1", "32x24", &one_png), &["--shard", "0/2"]),
            &[],
            "directory",
        ),
        (
            with(cube_args("0..4", "32x24", &dir), &["--fps", "0"]),
            &[],
            "fps",
        ),
        (vec!["assemble", s(&dir)], &[], "no manifest"),
        (
            vec!["assemble", "/nonexistent/farm"],
            &[],
            "/nonexistent/farm",
        ),
    ];
    for (args, env, needle) in cases {
        let (ok, _, stderr) = limner_env(&args, env);
        assert!(!ok, "{args:?} succeeded");
        assert!(
            stderr.contains(needle),
            "{args:?}: {needle:?} not in {stderr}"
        );
        assert!(!stderr.contains("panicked"), "{stderr}");
    }
    std::fs::write(dir.join("manifest-0.json"), "{\"format\": 3").unwrap();
    let (ok, _, stderr) = limner(&["assemble", s(&dir)]);
    assert!(
        !ok && stderr.contains("manifest-0.json") && stderr.contains("not JSON"),
        "{stderr}"
    );
}
