//! The render target's size and the finished frame: sRGB RGBA8 color plus depth, in memory.

use crate::error::{LimnerError, Result};
use crate::pipeline::RowSpan;
use bevy_ecs::prelude::*;
use rayon::prelude::*;
use std::path::Path;
use std::sync::Arc;

/// Largest target side accepted (keeps every buffer index and fixed-point coordinate in range).
pub const MAX_TARGET_SIDE: u32 = 8192;

/// The size of the image the pipeline renders.
#[derive(Resource, Debug, Clone, Copy, PartialEq, Eq)]
pub struct RenderTarget {
    width: u32,
    height: u32,
}

impl RenderTarget {
    /// A target of `width × height` pixels; both sides in `1..=MAX_TARGET_SIDE`, and its
    /// buffers within [`crate::limits::MAX_FRAME_BYTES`] (checked before any is allocated).
    pub fn new(width: u32, height: u32) -> Result<Self> {
        if width == 0 || height == 0 || width > MAX_TARGET_SIDE || height > MAX_TARGET_SIDE {
            return Err(LimnerError::InvalidSize {
                width,
                height,
                max: MAX_TARGET_SIDE,
            });
        }
        crate::limits::check_frame(width, height, 1)?;
        Ok(Self { width, height })
    }

    /// Width in pixels.
    pub fn width(&self) -> u32 {
        self.width
    }

    /// Height in pixels.
    pub fn height(&self) -> u32 {
        self.height
    }

    /// Number of pixels.
    pub fn pixel_count(&self) -> usize {
        self.width as usize * self.height as usize
    }
}

/// How Output turns linear color into bytes.
#[derive(Resource, Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum OutputEncoding {
    /// sRGB-encoded (what images and screens expect).
    #[default]
    Srgb,
    /// Linear values written straight to UNORM bytes (data, and benchmarks whose peers do so).
    Linear,
}

/// A finished frame: sRGB-encoded RGBA8 color, rows top to bottom, and the depth buffer
/// (clip-space depth in `[0, 1]`, 1.0 where nothing was drawn).
#[derive(Resource, Debug, Clone, Default)]
pub struct Frame {
    width: u32,
    height: u32,
    color: Vec<u8>,
    /// Shared with Rasterization's buffer where the CPU pipeline wrote it (no copy); copied
    /// on write where a caller keeps a clone of the frame.
    depth: Arc<Vec<f32>>,
    /// Where the last [`Frame::redraw`] left a uniform background; `None` once anything
    /// else may have written the color.
    background: Option<Background>,
}

/// Two frames are equal when their pixels are: what a writer knows about the background
/// does not count.
impl PartialEq for Frame {
    fn eq(&self, other: &Self) -> bool {
        (self.width, self.height) == (other.width, other.height)
            && self.color == other.color
            && self.depth == other.depth
    }
}

/// A frame's uniform background: in row `y`, every pixel outside `spans[y]` has color
/// `color`. [`Frame::redraw`] keeps it so that each frame rewrites only the columns that
/// were drawn this frame or the last one; nothing outside this module can change the
/// color without forgetting it, so it is always true of the buffer.
#[derive(Debug, Clone, PartialEq, Eq)]
struct Background {
    /// The encoded background color.
    color: [u8; 4],
    /// Per row, the columns that may differ from the background.
    spans: Vec<RowSpan>,
}

impl Frame {
    /// Resizes the buffers for a `width × height` frame, reusing their allocations (and
    /// forgetting the background when the size changes).
    pub fn resize(&mut self, width: u32, height: u32) {
        let n = width as usize * height as usize;
        if (width, height) != (self.width, self.height) {
            self.background = None;
        }
        self.width = width;
        self.height = height;
        self.color.resize(n * 4, 0);
        if self.depth.len() != n {
            Arc::make_mut(&mut self.depth).resize(n, 1.0);
        }
    }

    /// Width in pixels.
    pub fn width(&self) -> u32 {
        self.width
    }

    /// Height in pixels.
    pub fn height(&self) -> u32 {
        self.height
    }

