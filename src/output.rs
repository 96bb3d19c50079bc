//! Rendering an animation to files from code: a PNG sequence, an animated GIF, or a
//! contact sheet of frames, with an opt-in progress callback. Frame 0 is the scene as it
//! is; each later frame first advances the clock by `1/fps` (`App::update`), as the
//! examples and `limner render --frames` do.

use crate::engine::{App, Frame, GifWriter};
use crate::{LimnerError, Result};
use std::path::{Path, PathBuf};

/// How far a recording is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Progress {
    /// Frames finished.
    pub done: u32,
    /// Frames in the recording.
    pub total: u32,
}

/// Renders `frames` frames at `fps` and hands each to a sink (a directory of PNGs, a GIF).
pub struct Recorder<'a> {
    frames: u32,
    fps: f32,
    progress: Option<Box<dyn FnMut(Progress) + 'a>>,
}

impl std::fmt::Debug for Recorder<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Recorder")
            .field("frames", &self.frames)
            .field("fps", &self.fps)
            .finish_non_exhaustive()
    }
}

impl<'a> Recorder<'a> {
    /// A recording of `frames` frames at `fps` frames per second (finite, > 0).
    pub fn new(frames: u32, fps: f32) -> Result<Self> {
        if !(fps > 0.0 && fps.is_finite()) {
            return Err(LimnerError::InvalidParameter {
                name: "fps",
                value: fps.to_string(),
                expected: "finite and > 0",
            });
        }
        Ok(Self {
            frames,
            fps,
            progress: None,
        })
    }

    /// Calls `callback` after every frame (opt-in; nothing is printed otherwise).
    pub fn on_progress(mut self, callback: impl FnMut(Progress) + 'a) -> Self {
        self.progress = Some(Box::new(callback));
        self
    }

    /// Renders every frame and gives it, with its number, to `sink`.
    pub fn record(
        &mut self,
        app: &mut App,
        mut sink: impl FnMut(u32, &Frame) -> Result<()>,
    ) -> Result<()> {
        for i in 0..self.frames {
            if i > 0 {
                app.update(1.0 / self.fps)?;
            }
            sink(i, app.render()?)?;
            if let Some(callback) = &mut self.progress {
                callback(Progress {
                    done: i + 1,
                    total: self.frames,
                });
            }
        }
        Ok(())
    }

    /// Writes `dir/frame_000000.png`, ... (the directory is created) and returns the paths.
    pub fn png_sequence(&mut self, app: &mut App, dir: impl AsRef<Path>) -> Result<Vec<PathBuf>> {
        let dir = dir.as_ref();
        std::fs::create_dir_all(dir).map_err(|e| LimnerError::Io {
            path: dir.to_owned(),
            message: e.to_string(),
        })?;
        let mut paths = Vec::with_capacity(self.frames as usize);
        self.record(app, |i, frame| {
            let path = dir.join(format!("frame_{i:06}.png"));
            frame.save_png(&path)?;
            paths.push(path);
            Ok(())
        })?;
        Ok(paths)
    }

    /// Writes a looping GIF of the frames, each shown `1/fps` s (GIF rounds to 10 ms).
    pub fn gif(&mut self, app: &mut App, path: impl AsRef<Path>) -> Result<()> {
        let mut gif = GifWriter::create(path, self.fps)?;
        self.record(app, |_, frame| gif.add(frame))
    }
}

/// A contact sheet of PNG `frames` (a grid of thumbnails `thumb_width` wide, `columns`
/// per row or about square), written to `path`; returns its size. The same sheet as
/// `limner assemble -o sheet.png` ([`crate::farm::sheet::contact_sheet`]).
pub fn contact_sheet(
    frames: &[PathBuf],
    path: impl AsRef<Path>,
    columns: Option<u32>,
    thumb_width: u32,
) -> std::result::Result<(u32, u32), crate::farm::FarmError> {
    crate::farm::sheet::write_contact_sheet(path.as_ref(), frames, columns, thumb_width)
}

/// A looping GIF of PNG `frames` at `fps`, written atomically (what `limner assemble -o
/// anim.gif` writes, [`crate::farm::sheet::write_gif`]).
pub fn gif_from_pngs(
    frames: &[PathBuf],
    path: impl AsRef<Path>,
    fps: f32,
) -> std::result::Result<(), crate::farm::FarmError> {
    crate::farm::sheet::write_gif(path.as_ref(), frames, fps)
}
