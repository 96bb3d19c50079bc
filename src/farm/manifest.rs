//! The per-shard manifest, `DIR/manifest-I.json`: which frames shard `I` rendered, the
//! SHA-256 of each frame's pixels, how long each took, and the settings and limner version
//! that produced them. A task rewrites it (atomically) after every frame, so a killed task
//! leaves a manifest of what it finished and `--resume` can trust those files' hashes.

use super::scene::Settings;
use super::store::write_atomic;
use super::{FarmError, FrameRange, Result, Shard};
use std::path::{Path, PathBuf};

/// The `format` of the manifests this version writes and reads.
pub const FORMAT: &str = "limner-farm-manifest/1";

/// `manifest-I.json`.
pub fn manifest_file_name(index: u32) -> String {
    format!("manifest-{index}.json")
}

/// One rendered frame.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct FrameEntry {
    /// The frame number.
    pub frame: u64,
    /// Its file, relative to the manifest's directory.
    pub file: String,
    /// [`super::store::pixel_sha256`] of its pixels.
    pub sha256: String,
    /// Milliseconds to render it (scene update and pipeline; for a scene that replays,
    /// the frames replayed before it too), `None` when the file was
    /// found complete by `--resume` without a recorded time.
    pub render_ms: Option<f64>,
    /// Milliseconds to encode and write the PNG.
    pub write_ms: Option<f64>,
    /// Whether a `--resume` run kept the file an earlier run had written.
    pub reused: bool,
}

/// A frame that could not be rendered or written.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct FailedFrame {
    /// The frame number.
    pub frame: u64,
    /// The error.
    pub error: String,
}

/// A shard's manifest.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Manifest {
    /// [`FORMAT`].
    pub format: String,
    /// The limner version that rendered the frames.
    pub limner_version: String,
    /// Which shard this is.
    pub shard: Shard,
    /// How frames are split among shards (`contiguous`).
    pub split: String,
    /// This shard's frames (a part of `settings.frames`).
    pub shard_frames: FrameRange,
    /// What decides the pixels.
    pub settings: Settings,
    /// Whether every frame of the shard is listed in `frames` (the task finished).
    pub complete: bool,
    /// The frames written, in frame order.
    pub frames: Vec<FrameEntry>,
    /// The frames that failed.
    pub failed: Vec<FailedFrame>,
}

impl Manifest {
    /// An empty manifest for `shard` of `settings`.
    pub fn new(settings: Settings, shard: Shard) -> Self {
        Self {
            format: FORMAT.to_owned(),
            limner_version: env!("CARGO_PKG_VERSION").to_owned(),
            shard,
            split: "contiguous".to_owned(),
            shard_frames: shard.frames(settings.frames),
            settings,
            complete: false,
            frames: Vec::new(),
            failed: Vec::new(),
        }
    }

    /// Reads and checks a manifest file.
    pub fn read(path: &Path) -> Result<Self> {
        let bad = |message: String| FarmError::Manifest {
            path: path.to_owned(),
            message,
        };
        let text = std::fs::read_to_string(path).map_err(|e| FarmError::io(path, e))?;
        let value: serde_json::Value =
            serde_json::from_str(&text).map_err(|e| bad(format!("not JSON: {e}")))?;
        match value.get("format").and_then(|f| f.as_str()) {
            Some(FORMAT) => {}
            Some(other) => return Err(bad(format!("format {other:?}, expected {FORMAT:?}"))),
            None => return Err(bad("not a limner manifest (no \"format\")".into())),
        }
        let manifest: Manifest =
            serde_json::from_value(value).map_err(|e| bad(format!("invalid: {e}")))?;
        if manifest.shard.count == 0 || manifest.shard.index >= manifest.shard.count {
            return Err(bad(format!("invalid shard {}", manifest.shard)));
        }
        for (i, entry) in manifest.frames.iter().enumerate() {
            if entry.sha256.len() != 64
                || !entry
                    .sha256
                    .bytes()
                    .all(|b| matches!(b, b'0'..=b'9' | b'a'..=b'f'))
            {
                return Err(bad(format!(
                    "frames[{i}].sha256 {:?} is not a SHA-256 in lowercase hex",
                    entry.sha256
                )));
            }
        }
        if manifest.settings.frames.is_empty()
            || manifest.shard_frames != manifest.shard.frames(manifest.settings.frames)
        {
            return Err(bad(format!(
                "shard {} of frames {} cannot be frames {}",
                manifest.shard, manifest.settings.frames, manifest.shard_frames
            )));
        }
        Ok(manifest)
    }

