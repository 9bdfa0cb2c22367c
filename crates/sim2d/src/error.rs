//! The simulator's error type.

use std::fmt;

/// Everything that can go wrong when building or driving a simulation.
#[derive(Clone, Debug, PartialEq)]
pub enum SimError {
    /// A world file is malformed (JSON syntax, missing keys, bad numbers).
    InvalidWorld(String),
    /// No built-in world has this name.
    UnknownWorld(String),
    /// No preset has this name (robot or lidar).
    UnknownPreset(String),
    /// A parameter is out of its valid range.
    InvalidParameter(String),
    /// A requested robot pose overlaps an obstacle.
    PoseInCollision(String),
    /// A world file could not be read.
    Io(String),
}

impl fmt::Display for SimError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SimError::InvalidWorld(m) => write!(f, "invalid world: {m}"),
            SimError::UnknownWorld(m) => write!(f, "unknown world: {m}"),
            SimError::UnknownPreset(m) => write!(f, "unknown preset: {m}"),
            SimError::InvalidParameter(m) => write!(f, "invalid parameter: {m}"),
            SimError::PoseInCollision(m) => write!(f, "pose in collision: {m}"),
            SimError::Io(m) => write!(f, "cannot read world file: {m}"),
        }
    }
}

impl std::error::Error for SimError {}
