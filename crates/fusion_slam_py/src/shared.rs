//! A core object shared between Python threads: behind a mutex, locked without the GIL.

use std::sync::Mutex;

use pyo3::{PyResult, Python};

use crate::error::guarded;

/// `T` behind a mutex. A step holds the lock for its whole run with the GIL released, and
/// every other call waits for it, also without the GIL: a reader never sees a step half done
/// and never raises, and two stepping threads are serialised in the order they get the lock.
pub struct Shared<T>(Mutex<T>);

impl<T: Send> Shared<T> {
    /// `value`, shared.
    pub fn new(value: T) -> Self {
        Self(Mutex::new(value))
    }

    /// Runs `f` on the value once the lock is free, waiting without the GIL. A panic inside
    /// `f` is caught before the guard is dropped, so the lock is never poisoned by it.
    pub fn with<R: Send>(
        &self,
        py: Python<'_>,
        f: impl FnOnce(&mut T) -> PyResult<R> + Send,
    ) -> PyResult<R> {
        py.detach(|| {
            let mut value = self.0.lock().unwrap_or_else(|e| e.into_inner());
            guarded(|| f(&mut value))
        })
    }
}
