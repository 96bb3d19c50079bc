//! Rendering on a farm: a frame range split into shards that run as the tasks of a batch
//! scheduler's array job (Slurm arrays, Kubernetes Indexed Jobs, OpenJD tasks), each
//! writing its frames and a manifest into one shared directory, then merged and verified
//! by `limner assemble`.
//!
//! A farm can only work with frames that do not depend on where or when they were rendered:
//! limner's frames are deterministic and byte-identical at any thread count, and a frame's
//! content is a function of its number alone ([`scene::Timeline`]), so any task can render
//! any frame, a retried task can redo only what is missing, and `assemble --check` can
//! re-render a sample locally and expect the very same pixel hashes.
//!
//! - [`frames`]: frame ranges, shards and which shard a scheduler task is (environment).
//! - [`store`]: frame file names, atomic writes, the pixel hash, resume validity.
//! - [`manifest`]: the per-shard record of what was rendered, with which settings.
//! - [`scene`]: the render settings, and getting a scene to any frame number.
//! - [`render`]: one shard's render loop (resume, manifest, failures).
//! - [`assemble`]: merging the manifests, finding missing, duplicate and tampered frames.
//! - [`sheet`]: the assembled outputs: an animated GIF or a contact sheet.

pub mod assemble;
mod error;
pub mod frames;
pub mod manifest;
pub mod render;
pub mod scene;
pub mod sheet;
pub mod store;

pub use error::FarmError;
pub use frames::{FrameRange, Shard, ShardSource};

/// Results of the farm's operations.
pub type Result<T, E = FarmError> = std::result::Result<T, E>;
