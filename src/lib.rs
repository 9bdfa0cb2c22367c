//! fusion_slam: Rao-Blackwellized particle filter SLAM (GMapping-style) with the fusion particle
//! filter. The core owes nothing to Python; the `python` feature adds the pyo3 bindings.

#[cfg(feature = "python")]
mod python;
