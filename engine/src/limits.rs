//! The sizes limner accepts, checked before anything of that size is allocated, so that a
//! hostile or broken input (an image header claiming 60 000² pixels, a glTF accessor of 10⁹
//! vertices, a frame of 8192² pixels) fails with a typed error instead of
//! exhausting memory. docs/RELIABILITY.md lists them.
//!
//! Every image decoder goes through [`decode_image`]: the header's dimensions are read and
//! checked ([`check_image_size`]) before the pixels are decoded, and the decoder itself runs
//! under `image::Limits` as a second fence (its intermediate buffers included).

use crate::error::{LimnerError, Result};
use std::io::Cursor;
use std::path::Path;

/// Largest side of an image or texture, in texels (also [`crate::texture::MAX_TEXTURE_SIDE`]).
pub const MAX_IMAGE_SIDE: u32 = 16384;

/// Most texels of one decoded image: 2²⁶ (e.g. 8192², or 16384 × 4096), 256 MiB as RGBA8.
pub const MAX_IMAGE_PIXELS: u64 = 1 << 26;

/// Most bytes a decoder may allocate at once (a 16-bit RGBA image of [`MAX_IMAGE_PIXELS`]).
pub const MAX_DECODER_ALLOC: u64 = MAX_IMAGE_PIXELS * 8;

/// Bytes the CPU pipeline keeps per pixel and sample of its target: linear color (16),
/// depth (4, and the frame's copy 4), triangle id (4), barycentrics (8), the RGBA8 frame (4)
/// and row spans' share, rounded up.
pub const FRAME_BYTES_PER_SAMPLE: u64 = 48;

/// Most bytes of one frame's per-pixel buffers ([`check_frame`]): 2 GiB, e.g. 8192 × 4096
/// pixels at one sample, or 4096² at two.
pub const MAX_FRAME_BYTES: u64 = 2 << 30;

/// Most triangles one view may submit (the visibility buffer names a triangle by a `u32`,
/// and a frame's vertex arrays are sized from this before drawing).
pub const MAX_FRAME_TRIANGLES: u64 = 1 << 28;

/// Most elements one glTF accessor may declare (vertices, indices, keyframes): 2²⁶,
/// so a file declaring 10⁹ vertices fails before any is read.
pub const MAX_ACCESSOR_ELEMENTS: u64 = 1 << 26;

/// Refuses an image whose sides exceed [`MAX_IMAGE_SIDE`] or whose texel count exceeds
/// [`MAX_IMAGE_PIXELS`]; `what` names it in the error.
pub fn check_image_size(what: &str, width: u32, height: u32) -> Result<()> {
    if width == 0 || height == 0 || width > MAX_IMAGE_SIDE || height > MAX_IMAGE_SIDE {
        return Err(LimnerError::InvalidSize {
            width,
            height,
            max: MAX_IMAGE_SIDE,
        });
    }
    let pixels = u64::from(width) * u64::from(height);
    if pixels > MAX_IMAGE_PIXELS {
        return Err(LimnerError::LimitExceeded {
            what: format!("{what} ({width}x{height})"),
            needed: pixels,
            limit: MAX_IMAGE_PIXELS,
            unit: "pixels",
        });
    }
    Ok(())
}

/// Refuses a render target of `width × height` pixels and `samples` samples per pixel whose
/// per-pixel buffers would exceed [`MAX_FRAME_BYTES`].
pub fn check_frame(width: u32, height: u32, samples: u32) -> Result<()> {
    let bytes = u64::from(width) * u64::from(height) * u64::from(samples.max(1));
    let bytes = bytes.saturating_mul(FRAME_BYTES_PER_SAMPLE);
    if bytes > MAX_FRAME_BYTES {
        return Err(LimnerError::LimitExceeded {
            what: format!("a {width}x{height} render target at {samples} samples"),
            needed: bytes,
            limit: MAX_FRAME_BYTES,
            unit: "bytes",
        });
    }
    Ok(())
}

/// Refuses a view that submits more than [`MAX_FRAME_TRIANGLES`] triangles.
pub fn check_triangles(triangles: u64) -> Result<()> {
    if triangles > MAX_FRAME_TRIANGLES {
        return Err(LimnerError::LimitExceeded {
            what: "the triangles of one view".into(),
            needed: triangles,
            limit: MAX_FRAME_TRIANGLES,
            unit: "triangles",
        });
    }
    Ok(())
}

