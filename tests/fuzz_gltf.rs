//! Hostile glTF files: a structure-aware mutator over the samples in `tests/assets/gltf`
//! (JSON edits aimed at indices, counts, offsets, strides, component types, accessor
//! bounds, sparse data, node cycles, huge sizes, missing and duplicated fields, values
//! beyond `f32` (infinities); GLB chunk headers and lengths; buffer bytes (NaN, infinities,
//! huge indices) and image bytes), each case loaded and rendered for a few frames on the
//! CPU backend. Every case must either render or return a `LimnerError`: a panic anywhere
//! in limner fails the test (a panic inside the `gltf` crates, which limner turns into an
//! error, is counted and printed).
//!
//! The CI run is fixed: seed 1, [`CI_CASES`] cases. Longer runs by hand:
//! `LIMNER_FUZZ_CASES=200000 LIMNER_FUZZ_SEED=7 cargo test --release --test fuzz_gltf -- --nocapture`.
//! A failing case is written to `target/fuzz-failures/` (its directory holds the mutated
//! file and any mutated buffer or image); copy that directory into
//! `tests/assets/fuzz-regressions/`, where [`regressions_load_or_fail_cleanly`] replays it.

use limner::systems::io::gltf::{CameraChoice, SpawnOptions};
use limner::testing::Rng;
use serde_json::Value;
use std::cell::RefCell;
use std::path::{Path, PathBuf};

/// Cases of the CI run (debug build): 600 took 11.5 s on this 2-core machine with other
/// builds running, so these take about a minute.
const CI_CASES: u64 = 3000;

fn assets() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/assets")
}

fn env_u64(name: &str) -> Option<u64> {
    std::env::var(name).ok().and_then(|v| v.parse().ok())
}

thread_local! {
    /// Panics seen on this thread since the last [`take_panics`]: (location, message).
    static PANICS: RefCell<Vec<(String, String)>> = const { RefCell::new(Vec::new()) };
}

/// Records every panic (instead of printing it) so that a case can tell where it came from.
fn install_panic_recorder() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        std::panic::set_hook(Box::new(|info| {
            let location = info
                .location()
                .map(|l| format!("{}:{}", l.file(), l.line()))
                .unwrap_or_default();
            let message = info
                .payload()
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| info.payload().downcast_ref::<String>().cloned())
                .unwrap_or_default();
            if !in_gltf_crate(&location) {
                eprintln!("panic at {location}: {message}");
            }
            PANICS.with(|p| p.borrow_mut().push((location, message)));
        }));
    });
}

fn take_panics() -> Vec<(String, String)> {
    PANICS.with(|p| std::mem::take(&mut *p.borrow_mut()))
}

/// Whether a panic location lies in the `gltf` crates (gltf, gltf-json), whose panics
/// limner catches and reports as errors (gltf-rs/gltf#359).
fn in_gltf_crate(location: &str) -> bool {
    location.contains("/gltf-1.") || location.contains("/gltf-json-1.")
}

/// What one case did.
#[derive(Debug, PartialEq, Eq, Clone, Copy)]
enum Outcome {
    Rendered,
    Refused,
    /// Refused because the `gltf` crate panicked (caught by limner).
    GltfPanic,
}

/// Loads `path` and renders three frames (the clock advancing, so animations play).
fn drive(path: &Path) -> Result<(), String> {
    let mut app = limner::cpu_app(32, 24).map_err(|e| e.to_string())?;
    limner::systems::io::gltf::load(
        &mut app,
        path,
        &SpawnOptions {
            all_animations: true,
            ..SpawnOptions::default()
        },
        CameraChoice::default(),
    )
    .map_err(|e| e.to_string())?;
    for _ in 0..3 {
        app.update(0.4).map_err(|e| e.to_string())?;
        app.render().map_err(|e| e.to_string())?;
    }
    Ok(())
}

