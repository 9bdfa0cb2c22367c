//! The simulator's behaviour tests: one file per concern, built as one test binary, so that
//! `cargo test` links the simulator (and rapier2d, with the release profile's LTO) once, not
//! once per file.

mod common;

mod collisions;
mod determinism;
mod odometry;
mod ranges;
mod routes;
mod truth_grid;
