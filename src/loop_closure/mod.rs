//! Loop closure: a pose-graph back end beside the particle filter (docs/LOOP_CLOSURE.md).
//! Beyond the source paper; `SlamConfig::loop_closure = false` is the paper's filter exactly.
//!
//! Every processed scan becomes a [`node::Node`]. At every few nodes the [`closer`] looks for
//! an older node, outside the recent path, within a radius that grows with the distance
//! driven since it; it matches the scan against the [`submap`] of the scans around that node
//! with the exhaustive branch-and-bound search of [`correlative`], refines the match with the
//! filter's scan matcher, rejects it when a second fit elsewhere scores nearly as well, and
//! accepts it once a second match agrees with the correction it asks for. An accepted
//! closure is an edge of the [`pose_graph`], which faer's sparse Cholesky factorisation
//! optimises (robust Cauchy kernel on the closures); the filter then rebuilds its map from
//! the optimised poses and re-seeds its particles on it.

pub mod closer;
pub mod correlative;
pub mod node;
pub mod params;
pub mod pose_graph;
pub mod submap;

pub use closer::{Closure, LoopCloser, StepCounts};
pub use node::Node;
pub use params::LoopClosureParams;
