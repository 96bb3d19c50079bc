//! What `assemble` makes of a verified render directory: the animation as a GIF, or a
//! contact sheet (every frame downscaled into one grid image, to see a whole farm run at
//! a glance).

use super::store::write_atomic;
use super::{FarmError, Result};
use std::path::{Path, PathBuf};

/// Which output a path asks for, by its extension.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum OutputKind {
    /// `.gif`: the animation.
    Gif,
    /// `.png`: a contact sheet.
    ContactSheet,
}

impl OutputKind {
    /// The kind `path` names, or a usage error.
    pub fn of(path: &Path) -> Result<Self> {
        match path
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase)
            .as_deref()
        {
            Some("gif") => Ok(Self::Gif),
            Some("png") => Ok(Self::ContactSheet),
            _ => Err(FarmError::Usage(format!(
                "{}: the output must be a .gif (the animation) or a .png (a contact sheet)",
                path.display()
            ))),
        }
    }
}

/// Writes `frames` (PNG files, in order) as a looping GIF at `fps`, atomically.
pub fn write_gif(path: &Path, frames: &[PathBuf], fps: f32) -> Result<()> {
    let delay = image::Delay::from_numer_denom_ms((1000.0 / fps).round().max(10.0) as u32, 1);
    let mut failure = None;
    write_atomic(path, |out| {
        let mut encoder = image::codecs::gif::GifEncoder::new(out);
        encoder
            .set_repeat(image::codecs::gif::Repeat::Infinite)
            .map_err(std::io::Error::other)?;
        for frame in frames {
            let image = match super::store::read_frame(frame) {
                Ok(decoded) => decoded.image,
                Err(e) => {
                    failure = Some(e);
                    return Err(std::io::Error::other("a frame could not be read"));
                }
            };
            encoder
                .encode_frame(image::Frame::from_parts(image, 0, 0, delay))
                .map_err(std::io::Error::other)?;
        }
        Ok(())
    })
    .map_err(|e| failure.unwrap_or(e))
}

/// A grid of `frames` downscaled to `thumb_width` pixels wide (aspect kept), `columns`
/// per row (default: about square), 2-pixel gaps, on a dark background.
pub fn contact_sheet(
    frames: &[PathBuf],
    columns: Option<u32>,
    thumb_width: u32,
) -> Result<image::RgbaImage> {
    let gap = 2u32;
    let first = match frames.first() {
        Some(path) => super::store::read_frame(path)?.image,
        None => return Err(FarmError::Usage("no frames for a contact sheet".into())),
    };
    let n = frames.len() as u32;
    let columns = columns
        .unwrap_or_else(|| (f64::from(n).sqrt().ceil() as u32).max(1))
        .clamp(1, n);
    let rows = n.div_ceil(columns);
    let tw = thumb_width.clamp(1, first.width());
    let th = ((u64::from(first.height()) * u64::from(tw)).div_ceil(u64::from(first.width()))
        as u32)
        .max(1);
    let width = u64::from(columns) * u64::from(tw + gap) + u64::from(gap);
    let height = u64::from(rows) * u64::from(th + gap) + u64::from(gap);
    if width * height > 1 << 28 {
        return Err(FarmError::Usage(format!(
            "a contact sheet of {n} frames at {tw}x{th} would be {width}x{height}: pass a \
             smaller --thumb-width"
        )));
    }
    let mut sheet =
        image::RgbaImage::from_pixel(width as u32, height as u32, image::Rgba([16, 16, 20, 255]));
    for (i, path) in frames.iter().enumerate() {
        let image = if i == 0 {
            first.clone()
        } else {
            super::store::read_frame(path)?.image
        };
        let thumb = image::imageops::resize(&image, tw, th, image::imageops::FilterType::Triangle);
        let (col, row) = (i as u32 % columns, i as u32 / columns);
        image::imageops::replace(
            &mut sheet,
            &thumb,
            i64::from(gap + col * (tw + gap)),
            i64::from(gap + row * (th + gap)),
        );
    }
    Ok(sheet)
}

/// Writes a [`contact_sheet`] as a PNG, atomically.
pub fn write_contact_sheet(
    path: &Path,
    frames: &[PathBuf],
    columns: Option<u32>,
    thumb_width: u32,
) -> Result<(u32, u32)> {
    let sheet = contact_sheet(frames, columns, thumb_width)?;
    super::store::write_png(path, sheet.width(), sheet.height(), sheet.as_raw())?;
    Ok(sheet.dimensions())
}