/// Runs one case: `Err` describes a panic outside the `gltf` crates.
/// `LIMNER_FUZZ_VERBOSE=1` prints each case's error.
fn run_case(path: &Path) -> Result<Outcome, String> {
    take_panics();
    let result = std::panic::catch_unwind(|| drive(path));
    if std::env::var_os("LIMNER_FUZZ_VERBOSE").is_some()
        && let Ok(Err(e)) = &result
    {
        println!("{}: {e}", path.display());
    }
    let panics = take_panics();
    if let Some((at, message)) = panics.iter().find(|(at, _)| !in_gltf_crate(at)) {
        return Err(format!("panic at {at}: {message}"));
    }
    match result {
        Err(_) => Err("panic (unrecorded location)".into()),
        Ok(Ok(())) => Ok(Outcome::Rendered),
        Ok(Err(_)) if !panics.is_empty() => Ok(Outcome::GltfPanic),
        Ok(Err(_)) => Ok(Outcome::Refused),
    }
}

/// A sample: a `.gltf` (JSON, its resources next to it) or a `.glb`.
struct Sample {
    path: PathBuf,
    glb: bool,
    bytes: Vec<u8>,
}

fn samples() -> Vec<Sample> {
    fn walk(dir: &Path, out: &mut Vec<PathBuf>) {
        let mut entries: Vec<_> = std::fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().path())
            .collect();
        entries.sort();
        for p in entries {
            if p.is_dir() {
                walk(&p, out);
            } else if matches!(p.extension().and_then(|e| e.to_str()), Some("gltf" | "glb")) {
                out.push(p);
            }
        }
    }
    let mut paths = Vec::new();
    walk(&assets().join("gltf"), &mut paths);
    paths
        .into_iter()
        .map(|path| Sample {
            glb: path.extension().is_some_and(|e| e == "glb"),
            bytes: std::fs::read(&path).unwrap(),
            path,
        })
        .collect()
}

/// The fuzzer's random choices.
struct Choose(Rng);

impl Choose {
    fn below(&mut self, n: usize) -> usize {
        (self.0.next_u64() % n.max(1) as u64) as usize
    }
    fn chance(&mut self, one_in: usize) -> bool {
        self.below(one_in) == 0
    }
    fn pick<'a, T>(&mut self, items: &'a [T]) -> &'a T {
        &items[self.below(items.len())]
    }
}

/// Numbers that break size and index arithmetic, and values beyond `f32`.
const HOSTILE_NUMBERS: &[f64] = &[
    0.0,
    1.0,
    -1.0,
    2.0,
    3.0,
    4.0,
    7.0,
    255.0,
    256.0,
    65535.0,
    65536.0,
    2147483647.0,
    2147483648.0,
    4294967295.0,
    4294967296.0,
    1e9,
    9007199254740992.0,
    1.8446744073709552e19,
    -1e9,
    0.5,
    1e38,
    -1e38,
    1e39,
    -1e39,
    1e300,
    1e-45,
    5120.0,
    5121.0,
    5122.0,
    5123.0,
    5125.0,
    5126.0,
    5124.0,
];

/// Keys whose values the mutator prefers: the ones a reader does arithmetic with.
const HOT_KEYS: &[&str] = &[
    "count",
    "byteOffset",
    "byteLength",
    "byteStride",
    "componentType",
    "type",
    "bufferView",
    "buffer",
    "indices",
    "min",
    "max",
    "sparse",
    "values",
    "mode",
    "material",
    "mesh",
    "skin",
    "joints",
    "inverseBindMatrices",
    "skeleton",
    "children",
    "nodes",
    "scene",
    "sampler",
    "source",
    "texCoord",
    "index",
    "input",
    "output",
    "node",
    "path",
    "interpolation",
    "camera",
    "matrix",
    "translation",
    "rotation",
    "scale",
    "weights",
    "targets",
    "POSITION",
    "NORMAL",
    "TEXCOORD_0",
    "JOINTS_0",
    "WEIGHTS_0",
    "yfov",
    "znear",
    "zfar",
    "aspectRatio",
    "light",
    "range",
    "spot",
    "uri",
];

/// Every path (object keys and array positions) in `v` but the root (which stays an
/// object).
fn paths(v: &Value, prefix: &mut Vec<Value>, out: &mut Vec<Vec<Value>>) {
    if !prefix.is_empty() {
        out.push(prefix.clone());
    }
    match v {
        Value::Object(m) => {
            for (k, child) in m {
                prefix.push(Value::String(k.clone()));
                paths(child, prefix, out);
                prefix.pop();
            }
        }
        Value::Array(a) => {
            for (i, child) in a.iter().enumerate() {
                prefix.push(Value::from(i));
                paths(child, prefix, out);
                prefix.pop();
            }
        }
        _ => {}
    }
}