    /// Tightly packed sRGB RGBA8 bytes, row-major, top row first.
    pub fn color(&self) -> &[u8] {
        &self.color
    }

    /// Mutable color bytes (for the Output stage).
    pub fn color_mut(&mut self) -> &mut [u8] {
        self.background = None;
        &mut self.color
    }

    /// Redraws the color where it may have changed, each row showing `clear` outside the
    /// columns its writer draws: what the CPU pipeline's Output does every frame. The rows
    /// are handed out in bands of `rows_per_band` (top to bottom within a band), `band`
    /// being called once per band, in parallel on the current rayon pool; each
    /// [`RedrawRow`] says which columns it draws ([`RedrawRow::draw`]) and gets their bytes.
    ///
    /// Only the pixels that may not show `clear` yet are set to it: the frame remembers,
    /// per row, the columns the last `redraw` drew, as long as nothing else wrote the color
    /// ([`color_mut`](Self::color_mut), a new size) and the clear color stays the same.
    /// A row whose writer does not call [`RedrawRow::draw`] keeps its pixels.
    pub fn redraw<F>(&mut self, clear: [u8; 4], rows_per_band: usize, band: F)
    where
        F: Fn(RedrawRows<'_>) + Sync + Send,
    {
        let (width, height) = (self.width, self.height as usize);
        // Taken for the duration: should `band` panic, the frame knows no background.
        let mut kept = match self.background.take() {
            Some(b) if b.color == clear && b.spans.len() == height => b.spans,
            _ => vec![RowSpan::full(width); height],
        };
        if width == 0 || height == 0 {
            return;
        }
        let rows_per_band = rows_per_band.max(1);
        let row_bytes = width as usize * 4;
        self.color
            .par_chunks_mut(row_bytes * rows_per_band)
            .zip(kept.par_chunks_mut(rows_per_band))
            .enumerate()
            .for_each(|(i, (bytes, kept))| {
                band(RedrawRows {
                    rows: bytes.chunks_exact_mut(row_bytes).zip(kept.iter_mut()),
                    y: i * rows_per_band,
                    width,
                    clear,
                })
            });
        self.background = Some(Background {
            color: clear,
            spans: kept,
        });
    }

    /// Shows `depth` as the frame's depth buffer, shared rather than copied (the CPU
    /// pipeline's Output shows Rasterization's buffer this way). A buffer of another length
    /// than the frame's pixels is copied, cut or padded with 1.0.
    pub fn show_depth(&mut self, depth: &Arc<Vec<f32>>) {
        self.depth = Arc::clone(depth);
        let n = self.width as usize * self.height as usize;
        if self.depth.len() != n {
            Arc::make_mut(&mut self.depth).resize(n, 1.0);
        }
    }

    /// Depth per pixel, row-major.
    pub fn depth(&self) -> &[f32] {
        &self.depth
    }

    /// Mutable depth (for the Output stage).
    pub fn depth_mut(&mut self) -> &mut [f32] {
        self.background = None;
        Arc::make_mut(&mut self.depth).as_mut_slice()
    }

    /// The RGBA8 pixel at column `x`, row `y`; `None` outside the frame.
    pub fn pixel(&self, x: u32, y: u32) -> Option<[u8; 4]> {
        if x >= self.width || y >= self.height {
            return None;
        }
        let i = (y as usize * self.width as usize + x as usize) * 4;
        Some([
            self.color[i],
            self.color[i + 1],
            self.color[i + 2],
            self.color[i + 3],
        ])
    }

    /// The depth at column `x`, row `y`; `None` outside the frame.
    pub fn depth_at(&self, x: u32, y: u32) -> Option<f32> {
        (x < self.width && y < self.height)
            .then(|| self.depth[y as usize * self.width as usize + x as usize])
    }

    /// Writes the color as an RGBA PNG file.
    pub fn save_png(&self, path: impl AsRef<Path>) -> Result<()> {
        let path = path.as_ref();
        image::save_buffer_with_format(
            path,
            &self.color,
            self.width,
            self.height,
            image::ExtendedColorType::Rgba8,
            image::ImageFormat::Png,
        )
        .map_err(|e| LimnerError::from_image(path, e))
    }
}

/// The rows of one band of a [`Frame::redraw`], top to bottom.
pub struct RedrawRows<'a> {
    rows: std::iter::Zip<std::slice::ChunksExactMut<'a, u8>, std::slice::IterMut<'a, RowSpan>>,
    y: usize,
    width: u32,
    clear: [u8; 4],
}

