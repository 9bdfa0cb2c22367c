//! The core's error type. The Python layer maps each kind to one exception class.

use std::fmt;

#[derive(Clone, Debug, PartialEq)]
/// Why the core refused a configuration or a step (Python gets a `ValueError`).
pub enum SlamError {
    /// An invalid configuration or laser description (`ValueError` in Python).
    Config(String),
    /// Invalid input to a step (`ValueError` in Python).
    Input(String),
}

impl SlamError {
    /// A configuration or laser geometry that cannot be used.
    pub fn config(msg: impl Into<String>) -> Self {
        SlamError::Config(msg.into())
    }
    /// A step's input (ranges, odometry, stamp) that cannot be used.
    pub fn input(msg: impl Into<String>) -> Self {
        SlamError::Input(msg.into())
    }
}

impl fmt::Display for SlamError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SlamError::Config(m) => write!(f, "invalid configuration: {m}"),
            SlamError::Input(m) => write!(f, "invalid input: {m}"),
        }
    }
}

impl std::error::Error for SlamError {}
