//! glTF 2.0 import (`.gltf` with separate or embedded buffers, `.glb`) with the `gltf` crate.
//!
//! [`GltfFile::open`] reads and checks the file, its buffers and images; [`GltfFile::info`]
//! describes it; [`GltfFile::spawn`] builds one of its scenes into an [`App`]: node
//! hierarchy, meshes, materials, textures, cameras, `KHR_lights_punctual` lights, skins and
//! animations. Every problem comes back as [`LimnerError::Scene`], naming the file and the
//! glTF path of the element (`meshes[3].primitives[0].indices`).

mod defaults;
mod info;
mod materials;
mod meshes;
mod morph;
mod scene;

pub use defaults::{CameraChoice, add_default_lights, cast_shadows, default_camera, set_up_view};
pub use info::{FileInfo, MeshSummary};
pub use scene::{SceneChoice, SpawnOptions, SpawnedScene};

use gltf::Document;
use limner_engine::{App, LimnerError, Result};
use std::path::{Path, PathBuf};

/// Extensions limner implements; a file that *requires* any other is refused.
pub const SUPPORTED_EXTENSIONS: &[&str] = &[
    "KHR_lights_punctual",
    "KHR_materials_unlit",
    "KHR_texture_transform",
];

/// A decoded image, RGBA8, top row first.
#[derive(Debug, Clone)]
pub(crate) struct DecodedImage {
    pub width: u32,
    pub height: u32,
    pub rgba: Vec<u8>,
}

/// A parsed glTF file with its buffers and images loaded, ready to describe or spawn.
pub struct GltfFile {
    path: PathBuf,
    document: Document,
    buffers: Vec<gltf::buffer::Data>,
    images: Vec<DecodedImage>,
}

impl std::fmt::Debug for GltfFile {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("GltfFile")
            .field("path", &self.path)
            .field("buffers", &self.buffers.len())
            .field("images", &self.images.len())
            .finish_non_exhaustive()
    }
}

/// A [`LimnerError::Scene`] for `path` at glTF location `location`.
pub(crate) fn scene_error(
    path: &Path,
    location: impl Into<String>,
    message: impl Into<String>,
) -> LimnerError {
    LimnerError::Scene {
        path: path.to_owned(),
        location: location.into(),
        message: message.into(),
    }
}

/// Runs `f`, turning a panic inside it into a [`LimnerError::Scene`]: the `gltf` crate
/// panics on some malformed files instead of reporting them (its validation, mesh and
/// animation readers; gltf-rs/gltf#359), and a panic in a dependency must not reach the
/// user. limner's own code must not panic at all: the fuzz tests fail on any panic outside
/// the `gltf` crates (tests/fuzz_gltf.rs).
fn guarded<T>(path: &Path, doing: &str, f: impl FnOnce() -> Result<T>) -> Result<T> {
    match std::panic::catch_unwind(std::panic::AssertUnwindSafe(f)) {
        Ok(result) => result,
        Err(payload) => {
            let reason = payload
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| payload.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "no message".into());
            Err(scene_error(
                path,
                "(file)",
                format!("malformed file: the glTF reader failed while {doing} ({reason})"),
            ))
        }
    }
}

/// Maps the `gltf` crate's errors to ours, keeping the JSON path where it gives one.
fn from_gltf_error(path: &Path, error: gltf::Error) -> LimnerError {
    match error {
        gltf::Error::Validation(problems) => {
            let (location, message) = problems
                .first()
                .map(|(p, e)| (p.to_string(), e.to_string()))
                .unwrap_or_default();
            let more = match problems.len() {
                0 | 1 => String::new(),
                n => format!(" (and {} more problems)", n - 1),
            };
            scene_error(path, location, format!("{message}{more}"))
        }
        gltf::Error::Deserialize(e) => scene_error(
            path,
            "(json)",
            format!(
                "not valid glTF JSON at line {}, column {}: {e}",
                e.line(),
                e.column()
            ),
        ),
        gltf::Error::Io(e) => scene_error(path, "(file)", format!("cannot read: {e}")),
        gltf::Error::Binary(e) => scene_error(path, "(glb)", format!("not a valid GLB: {e:?}")),
        gltf::Error::BufferLength {
            buffer,
            expected,
            actual,
        } => scene_error(
            path,
            format!("buffers[{buffer}]"),
            format!("buffer holds {actual} bytes but declares byteLength {expected}"),
        ),
        other => scene_error(path, "(file)", other.to_string()),
    }
}

impl GltfFile {
    /// Reads a `.gltf` or `.glb` file: parses and validates the JSON, refuses files that
    /// need a newer glTF or an extension limner lacks, loads every buffer (files next to it
    /// or `data:` URIs), checks every accessor against its buffer and decodes every image.
    pub fn open(path: impl AsRef<Path>) -> Result<Self> {
        let path = path.as_ref();
        guarded(path, "reading it", || Self::open_unguarded(path))
    }