    /// Writes the manifest atomically as `dir/manifest-I.json`; returns the path.
    pub fn write(&self, dir: &Path) -> Result<PathBuf> {
        let path = dir.join(manifest_file_name(self.shard.index));
        let json = serde_json::to_vec_pretty(self).map_err(|e| FarmError::io(&path, e))?;
        write_atomic(&path, |out| {
            use std::io::Write;
            out.write_all(&json)?;
            out.write_all(b"\n")
        })?;
        Ok(path)
    }

    /// The recorded entry for `frame`.
    pub fn entry(&self, frame: u64) -> Option<&FrameEntry> {
        self.frames.iter().find(|e| e.frame == frame)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::farm::scene::Source;

    fn settings() -> Settings {
        Settings {
            source: Source::Builtin {
                name: "spinning_cube".into(),
                triangles: 1000,
            },
            width: 16,
            height: 8,
            backend: "cpu".into(),
            time: 0.25,
            fps: 24.0,
            frames: FrameRange { start: 0, end: 10 },
            shadows: None,
            tonemap: None,
            exposure: 0.0,
            environment: None,
            environment_background: false,
            mipmaps: true,
            msaa: 1,
            ssaa: 1,
        }
    }

    #[test]
    fn manifests_round_trip_and_reject_what_is_not_theirs() {
        let dir = std::env::temp_dir().join(format!("limner-manifest-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let mut m = Manifest::new(settings(), Shard::new(1, 3).unwrap());
        assert_eq!(m.shard_frames, FrameRange { start: 3, end: 6 });
        m.frames.push(FrameEntry {
            frame: 3,
            file: "frame_000003.png".into(),
            sha256: "ab".repeat(32),
            render_ms: Some(1.5),
            write_ms: Some(0.5),
            reused: false,
        });
        let path = m.write(&dir).unwrap();
        assert_eq!(path.file_name().unwrap(), "manifest-1.json");
        assert_eq!(Manifest::read(&path).unwrap(), m);
        let text = std::fs::read_to_string(&path).unwrap();
        for key in [
            "\"limner_version\"",
            "\"sha256\"",
            "\"render_ms\"",
            "\"settings\"",
            "\"fps\"",
        ] {
            assert!(text.contains(key), "{key} missing from {text}");
        }

        let write = |text: &str| {
            std::fs::write(&path, text).unwrap();
            Manifest::read(&path).unwrap_err().to_string()
        };
        assert!(write("{").contains("not JSON"));
        assert!(write("{}").contains("not a limner manifest"));
        assert!(write(r#"{"format":"other/2"}"#).contains("other/2"));
        assert!(write(r#"{"format":"limner-farm-manifest/1"}"#).contains("invalid"));
        let mut wrong = m.clone();
        wrong.shard_frames = FrameRange { start: 0, end: 4 };
        let err = write(&serde_json::to_string(&wrong).unwrap());
        assert!(err.contains("cannot be frames 0..4"), "{err}");
        let mut wrong = m.clone();
        wrong.frames[0].sha256 = "é".repeat(32);
        let err = write(&serde_json::to_string(&wrong).unwrap());
        assert!(err.contains("frames[0].sha256"), "{err}");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
