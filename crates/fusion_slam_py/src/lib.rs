//! Python bindings (`fusion_slam._core`) of the filter (crate `fusion_slam`) and the simulator
//! (crate `sim2d`). Thin: conversions, and errors mapped in [`error`] only; every rule is the
//! core's.

use pyo3::prelude::*;
use pyo3::types::PyDict;

mod error;
mod filter;
mod sim;

#[pymodule]
#[pyo3(name = "_core")]
fn core_module(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    // The config's upper bounds, so `SlamConfig` checks against the core's own values.
    let limits = PyDict::new(m.py());
    limits.set_item("particles", fusion_slam::config::MAX_PARTICLES)?;
    limits.set_item("threads", fusion_slam::config::MAX_THREADS)?;
    limits.set_item("iterations", fusion_slam::config::MAX_ITERATIONS)?;
    limits.set_item("kernel_size", fusion_slam::config::MAX_KERNEL_SIZE)?;
    limits.set_item("scan_latency", fusion_slam::config::MAX_SCAN_LATENCY_S)?;
    limits.set_item("beams", fusion_slam::laser::MAX_BEAMS)?;
    m.add("LIMITS", limits)?;
    m.add_class::<filter::PyFilter>()?;
    sim::register(m)?;
    Ok(())
}