    /// [`Self::open`] without the guard against the `gltf` crate's panics.
    fn open_unguarded(path: &Path) -> Result<Self> {
        let bytes = std::fs::read(path)
            .map_err(|e| scene_error(path, "(file)", format!("cannot read: {e}")))?;
        let (json, blob) = if bytes.starts_with(b"glTF") {
            let glb = gltf::Glb::from_slice(&bytes)
                .map_err(|e| scene_error(path, "(glb)", format!("not a valid GLB: {e}")))?;
            (glb.json.into_owned(), glb.bin.map(|b| b.into_owned()))
        } else {
            (bytes, None)
        };
        let mut value: serde_json::Value = serde_json::from_slice(&json).map_err(|e| {
            scene_error(
                path,
                "(json)",
                format!(
                    "not valid JSON at line {}, column {}: {e}",
                    e.line(),
                    e.column()
                ),
            )
        })?;
        check_version(path, &value)?;
        drop_untargeted_channels(&mut value);
        let root: gltf::json::Root = serde_json::from_value(value)
            .map_err(|e| scene_error(path, "(json)", format!("not a valid glTF document: {e}")))?;
        let document = Document::from_json(root).map_err(|e| from_gltf_error(path, e))?;
        let base = path.parent().unwrap_or(Path::new("."));
        check_buffer_files(path, base, &document)?;
        let buffers = gltf::import_buffers(&document, Some(base), blob)
            .map_err(|e| from_gltf_error(path, e))?;
        for accessor in document.accessors() {
            meshes::check_accessor(path, &accessor, &buffers)?;
        }
        let images = document
            .images()
            .map(|image| decode_image(path, base, &image, &buffers))
            .collect::<Result<Vec<_>>>()?;
        Ok(Self {
            path: path.to_owned(),
            document,
            buffers,
            images,
        })
    }

    /// The file this was read from.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// A description of the file's contents (what `limner info` prints).
    pub fn info(&self) -> FileInfo {
        info::describe(self)
    }

    /// Builds a scene of the file into `app` (see [`SpawnOptions`]).
    /// A panic of the `gltf` crate's readers comes back as an error; what was spawned
    /// until then stays in `app`.
    pub fn spawn(&self, app: &mut App, options: &SpawnOptions) -> Result<SpawnedScene> {
        guarded(&self.path, "building its scene", || {
            scene::spawn(self, app, options)
        })
    }
}

/// Refuses files whose `asset.version` or `asset.minVersion` asks for more than glTF 2.0,
/// and files that require an extension limner does not implement (checked on the raw JSON,
/// before anything else, so such files fail for that reason and no other).
fn check_version(path: &Path, json: &serde_json::Value) -> Result<()> {
    let parse = |v: &str| -> Option<(u32, u32)> {
        let (major, minor) = v.split_once('.')?;
        Some((major.parse().ok()?, minor.parse().ok()?))
    };
    let asset = &json["asset"];
    let version = asset["version"].as_str().unwrap_or("");
    if parse(version).map(|v| v.0) != Some(2) {
        return Err(scene_error(
            path,
            "asset.version",
            format!("glTF version {version:?} is not 2.x"),
        ));
    }
    if let Some(min) = asset["minVersion"].as_str()
        && parse(min).is_none_or(|v| v > (2, 0))
    {
        return Err(scene_error(
            path,
            "asset.minVersion",
            format!("the file needs glTF {min}; limner reads glTF 2.0"),
        ));
    }
    let required = json["extensionsRequired"]
        .as_array()
        .map(Vec::as_slice)
        .unwrap_or(&[]);
    for (i, ext) in required.iter().enumerate() {
        let name = ext.as_str().unwrap_or("");
        if !SUPPORTED_EXTENSIONS.contains(&name) {
            return Err(scene_error(
                path,
                format!("extensionsRequired[{i}]"),
                format!("required extension {name} is not supported"),
            ));
        }
    }
    Ok(())
}

/// Names the buffer whose external file cannot be read (the `gltf` crate's reader only
/// reports an I/O error).
fn check_buffer_files(path: &Path, base: &Path, document: &Document) -> Result<()> {
    for buffer in document.buffers() {
        if let gltf::buffer::Source::Uri(uri) = buffer.source()
            && !uri.contains(':')
        {
            let decoded = urlencoding::decode(uri).map_or_else(|_| uri.into(), |d| d.into_owned());
            let file = base.join(decoded);
            if let Err(e) = std::fs::metadata(&file) {
                return Err(scene_error(
                    path,
                    format!("buffers[{}]", buffer.index()),
                    format!("cannot read {}: {e}", file.display()),
                ));
            }
        }
    }
    Ok(())
}

/// Removes animation channels without a target node, which glTF allows (for extensions)
/// and loaders must ignore, but the `gltf` crate cannot represent.
fn drop_untargeted_channels(json: &mut serde_json::Value) {
    let Some(animations) = json.get_mut("animations").and_then(|a| a.as_array_mut()) else {
        return;
    };
    for animation in animations {
        if let Some(channels) = animation.get_mut("channels").and_then(|c| c.as_array_mut()) {
            channels.retain(|c| c["target"].get("node").is_some());
        }
    }
}

