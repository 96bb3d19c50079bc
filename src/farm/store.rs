//! Frame files in a render directory: their names, atomic writes, the pixel hash, and
//! whether a file already there can be kept (`--resume`).
//!
//! Every file is written to a hidden `.NAME.partial` beside its final name and renamed
//! over it once complete and synced, so a task killed at any moment leaves either the
//! whole frame or no `frame_*.png` at all, never a truncated PNG that a later reader
//! (or `--resume`) would take for a frame.

use super::{FarmError, Result};
use sha2::{Digest, Sha256};
use std::path::{Path, PathBuf};

/// The file name of frame `frame`: `frame_000123.png` (six digits, more when needed), so
/// names sort in frame order and do not depend on the shard that wrote them.
pub fn frame_file_name(frame: u64) -> String {
    format!("frame_{frame:06}.png")
}

/// The frame number of a file named like [`frame_file_name`], if it is one.
pub fn parse_frame_file_name(name: &str) -> Option<u64> {
    let digits = name.strip_prefix("frame_")?.strip_suffix(".png")?;
    (digits.len() >= 6 && digits.bytes().all(|b| b.is_ascii_digit()))
        .then(|| digits.parse().ok())
        .flatten()
        .filter(|&f| frame_file_name(f) == name)
}

/// The SHA-256 of an image's pixels, in lowercase hex: of the width and height (u32,
/// little-endian) followed by the tightly packed RGBA8 bytes. Hashing pixels rather than
/// the PNG file makes the hash independent of the PNG encoder and its settings.
pub fn pixel_sha256(width: u32, height: u32, rgba: &[u8]) -> String {
    let mut hasher = Sha256::new();
    hasher.update(width.to_le_bytes());
    hasher.update(height.to_le_bytes());
    hasher.update(rgba);
    hasher
        .finalize()
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}

/// Writes a file atomically: `write` fills a hidden `.NAME.partial` file in the same
/// directory, which is synced and renamed to `path`; on any error the partial file is
/// removed and `path` is left as it was.
pub fn write_atomic(
    path: &Path,
    write: impl FnOnce(&mut std::io::BufWriter<std::fs::File>) -> std::io::Result<()>,
) -> Result<()> {
    let partial = partial_path(path)?;
    let result = (|| {
        let file = std::fs::File::create(&partial)?;
        let mut out = std::io::BufWriter::new(file);
        write(&mut out)?;
        let file = out.into_inner().map_err(|e| e.into_error())?;
        file.sync_all()?;
        drop(file);
        std::fs::rename(&partial, path)
    })();
    result.map_err(|e| {
        let _ = std::fs::remove_file(&partial);
        FarmError::io(path, e)
    })
}

/// Where [`write_atomic`] writes `path` before renaming it.
pub fn partial_path(path: &Path) -> Result<PathBuf> {
    let name = path
        .file_name()
        .and_then(|n| n.to_str())
        .ok_or_else(|| FarmError::io(path, "not a file name"))?;
    Ok(path.with_file_name(format!(".{name}.partial")))
}

/// Encodes RGBA8 pixels as a PNG and writes it atomically to `path`.
pub fn write_png(path: &Path, width: u32, height: u32, rgba: &[u8]) -> Result<()> {
    write_atomic(path, |out| {
        use image::ImageEncoder;
        image::codecs::png::PngEncoder::new(out)
            .write_image(rgba, width, height, image::ExtendedColorType::Rgba8)
            .map_err(std::io::Error::other)
    })
}

/// A decoded frame file.
#[derive(Debug, Clone)]
pub struct DecodedFrame {
    /// The pixels.
    pub image: image::RgbaImage,
    /// Their [`pixel_sha256`].
    pub sha256: String,
}

/// Reads and fully decodes an image file, and hashes its pixels.
pub fn read_frame(path: &Path) -> Result<DecodedFrame> {
    let image = image::ImageReader::open(path)
        .map_err(|e| FarmError::io(path, e))?
        .with_guessed_format()
        .map_err(|e| FarmError::io(path, e))?
        .decode()
        .map_err(|e| FarmError::io(path, format!("not a complete image: {e}")))?
        .to_rgba8();
    let sha256 = pixel_sha256(image.width(), image.height(), image.as_raw());
    Ok(DecodedFrame { image, sha256 })
}

