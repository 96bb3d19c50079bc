//! The worker threads the parallel stages use. Systems do not inherit a rayon pool from
//! the caller (they may run on another thread: see `SystemExecution`), so stages run their
//! parallel loops inside [`WorkerPool::install`], which makes the thread count a setting of
//! the App; `App::render` runs the schedule itself on one of the workers where it can.

use crate::error::{LimnerError, Result};
use bevy_ecs::prelude::*;
use std::sync::Arc;

/// The rayon pool for the stages' parallel loops (`None`: rayon's global pool).
#[derive(Resource, Clone, Default)]
pub struct WorkerPool(Option<Arc<rayon::ThreadPool>>);

impl std::fmt::Debug for WorkerPool {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "WorkerPool({} threads)", self.threads())
    }
}

impl WorkerPool {
    /// A pool of exactly `threads` workers (`threads >= 1`).
    pub fn new(threads: usize) -> Result<Self> {
        if threads == 0 {
            return Err(LimnerError::InvalidParameter {
                name: "threads",
                value: "0".into(),
                expected: ">= 1",
            });
        }
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .thread_name(|i| format!("limner-worker-{i}"))
            // Each worker takes its profiler id as it starts, not when it first runs a task
            // (which, on a busy machine, may be long after warm-up: an allocation mid-run).
            .start_handler(|_| {
                crate::profiler::current_thread();
            })
            .build()
            .map_err(|_| LimnerError::InvalidParameter {
                name: "threads",
                value: threads.to_string(),
                expected: "a thread count the OS can start",
            })?;
        Ok(Self(Some(Arc::new(pool))))
    }

    /// Runs `work` with this pool as rayon's current pool.
    pub fn install<R: Send>(&self, work: impl FnOnce() -> R + Send) -> R {
        match &self.0 {
            Some(pool) => pool.install(work),
            None => work(),
        }
    }

    /// Runs `work` on one of the pool's workers (the calling thread waits), so that the
    /// parallel loops inside it start without a hand-over from a thread outside the pool.
    pub fn run_on_worker<R: Send>(&self, work: impl FnOnce() -> R + Send) -> R {
        match &self.0 {
            Some(pool) => pool.install(work),
            // A scope's body runs on a worker of rayon's global pool.
            None => rayon::scope(|_| work()),
        }
    }

    /// Number of worker threads.
    pub fn threads(&self) -> usize {
        match &self.0 {
            Some(pool) => pool.current_num_threads(),
            None => rayon::current_num_threads(),
        }
    }
}
