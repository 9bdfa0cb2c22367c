//! fusion_slam: Rao-Blackwellized particle filter SLAM (GMapping-style) with the fusion particle
//! filter. The core owes nothing to Python: the pyo3 bindings are the crate
//! `crates/fusion_slam_py`.
//!
//! One concept per module: [`pose`] (planar poses, the one angle wrap), [`laser`] (beam
//! geometry, prepared scans), [`latency`] (odometry at the scan's acquisition time), [`grid`]
//! (copy-on-write tiled occupancy grid), [`likelihood`] (beam-endpoint model),
//! [`scan_matcher`] (hill climbing), [`motion_model`] (odometry model), [`proposal`] (fused
//! K-sample proposal and weight), [`resampling`], [`spread`] (how far apart the particles
//! are), [`trajectory`] (shared particle paths), [`smoother`] (the output trajectory's
//! least-squares smoothing), [`config`] and [`filter`] (the three filters); [`synthetic`] holds
//! the segment worlds the tests and benchmarks drive through.

#![warn(missing_docs)]

pub mod config;
pub mod error;
pub mod filter;
pub mod grid;
pub mod laser;
pub mod latency;
pub mod likelihood;
pub mod motion_model;
pub mod pose;
pub mod proposal;
pub mod resampling;
pub mod rng;
pub mod scan_matcher;
pub mod smoother;
pub mod spread;
pub mod synthetic;
pub mod trajectory;

pub use config::{Method, SlamConfig};
pub use error::SlamError;
pub use filter::{SlamFilter, StepDiagnostics};
pub use grid::OccupancyGrid;
pub use laser::{LaserGeometry, PreparedScan};
pub use pose::{wrap_angle, Pose2};
pub use resampling::Resampler;
pub use trajectory::Between;