/// Decodes an encoded image (PNG, JPEG, or any format the `image` crate was built with;
/// `format` when known, else guessed from the bytes). Its header's size is checked with
/// [`check_image_size`] before any pixel is decoded, and the decoder runs under
/// `image::Limits` ([`MAX_IMAGE_SIDE`], [`MAX_DECODER_ALLOC`]). `path` names the file (or
/// the file holding the image) in errors, `what` the image.
pub fn decode_image(
    path: &Path,
    what: &str,
    bytes: &[u8],
    format: Option<image::ImageFormat>,
) -> Result<image::DynamicImage> {
    let image_error = |e: image::ImageError| match LimnerError::from_image(path, e) {
        LimnerError::Image { path, message } => LimnerError::Image {
            path,
            message: format!("{what}: {message}"),
        },
        other => other,
    };
    let (width, height) = reader(path, what, bytes, format, false)?
        .into_dimensions()
        .map_err(image_error)?;
    check_image_size(what, width, height)?;
    reader(path, what, bytes, format, true)?
        .decode()
        .map_err(image_error)
}

/// A reader of `bytes`, its format given or guessed; under the image limits when
/// `limited` (the header is read without them, so that its size gets our typed error).
fn reader<'a>(
    path: &Path,
    what: &str,
    bytes: &'a [u8],
    format: Option<image::ImageFormat>,
    limited: bool,
) -> Result<image::ImageReader<Cursor<&'a [u8]>>> {
    let mut reader = image::ImageReader::new(Cursor::new(bytes));
    match format {
        Some(f) => reader.set_format(f),
        None => {
            reader = reader
                .with_guessed_format()
                .map_err(|e| LimnerError::Image {
                    path: path.to_owned(),
                    message: format!("{what}: {e}"),
                })?
        }
    }
    if limited {
        let mut limits = image::Limits::default();
        limits.max_image_width = Some(MAX_IMAGE_SIDE);
        limits.max_image_height = Some(MAX_IMAGE_SIDE);
        limits.max_alloc = Some(MAX_DECODER_ALLOC);
        reader.limits(limits);
    } else {
        reader.no_limits();
    }
    Ok(reader)
}

/// Reads and decodes the image file at `path` as [`decode_image`] does.
pub fn open_image(path: &Path) -> Result<image::DynamicImage> {
    let bytes = std::fs::read(path).map_err(|e| LimnerError::Image {
        path: path.to_owned(),
        message: format!("cannot read: {e}"),
    })?;
    let format = image::ImageFormat::from_path(path).ok();
    decode_image(path, "image", &bytes, format)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A PNG whose header claims `width × height` (and whose data is one row: a decoder
    /// that believed the header first would allocate the whole image).
    fn png_header(width: u32, height: u32) -> Vec<u8> {
        let mut small = Vec::new();
        image::RgbaImage::new(1, 1)
            .write_to(&mut Cursor::new(&mut small), image::ImageFormat::Png)
            .unwrap();
        // IHDR follows the 8-byte signature: length (4), type (4), width, height, ...
        small[16..20].copy_from_slice(&width.to_be_bytes());
        small[20..24].copy_from_slice(&height.to_be_bytes());
        // Its CRC covers type and data: recompute it so that only the size is hostile.
        let crc = crc32(&small[12..29]);
        small[29..33].copy_from_slice(&crc.to_be_bytes());
        small
    }

    fn crc32(bytes: &[u8]) -> u32 {
        let mut crc = !0u32;
        for &b in bytes {
            crc ^= u32::from(b);
            for _ in 0..8 {
                crc = if crc & 1 == 1 {
                    (crc >> 1) ^ 0xEDB8_8320
                } else {
                    crc >> 1
                };
            }
        }
        !crc
    }

    #[test]
    fn oversized_image_headers_are_refused_before_decoding() {
        let path = Path::new("hostile.png");
        let decode = |w, h| decode_image(path, "image", &png_header(w, h), None);
        assert!(decode(1, 1).is_ok());
        assert_eq!(
            decode(60_000, 2).unwrap_err(),
            LimnerError::InvalidSize {
                width: 60_000,
                height: 2,
                max: MAX_IMAGE_SIDE
            }
        );
        match decode(16384, 16384).unwrap_err() {
            LimnerError::LimitExceeded { needed, limit, .. } => {
                assert_eq!((needed, limit), (1 << 28, MAX_IMAGE_PIXELS));
            }
            other => panic!("{other}"),
        }
        // Within the limits, the truncated data is a decoding error, not a panic.
        assert!(matches!(
            decode(4096, 4096).unwrap_err(),
            LimnerError::Image { .. }
        ));
    }

    #[test]
    fn frame_and_triangle_budgets() {
        assert!(check_frame(8192, 4096, 1).is_ok());
        assert!(check_frame(4096, 4096, 2).is_ok());
        assert!(check_frame(4096, 4096, 4).is_err());
        assert!(matches!(
            check_frame(8192, 8192, 1),
            Err(LimnerError::LimitExceeded { unit: "bytes", .. })
        ));
        assert!(check_frame(8192, 4096, 2).is_err());
        assert!(check_triangles(MAX_FRAME_TRIANGLES).is_ok());
        assert!(check_triangles(MAX_FRAME_TRIANGLES + 1).is_err());
    }
}
