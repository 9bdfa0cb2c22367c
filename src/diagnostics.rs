//! What the filter reports about its last step: [`StepDiagnostics`].
//!
//! [`StepDiagnostics::FIELD_NAMES`] and [`StepDiagnostics::values`] are the one list of the
//! fields, in declaration order; the other layers (the Python bindings and their stub) are
//! meant to be generated from it or checked against it, not to list the fields again.

/// What happened at the last step.
#[derive(Clone, Copy, Debug, Default, serde::Serialize, serde::Deserialize)]
pub struct StepDiagnostics {
    /// Whether the filter processed this scan (else the particles just followed odometry).
    pub processed: bool,
    /// Effective sample size `1/Σw²` of the normalised weights before any resampling (eq. 2).
    pub n_eff: f64,
    /// Sample variance of the resampling (eq. 3): of the one performed, or, when the filter
    /// did not resample, of the one its resampler would have performed.
    pub sample_variance: f64,
    /// Whether the particle set was resampled.
    pub resampled: bool,
    /// Matcher score of the best particle (0 for `rbpf`, which does not match).
    pub match_score: f64,
    /// Fraction of the best particle's likelihood beams that matched the map.
    pub matched_fraction: f64,
    /// Particles whose scan match failed (score ≤ min_score).
    pub failed_matches: usize,
    /// Mean effective number of fused-proposal sample points (fusion only).
    pub proposal_n_eff: f64,
    /// Spread of the particles' positions after the step: the weighted standard deviation
    /// along the widest axis, metres ([`crate::spread`]).
    pub position_spread_m: f64,
    /// Weighted standard deviation of the particles' headings after the step, radians.
    pub heading_spread_rad: f64,
    /// Wall time of the step, seconds.
    pub step_time_s: f64,
    /// Loop closures accepted at this step ([`crate::loop_closure`]; 0 when it is off).
    pub loop_closures: usize,
    /// Loop-closure candidates rejected at this step.
    pub loop_rejections: usize,
}

/// Number of fields of [`StepDiagnostics`].
pub const FIELD_COUNT: usize = 13;

/// One field's value, by kind.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum DiagnosticValue {
    /// A yes/no field (`processed`, `resampled`).
    Flag(bool),
    /// A count (`failed_matches`, `loop_closures`, `loop_rejections`).
    Count(usize),
    /// A real number (every other field).
    Real(f64),
}

impl StepDiagnostics {
    /// The field names, in declaration order (the order of [`values`](Self::values)).
    pub const FIELD_NAMES: [&'static str; FIELD_COUNT] = [
        "processed",
        "n_eff",
        "sample_variance",
        "resampled",
        "match_score",
        "matched_fraction",
        "failed_matches",
        "proposal_n_eff",
        "position_spread_m",
        "heading_spread_rad",
        "step_time_s",
        "loop_closures",
        "loop_rejections",
    ];

    /// The field values, in the order of [`FIELD_NAMES`](Self::FIELD_NAMES).
    pub fn values(&self) -> [DiagnosticValue; FIELD_COUNT] {
        use DiagnosticValue::{Count, Flag, Real};
        // Destructured so that a new field does not compile until it is listed here.
        let Self {
            processed,
            n_eff,
            sample_variance,
            resampled,
            match_score,
            matched_fraction,
            failed_matches,
            proposal_n_eff,
            position_spread_m,
            heading_spread_rad,
            step_time_s,
            loop_closures,
            loop_rejections,
        } = *self;
        [
            Flag(processed),
            Real(n_eff),
            Real(sample_variance),
            Flag(resampled),
            Real(match_score),
            Real(matched_fraction),
            Count(failed_matches),
            Real(proposal_n_eff),
            Real(position_spread_m),
            Real(heading_spread_rad),
            Real(step_time_s),
            Count(loop_closures),
            Count(loop_rejections),
        ]
    }

    /// `(name, value)` of every field, in declaration order.
    pub fn fields(&self) -> impl Iterator<Item = (&'static str, DiagnosticValue)> {
        Self::FIELD_NAMES.into_iter().zip(self.values())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn field_names_follow_the_declaration_and_values_their_fields() {
        let d = StepDiagnostics {
            processed: true,
            n_eff: 1.5,
            sample_variance: 2.5,
            resampled: false,
            match_score: 3.5,
            matched_fraction: 0.25,
            failed_matches: 7,
            proposal_n_eff: 4.5,
            position_spread_m: 5.5,
            heading_spread_rad: 6.5,
            step_time_s: 8.5,
            loop_closures: 9,
            loop_rejections: 10,
        };
        // The derived Debug prints every field as `name: value` in declaration order.
        let debug = format!("{d:?}");
        let body = debug
            .strip_prefix("StepDiagnostics { ")
            .and_then(|s| s.strip_suffix(" }"))
            .expect("struct Debug form");
        let from_debug: Vec<(&str, &str)> = body
            .split(", ")
            .map(|f| f.split_once(": ").expect("name: value"))
            .collect();
        let names: Vec<&str> = from_debug.iter().map(|(n, _)| *n).collect();
        assert_eq!(names, StepDiagnostics::FIELD_NAMES);
        for ((name, value), (debug_name, debug_value)) in d.fields().zip(&from_debug) {
            assert_eq!(name, *debug_name);
            let shown = match value {
                DiagnosticValue::Flag(b) => format!("{b:?}"),
                DiagnosticValue::Count(c) => format!("{c:?}"),
                DiagnosticValue::Real(r) => format!("{r:?}"),
            };
            assert_eq!(shown, *debug_value, "{name}");
        }
    }
}