fn at_mut<'a>(v: &'a mut Value, path: &[Value]) -> Option<&'a mut Value> {
    let mut v = v;
    for seg in path {
        v = match seg {
            Value::String(k) => v.get_mut(k.as_str())?,
            Value::Number(i) => v.get_mut(i.as_u64()? as usize)?,
            _ => return None,
        };
    }
    Some(v)
}

fn number(x: f64) -> Value {
    if x.fract() == 0.0 && x.abs() < 1.8e19 {
        if x >= 0.0 {
            Value::from(x as u64)
        } else {
            Value::from(x as i64)
        }
    } else {
        serde_json::Number::from_f64(x).map_or(Value::Null, Value::Number)
    }
}

/// One structure-aware edit of the document.
fn mutate_json(doc: &mut Value, c: &mut Choose) {
    let mut all = Vec::new();
    paths(doc, &mut Vec::new(), &mut all);
    // Prefer paths that end in (or just under) a hot key.
    let hot: Vec<&Vec<Value>> = all
        .iter()
        .filter(|p| {
            p.iter()
                .rev()
                .take(2)
                .any(|s| s.as_str().is_some_and(|k| HOT_KEYS.contains(&k)))
        })
        .collect();
    if all.is_empty() {
        return;
    }
    let path = if !hot.is_empty() && !c.chance(4) {
        (*c.pick(&hot)).clone()
    } else {
        c.pick(&all).clone()
    };
    match c.below(10) {
        // Node cycles: a node becomes a child of itself or of one of its descendants.
        0 => {
            let n = doc["nodes"].as_array().map_or(0, Vec::len);
            if n > 0 {
                let (a, b) = (c.below(n), c.below(n));
                let mut link = |from: usize, to: usize| {
                    let node = &mut doc["nodes"][from];
                    if !node.is_object() {
                        return;
                    }
                    if !node["children"].is_array() {
                        node["children"] = Value::Array(Vec::new());
                    }
                    node["children"]
                        .as_array_mut()
                        .unwrap()
                        .push(Value::from(to));
                };
                link(a, b);
                if c.chance(2) {
                    link(b, a);
                }
            }
        }
        // Remove a field or an array element (dangling references, missing fields).
        1 => {
            if let Some((last, parent)) = path.split_last()
                && let Some(parent) = at_mut(doc, parent)
            {
                match (parent, last) {
                    (Value::Object(m), Value::String(k)) => {
                        m.remove(k);
                    }
                    (Value::Array(a), Value::Number(i)) => {
                        let i = i.as_u64().unwrap() as usize;
                        if i < a.len() {
                            a.remove(i);
                        }
                    }
                    _ => {}
                }
            }
        }
        // Duplicate an array element (shared children, repeated entries).
        2 => {
            if let Some((Value::Number(i), parent)) = path.split_last()
                && let Some(Value::Array(a)) = at_mut(doc, parent)
            {
                let i = i.as_u64().unwrap() as usize;
                if i < a.len() {
                    let copy = a[i].clone();
                    a.push(copy);
                }
            }
        }
        // Change a value's type.
        3 => {
            if let Some(v) = at_mut(doc, &path) {
                *v = match c.below(5) {
                    0 => Value::Null,
                    1 => Value::String("x".into()),
                    2 => Value::Array(vec![Value::from(0)]),
                    3 => Value::Object(Default::default()),
                    _ => Value::Bool(true),
                };
            }
        }
        // Numbers: hostile values, or the original off by a little.
        _ => {
            if let Some(v) = at_mut(doc, &path) {
                let original = v.as_f64();
                let target = match v {
                    Value::Array(a) if !a.is_empty() => {
                        let i = c.below(a.len());
                        &mut a[i]
                    }
                    other => other,
                };
                *target = match original {
                    Some(x) if c.chance(3) => number(x + [-2.0, -1.0, 1.0, 2.0][c.below(4)]),
                    Some(x) if c.chance(4) => number(x * 1e6),
                    _ => number(*c.pick(HOSTILE_NUMBERS)),
                };
            }
        }
    }
}

