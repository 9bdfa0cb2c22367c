//! Python bindings (`fusion_slam._core`) of the filter (crate `fusion_slam`) and the simulator
//! (crate `sim2d`). Thin: conversions, and errors mapped in [`error`] only; every rule is the
//! core's.

use pyo3::prelude::*;

mod error;
mod filter;
mod localizer;
mod shared;
mod sim;

#[pymodule]
#[pyo3(name = "_core")]
fn core_module(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add("LIMITS", filter::limits(m.py())?)?;
    m.add("CONFIG_DEFAULTS", filter::config_defaults(m.py())?)?;
    m.add("DIAGNOSTICS_FIELDS", filter::diagnostics_fields())?;
    m.add_function(wrap_pyfunction!(filter::validate_config, m)?)?;
    m.add_function(wrap_pyfunction!(filter::validate_laser, m)?)?;
    m.add_class::<filter::PyFilter>()?;
    m.add("LOCALIZER_DEFAULTS", localizer::localizer_defaults(m.py())?)?;
    m.add_class::<localizer::PyLocalizer>()?;
    sim::register(m)?;
    Ok(())
}
