//! The core's error type. The Python layer maps each kind to one exception class.

use std::fmt;

#[derive(Clone, Debug, PartialEq)]
/// Why the core refused a configuration or a step (Python gets a `ValueError`).
pub enum SlamError {
    /// An invalid configuration or laser description (`ValueError` in Python).
    Config(String),
    /// Invalid input to a step (`ValueError` in Python).
    Input(String),
    /// A state file that cannot be loaded (`ValueError` in Python).
    State(String),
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
    /// A state file that is damaged, of another format version, or not a state file.
    pub fn state(msg: impl Into<String>) -> Self {
        SlamError::State(msg.into())
    }
}

impl fmt::Display for SlamError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SlamError::Config(m) => write!(f, "invalid configuration: {m}"),
            SlamError::Input(m) => write!(f, "invalid input: {m}"),
            SlamError::State(m) => f.write_str(m),
        }
    }
}

impl std::error::Error for SlamError {}

/// A float as Python prints it (`1e-06`, `0.0`, `nan`), so messages read the same from Rust
/// and from Python.
pub(crate) struct Shown(pub(crate) f64);

impl fmt::Display for Shown {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let v = self.0;
        if v.is_nan() {
            return f.write_str("nan");
        }
        if v.is_infinite() {
            return f.write_str(if v > 0.0 { "inf" } else { "-inf" });
        }
        // Rust's shortest round-trip form switches to an exponent where Python's does; only
        // the exponent is written differently (`1e-6` against `1e-06`, `1e16` against `1e+16`).
        let text = format!("{v:?}");
        match text.split_once('e') {
            None => f.write_str(&text),
            Some((mantissa, exp)) => {
                let (sign, digits) = match exp.strip_prefix('-') {
                    Some(d) => ('-', d),
                    None => ('+', exp),
                };
                write!(f, "{mantissa}e{sign}{digits:0>2}")
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn floats_read_as_python_prints_them() {
        let shown = |v: f64| Shown(v).to_string();
        assert_eq!(shown(1e-6), "1e-06");
        assert_eq!(shown(1e16), "1e+16");
        assert_eq!(shown(-2.5e-7), "-2.5e-07");
        assert_eq!(shown(1e300), "1e+300");
        assert_eq!(shown(0.0), "0.0");
        assert_eq!(shown(0.05), "0.05");
        assert_eq!(shown(f64::NAN), "nan");
        assert_eq!(shown(f64::NEG_INFINITY), "-inf");
    }
}