/// The frame file at `path` if `--resume` can keep it, else why not: it must decode
/// completely, have the expected size, and, where the shard's previous manifest recorded a
/// hash for it, have exactly those pixels.
pub fn keepable(
    path: &Path,
    (width, height): (u32, u32),
    recorded: Option<&str>,
) -> std::result::Result<DecodedFrame, String> {
    let frame = read_frame(path).map_err(|e| e.to_string())?;
    let (w, h) = frame.image.dimensions();
    if (w, h) != (width, height) {
        return Err(format!("is {w}x{h}, expected {width}x{height}"));
    }
    if let Some(hash) = recorded
        && hash != frame.sha256
    {
        return Err(format!("pixels do not match the manifest's SHA-256 {hash}"));
    }
    Ok(frame)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::Write;

    fn temp_dir(name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("limner-store-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        dir
    }

    #[test]
    fn frame_names_are_fixed_width_and_round_trip() {
        assert_eq!(frame_file_name(123), "frame_000123.png");
        assert_eq!(frame_file_name(12_345_678), "frame_12345678.png");
        for f in [0, 1, 999_999, 1_000_000, u64::MAX] {
            assert_eq!(parse_frame_file_name(&frame_file_name(f)), Some(f));
        }
        for other in [
            "frame_12.png",
            "frame_0000123.png",
            "frame_00001a.png",
            "x.png",
            "frame_000001.gif",
        ] {
            assert_eq!(parse_frame_file_name(other), None, "{other}");
        }
    }

    #[test]
    fn the_pixel_hash_covers_size_and_every_byte() {
        let pixels = vec![7u8; 4 * 6];
        let base = pixel_sha256(2, 3, &pixels);
        assert_eq!(base.len(), 64);
        assert_ne!(base, pixel_sha256(3, 2, &pixels), "the size is hashed");
        let mut changed = pixels.clone();
        changed[23] ^= 1;
        assert_ne!(base, pixel_sha256(2, 3, &changed));
        // The known SHA-256 of 8 zero bytes (width 0, height 0, no pixels).
        assert_eq!(
            pixel_sha256(0, 0, &[]),
            "af5570f5a1810b7af78caf4bc70a660f0df51e42baf91d4de5b2328de0e83dfc"
        );
    }

    #[test]
    fn a_write_that_fails_midway_leaves_neither_a_frame_nor_a_partial_file() {
        let dir = temp_dir("abort");
        let path = dir.join(frame_file_name(3));
        let err = write_atomic(&path, |out| {
            out.write_all(&[0x89, b'P', b'N', b'G'])?;
            Err(std::io::Error::other("killed"))
        })
        .unwrap_err();
        assert!(err.to_string().contains("killed"), "{err}");
        assert!(!path.exists());
        assert!(!partial_path(&path).unwrap().exists());
        assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 0);

        // An earlier complete frame survives a failed rewrite untouched.
        write_png(&path, 2, 1, &[1, 2, 3, 255, 4, 5, 6, 255]).unwrap();
        let before = std::fs::read(&path).unwrap();
        write_atomic(&path, |out| {
            out.write_all(b"half")?;
            Err(std::io::Error::other("killed"))
        })
        .unwrap_err();
        assert_eq!(std::fs::read(&path).unwrap(), before);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn resume_keeps_only_complete_frames_of_the_right_size_and_pixels() {
        let dir = temp_dir("resume");
        let path = dir.join(frame_file_name(0));
        let pixels: Vec<u8> = (0..4 * 4 * 3).map(|i| i as u8).collect();
        write_png(&path, 4, 3, &pixels).unwrap();
        let hash = pixel_sha256(4, 3, &pixels);
        assert_eq!(keepable(&path, (4, 3), Some(&hash)).unwrap().sha256, hash);
        assert_eq!(keepable(&path, (4, 3), None).unwrap().sha256, hash);
        assert_eq!(read_frame(&path).unwrap().sha256, hash);

        let why = keepable(&path, (4, 4), None).unwrap_err();
        assert!(why.contains("4x3"), "{why}");
        let why = keepable(&path, (4, 3), Some(&"0".repeat(64))).unwrap_err();
        assert!(why.contains("SHA-256"), "{why}");

        // A truncated PNG (what a non-atomic writer leaves behind) does not decode.
        let bytes = std::fs::read(&path).unwrap();
        std::fs::write(&path, &bytes[..bytes.len() / 2]).unwrap();
        let why = keepable(&path, (4, 3), None).unwrap_err();
        assert!(why.contains("not a complete image"), "{why}");
        assert!(keepable(&dir.join("absent.png"), (4, 3), None).is_err());
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
