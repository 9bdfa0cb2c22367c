//! Python bindings (`fusion_slam._core`). Thin: conversions and errors only.

use pyo3::prelude::*;

mod error;
mod filter;
mod sim;

#[pymodule]
#[pyo3(name = "_core")]
fn core_module(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add_class::<filter::PyFilter>()?;
    sim::register(m)?;
    Ok(())
}