impl<'a> Iterator for RedrawRows<'a> {
    type Item = RedrawRow<'a>;

    fn next(&mut self) -> Option<RedrawRow<'a>> {
        let (bytes, kept) = self.rows.next()?;
        let row = RedrawRow {
            y: self.y,
            width: self.width,
            clear: self.clear,
            bytes,
            kept,
        };
        self.y += 1;
        Some(row)
    }
}

/// One row of a [`Frame::redraw`].
pub struct RedrawRow<'a> {
    y: usize,
    width: u32,
    clear: [u8; 4],
    bytes: &'a mut [u8],
    /// The columns that may differ from `clear`.
    kept: &'a mut RowSpan,
}

impl<'a> RedrawRow<'a> {
    /// The row's index, from the top.
    pub fn y(&self) -> usize {
        self.y
    }

    /// Draws the columns of `drawn` (cut to the row): every pixel outside them is set to
    /// the clear color where it may not hold it yet, and the RGBA8 bytes of `drawn`'s
    /// columns are returned (from column `drawn.start`) for the caller to write.
    pub fn draw(self, drawn: RowSpan) -> &'a mut [u8] {
        let drawn = RowSpan::between(drawn.start.min(self.width), drawn.end.min(self.width));
        for part in self.kept.outside(drawn) {
            self.bytes[part.start * 4..part.end * 4]
                .as_chunks_mut::<4>()
                .0
                .fill(self.clear);
        }
        *self.kept = drawn;
        let span = drawn.range();
        &mut self.bytes[span.start * 4..span.end * 4]
    }
}

/// Writes frames one by one into an animated GIF (256-color palette per frame, looping).
pub struct GifWriter {
    path: std::path::PathBuf,
    encoder: image::codecs::gif::GifEncoder<std::io::BufWriter<std::fs::File>>,
    delay: image::Delay,
}

impl std::fmt::Debug for GifWriter {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("GifWriter")
            .field("path", &self.path)
            .finish_non_exhaustive()
    }
}

impl GifWriter {
    /// Creates the file; frames will show for `1/fps` seconds each (GIF rounds to 10 ms).
    pub fn create(path: impl AsRef<Path>, fps: f32) -> Result<Self> {
        let path = path.as_ref().to_owned();
        if !(fps > 0.0 && fps.is_finite()) {
            return Err(LimnerError::InvalidParameter {
                name: "fps",
                value: fps.to_string(),
                expected: "finite and > 0",
            });
        }
        let file = std::fs::File::create(&path).map_err(|e| LimnerError::Io {
            path: path.clone(),
            message: e.to_string(),
        })?;
        let mut encoder = image::codecs::gif::GifEncoder::new(std::io::BufWriter::new(file));
        let gif_error = |e: image::ImageError, path: &Path| LimnerError::Image {
            path: path.to_owned(),
            message: e.to_string(),
        };
        encoder
            .set_repeat(image::codecs::gif::Repeat::Infinite)
            .map_err(|e| gif_error(e, &path))?;
        let delay = image::Delay::from_numer_denom_ms((1000.0 / fps).round().max(10.0) as u32, 1);
        Ok(Self {
            path,
            encoder,
            delay,
        })
    }

    /// Appends one frame.
    pub fn add(&mut self, frame: &Frame) -> Result<()> {
        let buffer = image::RgbaImage::from_raw(frame.width, frame.height, frame.color.clone())
            .ok_or_else(|| LimnerError::Image {
                path: self.path.clone(),
                message: "frame buffer has the wrong size".into(),
            })?;
        self.encoder
            .encode_frame(image::Frame::from_parts(buffer, 0, 0, self.delay))
            .map_err(|e| LimnerError::Image {
                path: self.path.clone(),
                message: e.to_string(),
            })
    }
}
