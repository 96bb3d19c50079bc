//! The farm's errors: everything a user can get wrong on the command line, in the
//! scheduler's environment or in a render directory is one of these, never a panic.

use std::path::PathBuf;

/// What went wrong rendering a shard or assembling a render directory.
#[derive(Debug, thiserror::Error)]
pub enum FarmError {
    /// An error of the engine (scene loading, rendering, a parameter out of range).
    #[error(transparent)]
    Limner(#[from] crate::LimnerError),
    /// A file or directory could not be read or written.
    #[error("{}: {message}", path.display())]
    Io {
        /// The file or directory.
        path: PathBuf,
        /// What the operating system said.
        message: String,
    },
    /// A `--frames` value that is not `N`, `A..B` or `A..=B` with A < B.
    #[error("invalid frame range {value:?}: {reason} (expected N, A..B or A..=B)")]
    InvalidFrames {
        /// The value given.
        value: String,
        /// Why it is invalid.
        reason: String,
    },
    /// A `--shard` value that is not `I/N` with I < N.
    #[error("invalid shard {value:?}: {reason} (expected I/N with 0 <= I < N)")]
    InvalidShard {
        /// The value given.
        value: String,
        /// Why it is invalid.
        reason: String,
    },
    /// A scheduler environment variable that does not name a valid shard.
    #[error("environment variable {var}={value:?}: {reason}")]
    Environment {
        /// The variable.
        var: &'static str,
        /// Its value.
        value: String,
        /// Why it cannot be used.
        reason: String,
    },
    /// A combination of options that does not make sense.
    #[error("{0}")]
    Usage(String),
    /// A manifest that cannot be read, is not a limner manifest, or does not belong with
    /// the others or with this render.
    #[error("manifest {}: {message}", path.display())]
    Manifest {
        /// The manifest file.
        path: PathBuf,
        /// What is wrong with it.
        message: String,
    },
    /// Some frames of a shard could not be rendered or written (the others were).
    #[error(
        "{failed} of {total} frames failed, the first, frame {first}: {error} (all are listed in {})",
        manifest.display()
    )]
    FramesFailed {
        /// Frames that failed.
        failed: usize,
        /// Frames of the shard.
        total: usize,
        /// The first frame that failed.
        first: u64,
        /// Why it failed.
        error: String,
        /// The manifest listing the failures.
        manifest: PathBuf,
    },
    /// `assemble` found missing, duplicate, failed or mismatching frames.
    #[error("the render directory {} is not complete and consistent: {summary}", dir.display())]
    Incomplete {
        /// The render directory.
        dir: PathBuf,
        /// The problems, counted.
        summary: String,
    },
}

impl FarmError {
    /// An [`FarmError::Io`] for `path`.
    pub fn io(path: impl Into<PathBuf>, error: impl std::fmt::Display) -> Self {
        Self::Io {
            path: path.into(),
            message: error.to_string(),
        }
    }
}