/// Byte edits: bit flips, hostile 32-bit words (NaN, infinities, huge indices), truncation.
fn mutate_bytes(bytes: &mut Vec<u8>, c: &mut Choose) {
    if bytes.is_empty() {
        return;
    }
    match c.below(4) {
        0 => {
            for _ in 0..1 + c.below(8) {
                let i = c.below(bytes.len());
                bytes[i] ^= 1 << c.below(8);
            }
        }
        1 => {
            let words: [u32; 6] = [
                f32::NAN.to_bits(),
                f32::INFINITY.to_bits(),
                f32::NEG_INFINITY.to_bits(),
                u32::MAX,
                0x7fff_ffff,
                1e30f32.to_bits(),
            ];
            for _ in 0..1 + c.below(16) {
                let i = c.below(bytes.len() / 4) * 4;
                if i + 4 <= bytes.len() {
                    bytes[i..i + 4].copy_from_slice(&c.pick(&words).to_le_bytes());
                }
            }
        }
        2 => {
            // Image headers: the size fields near the start (PNG IHDR at 16..24, JPEG SOF).
            let i = c.below(bytes.len().min(256));
            bytes[i] = [0xff, 0x00, 0x7f, 0x80][c.below(4)];
        }
        _ => {
            let keep = c.below(bytes.len());
            bytes.truncate(keep);
        }
    }
}

/// A GLB's parts: JSON and the optional BIN chunk.
fn split_glb(bytes: &[u8]) -> (Vec<u8>, Option<Vec<u8>>) {
    let u32_at = |i: usize| u32::from_le_bytes(bytes[i..i + 4].try_into().unwrap()) as usize;
    let json_len = u32_at(12);
    let json = bytes[20..20 + json_len].to_vec();
    let rest = 20 + json_len;
    let bin = (bytes.len() >= rest + 8).then(|| bytes[rest + 8..rest + 8 + u32_at(rest)].to_vec());
    (json, bin)
}

/// A GLB from its parts, chunks padded to 4 bytes as the format asks.
fn join_glb(json: &[u8], bin: Option<&[u8]>) -> Vec<u8> {
    let pad = |mut v: Vec<u8>, with: u8| {
        while !v.len().is_multiple_of(4) {
            v.push(with);
        }
        v
    };
    let json = pad(json.to_vec(), b' ');
    let bin = bin.map(|b| pad(b.to_vec(), 0));
    let total = 12 + 8 + json.len() + bin.as_ref().map_or(0, |b| 8 + b.len());
    let mut out = Vec::with_capacity(total);
    out.extend_from_slice(b"glTF");
    out.extend_from_slice(&2u32.to_le_bytes());
    out.extend_from_slice(&(total as u32).to_le_bytes());
    out.extend_from_slice(&(json.len() as u32).to_le_bytes());
    out.extend_from_slice(b"JSON");
    out.extend_from_slice(&json);
    if let Some(bin) = bin {
        out.extend_from_slice(&(bin.len() as u32).to_le_bytes());
        out.extend_from_slice(b"BIN\0");
        out.extend_from_slice(&bin);
    }
    out
}

/// Points every relative URI of `doc` at the sample's directory (absolute), so that the
/// case file can live elsewhere and read the sample's untouched resources.
fn absolute_uris(doc: &mut Value, dir: &Path) {
    for list in ["buffers", "images"] {
        if let Some(items) = doc[list].as_array_mut() {
            for item in items {
                if let Some(uri) = item["uri"].as_str()
                    && !uri.contains(':')
                {
                    item["uri"] = Value::String(format!("{}/{uri}", dir.display()));
                }
            }
        }
    }
}

