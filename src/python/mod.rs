//! Python bindings (`fusion_slam._core`). Thin: conversions and errors only.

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
    limits.set_item("particles", crate::config::MAX_PARTICLES)?;
    limits.set_item("threads", crate::config::MAX_THREADS)?;
    limits.set_item("iterations", crate::config::MAX_ITERATIONS)?;
    limits.set_item("kernel_size", crate::config::MAX_KERNEL_SIZE)?;
    limits.set_item("scan_latency", crate::config::MAX_SCAN_LATENCY_S)?;
    limits.set_item("beams", crate::laser::MAX_BEAMS)?;
    m.add("LIMITS", limits)?;
    m.add_class::<filter::PyFilter>()?;
    sim::register(m)?;
    Ok(())
}
