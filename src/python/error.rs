//! The one place where core errors become Python exceptions.

use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::{PyErr, PyResult};

use crate::error::SlamError;

pub fn to_py(e: SlamError) -> PyErr {
    match e {
        SlamError::Config(_) | SlamError::Input(_) => PyValueError::new_err(e.to_string()),
    }
}

/// A panic in the core is a bug: report it as `RuntimeError` instead of aborting.
pub fn panic_to_py(payload: Box<dyn std::any::Any + Send>) -> PyErr {
    let msg = payload
        .downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| payload.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "unknown panic".into());
    PyRuntimeError::new_err(format!(
        "internal error in fusion_slam core (please report): {msg}"
    ))
}

/// Runs `f`, turning a panic into `RuntimeError` (see [`panic_to_py`]): every entry point
/// into the core goes through this or catches panics itself.
pub fn guarded<T>(f: impl FnOnce() -> PyResult<T>) -> PyResult<T> {
    std::panic::catch_unwind(std::panic::AssertUnwindSafe(f))
        .unwrap_or_else(|p| Err(panic_to_py(p)))
}