/// One case written into `dir`: the mutated file, and any mutated buffer or image beside
/// it. Returns the file to load.
fn make_case(sample: &Sample, c: &mut Choose, dir: &Path) -> PathBuf {
    let sample_dir = sample.path.parent().unwrap();
    let (json, mut bin) = if sample.glb {
        let (json, bin) = split_glb(&sample.bytes);
        (json, bin)
    } else {
        (sample.bytes.clone(), None)
    };
    let mut doc: Value = serde_json::from_slice(&json).unwrap();
    absolute_uris(&mut doc, sample_dir);
    let edits = 1 + c.below(3);
    for _ in 0..edits {
        match c.below(12) {
            0..=7 => mutate_json(&mut doc, c),
            // A buffer's bytes (the GLB's BIN chunk, or an external .bin copied and edited).
            8 | 9 => {
                if let Some(bin) = bin.as_mut() {
                    mutate_bytes(bin, c);
                } else if let Some(buffers) = doc["buffers"].as_array_mut()
                    && !buffers.is_empty()
                {
                    let i = c.below(buffers.len());
                    if let Some(uri) = buffers[i]["uri"].as_str().map(str::to_owned)
                        && let Ok(mut bytes) = std::fs::read(&uri)
                    {
                        mutate_bytes(&mut bytes, c);
                        let name = format!("buffer{i}.bin");
                        std::fs::write(dir.join(&name), bytes).unwrap();
                        buffers[i]["uri"] = Value::String(name);
                    }
                }
            }
            // An image's bytes.
            _ => {
                if let Some(images) = doc["images"].as_array_mut()
                    && !images.is_empty()
                {
                    let i = c.below(images.len());
                    if let Some(uri) = images[i]["uri"].as_str().map(str::to_owned)
                        && let Ok(mut bytes) = std::fs::read(&uri)
                    {
                        mutate_bytes(&mut bytes, c);
                        let ext = Path::new(&uri).extension().and_then(|e| e.to_str());
                        let name = format!("image{i}.{}", ext.unwrap_or("png"));
                        std::fs::write(dir.join(&name), bytes).unwrap();
                        images[i]["uri"] = Value::String(name);
                    }
                }
            }
        }
    }
    let mut text = serde_json::to_vec(&doc).unwrap();
    // Duplicated fields: a second `"count"` (or other hot key) in an object of the text.
    if c.chance(12)
        && let Some(at) = text.iter().skip(1).position(|&b| b == b'{')
    {
        let key = c.pick(&HOT_KEYS[..8]);
        let field = format!("\"{key}\":{},", c.pick(&[0, 1, 7, 100000]));
        text.splice(at + 2..at + 2, field.bytes()).for_each(drop);
    }
    if sample.glb {
        let mut glb = join_glb(&text, bin.as_deref());
        // Chunk headers and lengths.
        if c.chance(3) {
            let field = *c.pick(&[8usize, 12, 16, 20 + text.len().next_multiple_of(4)]);
            if field + 4 <= glb.len() {
                let value: u32 = *c.pick(&[0, 1, 3, u32::MAX, 0x7fff_ffff, glb.len() as u32 + 4]);
                glb[field..field + 4].copy_from_slice(&value.to_le_bytes());
            }
        }
        if c.chance(8) {
            mutate_bytes(&mut glb, c);
        }
        let path = dir.join("case.glb");
        std::fs::write(&path, glb).unwrap();
        path
    } else {
        let path = dir.join("case.gltf");
        std::fs::write(&path, text).unwrap();
        path
    }
}

/// Keeps a failing case: its directory copied to `target/fuzz-failures/<name>`, its
/// absolute URIs made relative to a copy in `tests/assets/fuzz-regressions/<name>/`.
fn keep_failure(case: &Path, name: &str) -> PathBuf {
    let out = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("target/fuzz-failures")
        .join(name);
    std::fs::create_dir_all(&out).unwrap();
    let gltf_dir = format!("{}/", assets().join("gltf").display());
    for entry in std::fs::read_dir(case.parent().unwrap()).unwrap() {
        let from = entry.unwrap().path();
        let mut bytes = std::fs::read(&from).unwrap();
        if from == case && case.extension().is_some_and(|e| e == "gltf") {
            let text = String::from_utf8_lossy(&bytes).replace(&gltf_dir, "../../gltf/");
            bytes = text.into_bytes();
        }
        std::fs::write(out.join(from.file_name().unwrap()), bytes).unwrap();
    }
    out
}

