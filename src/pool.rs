//! The rayon worker pool the filter runs its particles on.

use crate::error::SlamError;

/// A rayon pool of `threads` workers (0: one per core).
pub fn worker_pool(threads: usize) -> Result<rayon::ThreadPool, SlamError> {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| SlamError::config(format!("cannot start {threads} worker threads: {e}")))
}
