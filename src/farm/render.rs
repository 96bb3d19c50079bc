//! One shard's render loop: every frame of the shard rendered (or, with `resume`, kept
//! when the file already there is complete and matches), written atomically, and the
//! shard's manifest rewritten after each frame. A frame that fails is recorded and the
//! others still rendered; the shard then reports [`FarmError::FramesFailed`].

use super::manifest::{FailedFrame, FrameEntry, Manifest};
use super::scene::{Settings, Timeline};
use super::store::{frame_file_name, keepable, pixel_sha256, write_png};
use super::{FarmError, FrameRange, Result, Shard};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// A shard to render into a directory.
#[derive(Debug, Clone)]
pub struct ShardJob<'a> {
    /// What to render.
    pub settings: &'a Settings,
    /// Which part of `settings.frames`.
    pub shard: Shard,
    /// The render directory (created if missing), shared by all shards.
    pub dir: &'a Path,
    /// Keep frames already there that are complete and valid.
    pub resume: bool,
    /// Worker threads of the CPU pipeline.
    pub threads: Option<usize>,
}

/// What a shard did.
#[derive(Debug, Clone)]
pub struct ShardReport {
    /// The shard's frames.
    pub frames: FrameRange,
    /// Frames rendered by this run.
    pub rendered: Vec<u64>,
    /// Frames kept from an earlier run.
    pub reused: Vec<u64>,
    /// Files that were there but could not be kept, and why (they were rendered again).
    pub replaced: Vec<(u64, String)>,
    /// Frames that failed.
    pub failed: Vec<FailedFrame>,
    /// The manifest written.
    pub manifest: PathBuf,
}

/// Progress of a shard, for a progress bar.
pub trait Progress {
    /// Called once a frame is done (rendered, reused or failed).
    fn frame_done(&mut self, frame: u64);
}

impl<F: FnMut(u64)> Progress for F {
    fn frame_done(&mut self, frame: u64) {
        self(frame)
    }
}

/// Renders `job`'s shard. Returns the report when every frame was written; when some
/// failed, the manifest lists them and the error is [`FarmError::FramesFailed`].
pub fn render_shard(job: &ShardJob<'_>, mut progress: impl Progress) -> Result<ShardReport> {
    job.settings.validate()?;
    std::fs::create_dir_all(job.dir).map_err(|e| FarmError::io(job.dir, e))?;
    let mut manifest = Manifest::new(job.settings.clone(), job.shard);
    let manifest_path = job
        .dir
        .join(super::manifest::manifest_file_name(job.shard.index));
    let previous = if job.resume && manifest_path.exists() {
        let previous = Manifest::read(&manifest_path)?;
        if previous.settings != manifest.settings || previous.shard != manifest.shard {
            return Err(FarmError::Manifest {
                path: manifest_path,
                message: format!(
                    "was written for shard {} of {} with other settings than this render's \
                     (shard {} of {}); remove it, or render without --resume",
                    previous.shard, previous.settings.source, job.shard, job.settings.source
                ),
            });
        }
        Some(previous)
    } else {
        None
    };
    let frames = manifest.shard_frames;
    let mut report = ShardReport {
        frames,
        rendered: Vec::new(),
        reused: Vec::new(),
        replaced: Vec::new(),
        failed: Vec::new(),
        manifest: manifest_path.clone(),
    };
    // The scene is built only when a frame has to be rendered: a finished shard resumes
    // without loading anything.
    let mut scene: Option<(crate::engine::App, Timeline)> = None;
    let size = (job.settings.width, job.settings.height);
    for frame in frames.iter() {
        let file = frame_file_name(frame);
        let path = job.dir.join(&file);
        if job.resume && path.exists() {
            let recorded = previous.as_ref().and_then(|m| m.entry(frame));
            match keepable(&path, size, recorded.map(|e| e.sha256.as_str())) {
                Ok(kept) => {
                    manifest.frames.push(FrameEntry {
                        reused: true,
                        ..recorded.cloned().unwrap_or(FrameEntry {
                            frame,
                            file,
                            sha256: kept.sha256,
                            render_ms: None,
                            write_ms: None,
                            reused: true,
                        })
                    });
                    report.reused.push(frame);
                    progress.frame_done(frame);
                    continue;
                }
                Err(why) => report.replaced.push((frame, why)),
            }
        }
        // A scene that cannot be built fails every frame alike: that ends the shard.
        let (app, timeline) = match scene {
            Some(ref mut built) => built,
            None => scene.insert(job.settings.build(job.threads)?),
        };
        match render_frame(app, timeline, frame, &path) {
            Ok(entry) => {
                manifest.frames.push(entry);
                report.rendered.push(frame);
            }
            Err(e) => {
                let failed = FailedFrame {
                    frame,
                    error: e.to_string(),
                };
                manifest.failed.push(failed.clone());
                report.failed.push(failed);
            }
        }
        manifest.write(job.dir)?;
        progress.frame_done(frame);
    }
    manifest.complete = manifest.failed.is_empty();
    manifest.write(job.dir)?;
    if let Some(first) = report.failed.first() {
        return Err(FarmError::FramesFailed {
            failed: report.failed.len(),
            total: frames.len() as usize,
            first: first.frame,
            error: first.error.clone(),
            manifest: manifest_path,
        });
    }
    Ok(report)
}

/// Renders one frame, writes its PNG and returns its manifest entry.
fn render_frame(
    app: &mut crate::engine::App,
    timeline: &mut Timeline,
    frame: u64,
    path: &Path,
) -> Result<FrameEntry> {
    let start = Instant::now();
    let image = timeline.render(app, frame)?;
    let render_ms = start.elapsed().as_secs_f64() * 1e3;
    let start = Instant::now();
    let (w, h) = (image.width(), image.height());
    let sha256 = pixel_sha256(w, h, image.color());
    write_png(path, w, h, image.color())?;
    let write_ms = start.elapsed().as_secs_f64() * 1e3;
    Ok(FrameEntry {
        frame,
        file: frame_file_name(frame),
        sha256,
        render_ms: Some(render_ms),
        write_ms: Some(write_ms),
        reused: false,
    })
}