#[test]
fn mutated_gltf_files_render_or_fail_with_typed_errors() {
    install_panic_recorder();
    let cases = env_u64("LIMNER_FUZZ_CASES").unwrap_or(CI_CASES);
    let seed = env_u64("LIMNER_FUZZ_SEED").unwrap_or(1);
    let samples = samples();
    assert!(samples.len() > 100, "{} samples", samples.len());
    let root = std::path::Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join(format!("limner-fuzz-{}", std::process::id()));
    let mut counts = [0u64; 3];
    let mut failures = Vec::new();
    for case in 0..cases {
        // Each case from its own seed, so that any one can be rerun alone.
        let mut c = Choose(Rng::seeded(seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) ^ case));
        let sample = &samples[c.below(samples.len())];
        let dir = root.join(case.to_string());
        std::fs::create_dir_all(&dir).unwrap();
        let file = make_case(sample, &mut c, &dir);
        match run_case(&file) {
            Ok(outcome) => counts[outcome as usize] += 1,
            Err(why) => {
                let kept = keep_failure(&file, &format!("seed{seed}-case{case}"));
                eprintln!(
                    "case {case} (from {}) failed: {why}\n  kept in {}",
                    sample.path.display(),
                    kept.display()
                );
                failures.push(case);
            }
        }
        std::fs::remove_dir_all(&dir).unwrap();
    }
    let _ = std::fs::remove_dir_all(&root);
    println!(
        "glTF fuzz: seed {seed}, {cases} cases over {} samples: {} rendered, {} refused with a LimnerError ({} of them where the gltf crate panicked), {} failures",
        samples.len(),
        counts[0],
        counts[1] + counts[2],
        counts[2],
        failures.len()
    );
    assert!(failures.is_empty(), "failing cases: {failures:?}");
    // The mutator must leave some files loadable and break others.
    assert!(counts[0] > 0 && counts[1] > 0, "{counts:?}");
}

/// Every kept crash (each directory of `tests/assets/fuzz-regressions/`) loads and renders
/// or fails with an error, without a panic.
#[test]
fn regressions_load_or_fail_cleanly() {
    install_panic_recorder();
    let dir = assets().join("fuzz-regressions");
    let mut cases: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.is_dir())
        .flat_map(|d| std::fs::read_dir(d).unwrap().map(|e| e.unwrap().path()))
        .filter(|p| p.file_stem().is_some_and(|s| s == "case"))
        .collect();
    cases.sort();
    assert!(
        !cases.is_empty(),
        "no regression cases in {}",
        dir.display()
    );
    for case in &cases {
        if let Err(why) = run_case(case) {
            panic!("{}: {why}", case.display());
        }
    }
    println!("{} fuzz regressions replayed", cases.len());
}

/// A file declaring 10⁹ vertices (12 GB of positions) over a 36-byte buffer, and one whose
/// accessor has no buffer view, only sparse values (zeros elsewhere, which the reader would
/// materialize): both are
/// refused by the accessor checks before anything of that size is allocated.
#[test]
fn a_billion_declared_vertices_fail_fast() {
    let dir = std::path::PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("billion");
    std::fs::create_dir_all(&dir).unwrap();
    // One triangle's positions, base64 of 36 zero bytes.
    let buffer =
        "data:application/octet-stream;base64,AAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAA";
    for (name, accessor) in [
        (
            "view.gltf",
            serde_json::json!({"bufferView": 0, "componentType": 5126, "count": 1_000_000_000u64, "type": "VEC3",
                "min": [0, 0, 0], "max": [0, 0, 0]}),
        ),
        (
            "no_view.gltf",
            serde_json::json!({"componentType": 5126, "count": 1_000_000_000u64, "type": "VEC3",
                "min": [0, 0, 0], "max": [0, 0, 0],
                "sparse": {"count": 1, "indices": {"bufferView": 0, "componentType": 5121},
                    "values": {"bufferView": 0}}}),
        ),
    ] {
        let doc = serde_json::json!({
            "asset": {"version": "2.0"},
            "buffers": [{"byteLength": 36, "uri": buffer}],
            "bufferViews": [{"buffer": 0, "byteLength": 36}],
            "accessors": [accessor],
            "meshes": [{"primitives": [{"attributes": {"POSITION": 0}}]}],
            "nodes": [{"mesh": 0}],
            "scenes": [{"nodes": [0]}],
        });
        let path = dir.join(name);
        std::fs::write(&path, doc.to_string()).unwrap();
        let err = limner::systems::io::gltf::GltfFile::open(&path).unwrap_err();
        let text = err.to_string();
        assert!(
            text.contains("accessors[0]") && text.contains("1000000000"),
            "{name}: {text}"
        );
    }
}