/// Decodes one image (PNG or JPEG, from a file, a `data:` URI or a buffer view) to RGBA8,
/// through [`limner_engine::limits::decode_image`]: a header claiming more than the image
/// limits is refused before the pixels are decoded.
fn decode_image(
    path: &Path,
    base: &Path,
    image: &gltf::Image,
    buffers: &[gltf::buffer::Data],
) -> Result<DecodedImage> {
    let location = format!("images[{}]", image.index());
    let fail = |message: String| scene_error(path, &location, message);
    let format = |mime: &str| match mime {
        "image/png" => Some(image::ImageFormat::Png),
        "image/jpeg" => Some(image::ImageFormat::Jpeg),
        _ => None,
    };
    let (bytes, format): (std::borrow::Cow<[u8]>, _) = match image.source() {
        gltf::image::Source::View { view, mime_type } => {
            let data = buffers
                .get(view.buffer().index())
                .and_then(|b| {
                    let end = view.offset().checked_add(view.length())?;
                    b.get(view.offset()..end)
                })
                .ok_or_else(|| {
                    fail(format!(
                        "bufferViews[{}] runs past its buffer",
                        view.index()
                    ))
                })?;
            (data.into(), format(mime_type))
        }
        gltf::image::Source::Uri { uri, mime_type } => {
            if let Some(rest) = uri.strip_prefix("data:") {
                let (meta, data) = rest
                    .split_once(',')
                    .ok_or_else(|| fail("data: URI without a ','".into()))?;
                let mime = meta
                    .strip_suffix(";base64")
                    .ok_or_else(|| fail("data: URI is not base64-encoded".into()))?;
                let data = base64::decode(data)
                    .map_err(|e| fail(format!("data: URI is not valid base64: {e}")))?;
                (data.into(), mime_type.and_then(format).or(format(mime)))
            } else {
                let decoded =
                    urlencoding::decode(uri).map_or_else(|_| uri.into(), |d| d.into_owned());
                let file = base.join(decoded);
                let data = std::fs::read(&file)
                    .map_err(|e| fail(format!("cannot read {}: {e}", file.display())))?;
                let format = mime_type
                    .and_then(format)
                    .or_else(|| image::ImageFormat::from_path(&file).ok());
                (data.into(), format)
            }
        }
    };
    let decoded = limner_engine::limits::decode_image(path, &location, &bytes, format).map_err(
        |e| match e {
            LimnerError::Image { message, .. } => fail(format!("cannot decode image: {message}")),
            other => other,
        },
    )?;
    let (w, h) = (decoded.width(), decoded.height());
    use image::DynamicImage as D;
    // 16-bit channels keep their high byte (what the importer always did).
    let high = |v: &[u16]| -> Vec<u8> { v.iter().map(|&c| (c >> 8) as u8).collect() };
    let rgba: Vec<u8> = match decoded {
        D::ImageRgba8(img) => img.into_raw(),
        D::ImageRgb8(img) => img
            .chunks_exact(3)
            .flat_map(|c| [c[0], c[1], c[2], 255])
            .collect(),
        D::ImageLumaA8(img) => img
            .chunks_exact(2)
            .flat_map(|c| [c[0], c[0], c[0], c[1]])
            .collect(),
        D::ImageLuma8(img) => img.iter().flat_map(|&c| [c, c, c, 255]).collect(),
        D::ImageRgba16(img) => high(&img),
        D::ImageRgb16(img) => high(&img)
            .chunks_exact(3)
            .flat_map(|c| [c[0], c[1], c[2], 255])
            .collect(),
        D::ImageLumaA16(img) => high(&img)
            .chunks_exact(2)
            .flat_map(|c| [c[0], c[0], c[0], c[1]])
            .collect(),
        D::ImageLuma16(img) => high(&img).iter().flat_map(|&c| [c, c, c, 255]).collect(),
        other => {
            return Err(fail(format!(
                "unsupported image pixel format {:?}",
                other.color()
            )));
        }
    };
    if rgba.len() != w as usize * h as usize * 4 {
        return Err(fail("decoded image has the wrong size".into()));
    }
    Ok(DecodedImage {
        width: w,
        height: h,
        rgba,
    })
}

/// Opens `path`, spawns the chosen scene into `app` and sets up its view (camera and, when
/// the file has none, the default lights): everything `limner render` does before drawing.
pub fn load(
    app: &mut App,
    path: impl AsRef<Path>,
    options: &SpawnOptions,
    camera: CameraChoice,
) -> Result<(SpawnedScene, bevy_ecs::prelude::Entity)> {
    let file = GltfFile::open(path)?;
    let scene = file.spawn(app, options)?;
    let camera = set_up_view(app, &scene, camera)?;
    Ok((scene, camera))
}
