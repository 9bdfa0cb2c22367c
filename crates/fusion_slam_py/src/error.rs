//! The one place where the core's and the simulator's errors become Python exceptions.

use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::{PyErr, PyResult};

use fusion_slam::SlamError;
use sim2d::SimError;

/// A refused configuration or step: `ValueError`.
pub fn slam_err(e: SlamError) -> PyErr {
    match e {
        SlamError::Config(_) | SlamError::Input(_) | SlamError::State(_) => {
            PyValueError::new_err(e.to_string())
        }
    }
}

/// The exception a simulator error raises: every one is a bad argument from Python's point of
/// view, so `ValueError`.
fn sim_exception(e: &SimError) -> fn(String) -> PyErr {
    match e {
        SimError::InvalidWorld(_)
        | SimError::UnknownWorld(_)
        | SimError::UnknownPreset(_)
        | SimError::InvalidParameter(_)
        | SimError::PoseInCollision(_)
        | SimError::Io(_) => |m| PyValueError::new_err(m),
    }
}

/// A simulator error as a Python exception.
pub fn sim_err(e: SimError) -> PyErr {
    sim_exception(&e)(e.to_string())
}

/// [`sim_err`] for the argument `what`, which the message names first.
pub fn sim_err_in(what: &str, e: SimError) -> PyErr {
    sim_exception(&e)(format!("{what}: {e}"))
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
