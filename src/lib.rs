//! fusion_slam: Rao-Blackwellized particle filter SLAM (GMapping-style) with the fusion particle
//! filter. The core owes nothing to Python: the pyo3 bindings are the crate
//! `crates/fusion_slam_py`.
//!
//! One concept per file; the method they implement is defined in `docs/ALGORITHM.md`.
//!
//! - The filter's step: [`filter`] (the orchestration of one step and the three filters'
//!   state), [`step_input`] (the guards that refuse a step's input before it changes
//!   anything), [`diagnostics`] (what a step reports, with the one list of its fields),
//!   [`particle`] (one hypothesis: pose, weights, map, path) and [`pool`] (the worker threads).
//! - The hot path, in the order a processed scan runs through it: [`proposal`] (each
//!   particle's proposal draw: motion sample, scan match, the fused K-sample proposal and
//!   weight), [`scan_matcher`] (the hill-climbing scan matcher), [`degeneracy`] (keeping
//!   the odometry along a direction the scan cannot see), [`likelihood`] (the
//!   beam-endpoint likelihood and matcher score), [`motion_model`] (the odometry motion model),
//!   [`resampling`] (when each filter resamples, the resamplers, N_e and SV) and
//!   [`map_update`] (writing a scan into a particle's map).
//! - Data: [`grid`] (copy-on-write tiled occupancy grid), [`laser`] (beam geometry, prepared
//!   scans), [`pose`] (planar poses, the one angle wrap), [`latency`] (odometry at the scan's
//!   acquisition time), [`rng`] (keyed random streams), [`config`] (the configuration) and
//!   [`error`].
//! - Loop closure (beyond the paper; `loop_closure` in the config): [`loop_closure`] (the
//!   pose graph and its optimisation, the correlative loop matcher, submaps, the loop
//!   closer that detects, checks and applies closures).
//! - Output: [`trajectory`] (shared particle paths, the unprocessed steps filled in),
//!   [`smoother`] (the output trajectory's least-squares smoothing) and [`spread`] (how far
//!   apart the particles are).
//! - Save and resume: [`state_file`] (the container: header, version, checksum); the filter's
//!   snapshot is `filter::snapshot`, and the grids and paths keep their shared parts once
//!   (`grid::SavedGrids`, `trajectory::SavedPaths`).
//! - Tests and benchmarks only: `synthetic` (segment worlds with an exact ray caster; compiled
//!   for the crate's tests and with the `synthetic` feature).

#![warn(missing_docs)]

pub mod config;
pub mod degeneracy;
pub mod diagnostics;
pub mod error;
pub mod filter;
pub mod grid;
pub mod laser;
pub mod latency;
pub mod likelihood;
pub mod localization;
pub mod loop_closure;
pub mod map_update;
pub mod motion_model;
pub mod particle;
pub mod pool;
pub mod pose;
pub mod proposal;
pub mod resampling;
pub mod rng;
pub mod scan_matcher;
pub mod smoother;
pub mod spread;
pub mod state_file;
pub mod step_input;
#[cfg(any(test, feature = "synthetic"))]
pub mod synthetic;
pub mod trajectory;

pub use config::{Method, SlamConfig};
pub use diagnostics::StepDiagnostics;
pub use error::SlamError;
pub use filter::SlamFilter;
pub use grid::OccupancyGrid;
pub use laser::{LaserGeometry, PreparedScan};
pub use pose::{wrap_angle, Pose2};
pub use resampling::Resampler;
pub use trajectory::Between;
