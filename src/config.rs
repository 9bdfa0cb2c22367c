//! Filter configuration. Field names follow docs/ALGORITHM.md; the GMapping parameter each one
//! corresponds to is given in brackets. [`FIELDS`] lists every field with its bounds: the
//! one place they are written. The bindings set fields by name through it, and the Python
//! `SlamConfig` (which types and documents the same fields) is checked against it.

use crate::error::{Shown, SlamError};
use crate::resampling::Resampler;

/// Which particle filter runs (docs/ALGORITHM.md, "The three filters").
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Method {
    /// Motion-model proposal, weight by the likelihood, resample every processed scan.
    Rbpf,
    /// Motion sample then scan matching, adaptive resampling (GMapping).
    Gmapping,
    /// The fused proposal, fused weight and fused adaptive resampling of the source paper.
    Fusion,
}

impl Method {
    /// The method named `rbpf`, `gmapping` or `fusion`; `None` for any other name.
    pub fn parse(name: &str) -> Option<Self> {
        match name {
            "rbpf" => Some(Self::Rbpf),
            "gmapping" => Some(Self::Gmapping),
            "fusion" => Some(Self::Fusion),
            _ => None,
        }
    }
}

/// Every parameter of the filter.
#[derive(Clone, Debug)]
pub struct SlamConfig {
    /// Which filter: `rbpf`, `gmapping` or `fusion` (docs/ALGORITHM.md).
    pub method: Method,
    /// Number of particles (slam_gmapping `particles`).
    pub particles: usize,
    /// Seed of all random streams.
    pub seed: u64,
    /// Worker threads; 0 = one per core. Results do not depend on it.
    pub threads: usize,

    /// Map resolution, metres per cell (slam_gmapping `delta`).
    pub resolution: f64,
    /// Occupied when hits/visits exceeds this (slam_gmapping `occ_thresh`).
    pub occ_threshold: f64,
    /// Readings at or beyond this are no-return, metres; 0 = the laser's range_max
    /// (slam_gmapping `maxRange`).
    pub max_range: f64,
    /// Beams are cut here: beyond it a return only clears free space, metres; 0 = max_range
    /// (slam_gmapping `maxUrange`).
    pub max_usable_range: f64,
    /// Whether a reading at or beyond the laser's range_max (+inf included) clears free space
    /// up to `max_usable_range` (NaN and readings at or below range_min never do).
    pub clear_no_return: bool,

    /// Search window half-width, cells (slam_gmapping `kernelSize`).
    pub kernel_size: u32,
    /// Matcher score width, m² (slam_gmapping `sigma`).
    pub score_sigma: f64,
    /// Likelihood width, m² (slam_gmapping `lsigma`).
    pub likelihood_sigma: f64,
    /// Distance counted for a beam that matches nothing, metres.
    pub unmatched_distance: f64,
    /// Weight increments are divided by this times the number of particles, as slam_gmapping
    /// does (slam_gmapping `ogain`).
    pub observation_gain: f64,
    /// Beams skipped between used beams in the likelihood (slam_gmapping `lskip`).
    pub beam_skip: usize,

    /// Matcher translation step, metres (slam_gmapping `lstep`).
    pub linear_step: f64,
    /// Matcher rotation step, radians (slam_gmapping `astep`).
    pub angular_step: f64,
    /// Matcher step halvings (slam_gmapping `iterations`).
    pub iterations: u32,
    /// A match scoring at or below this fails (slam_gmapping `minimumScore`).
    pub min_score: f64,
    /// Beyond the paper: where the scan's surface normals constrain one direction `ρ` times as
    /// much as the other, the match's move along the weak direction is scaled by
    /// `ρ²/(ρ² + degenerate_ratio²)` and the odometry's prediction kept there (a corridor;
    /// see [`crate::degeneracy`]). 0: the paper's matcher.
    pub degenerate_ratio: f64,

    /// Odometry model α1 (rotation from rotation), rad²/rad² [(stt/2)²].
    pub alpha1: f64,
    /// α2 (rotation from translation), rad²/m² [(str/2)²].
    pub alpha2: f64,
    /// α3 (translation from translation), m²/m² [(srr/2)²].
    pub alpha3: f64,
    /// α4 (translation from rotation), m²/rad² [(srt/2)²].
    pub alpha4: f64,
    /// Motion noise floor, metres (standard deviation).
    pub motion_min_std_xy: f64,
    /// Motion noise floor, radians (standard deviation).
    pub motion_min_std_theta: f64,

    /// Process a scan after this much travel, metres (slam_gmapping `linearUpdate`).
    pub linear_update: f64,
    /// ... or this much rotation, radians (slam_gmapping `angularUpdate`).
    pub angular_update: f64,
    /// ... or this much time, seconds; negative = never (slam_gmapping `temporalUpdate`).
    pub temporal_update: f64,

    /// Adaptive resampling when N_e < threshold·N (slam_gmapping `resampleThreshold`).
    pub resample_threshold: f64,
    /// Resampler of the adaptive policies (`gmapping`, and `fusion` with F3).
    pub resampler: Resampler,

    /// Fused proposal sample grid, ± metres (slam_gmapping `llsamplerange`).
    pub sample_range_xy: f64,
    /// ... step, metres (slam_gmapping `llsamplestep`).
    pub sample_step_xy: f64,
    /// ... ± radians (slam_gmapping `lasamplerange`).
    pub sample_range_theta: f64,
    /// ... step, radians (slam_gmapping `lasamplestep`).
    pub sample_step_theta: f64,
    /// F1: draw the pose from the fused Gaussian (else keep the matched pose).
    pub fused_proposal: bool,
    /// F2: weight by η/N_e (else by η, Grisetti et al. 2007).
    pub fused_weight: bool,
    /// F3: adaptive low-variance resampling (else multinomial at every processed scan).
    pub fused_resampling: bool,

    /// The scan was taken this many seconds before its stamp: odometry is interpolated at
    /// `stamp − scan_latency` (see [`crate::latency`]).
    pub scan_latency: f64,
    /// The farthest the odometry may move in one step, metres (0: no limit); a step that
    /// moves farther is refused (see [`crate::step_input`]).
    pub max_odometry_jump: f64,
    /// Trajectory smoother: standard deviation of a processed pose's x and y, metres.
    pub smoother_pose_std_xy: f64,
    /// ... of a processed pose's heading, radians.
    pub smoother_pose_std_theta: f64,
    /// ... odometry's translational error, metres per √(metre of motion).
    pub smoother_odom_std_xy: f64,
    /// ... odometry's heading error, radians per √(metre of motion).
    pub smoother_odom_std_theta: f64,

    /// Loop closure: a pose-graph back end that matches each scan against older parts of
    /// the map and corrects the trajectory and map when a loop is found
    /// ([`crate::loop_closure`]). Off, the filter is the source paper's exactly.
    pub loop_closure: bool,
    /// Loop closure: a candidate lies at least this far back along the path, metres.
    pub loop_min_travel: f64,
    /// Loop closure: the search radius around a candidate at most, metres (it grows with
    /// the path driven since the candidate up to this).
    pub loop_search_radius: f64,
    /// Loop closure: a match is a candidate only above this score (the mean hit
    /// likelihood of its points, 0–1).
    pub loop_min_score: f64,
}

impl Default for SlamConfig {
    fn default() -> Self {
        Self {
            method: Method::Fusion,
            particles: 30,
            seed: 0,
            threads: 0,
            resolution: 0.05,
            occ_threshold: 0.25,
            max_range: 0.0,
            max_usable_range: 0.0,
            clear_no_return: false,
            kernel_size: 1,
            score_sigma: 0.05,
            likelihood_sigma: 0.075,
            // GMapping's nullLikelihood (-0.5 / lsigma) to four digits, the value benchmarked.
            #[allow(clippy::approx_constant)]
            unmatched_distance: 0.7071,
            observation_gain: 1.5,
            beam_skip: 0,
            linear_step: 0.05,
            angular_step: 0.05,
            iterations: 5,
            min_score: 0.0,
            degenerate_ratio: 0.0,
            alpha1: 0.01,
            alpha2: 0.0025,
            alpha3: 0.0025,
            alpha4: 0.01,
            motion_min_std_xy: 0.005,
            motion_min_std_theta: 0.005,
            linear_update: 0.5,
            angular_update: 0.25,
            temporal_update: -1.0,
            resample_threshold: 0.5,
            resampler: Resampler::Systematic,
            sample_range_xy: 0.01,
            sample_step_xy: 0.01,
            sample_range_theta: 0.005,
            sample_step_theta: 0.005,
            fused_proposal: true,
            fused_weight: true,
            fused_resampling: true,
            scan_latency: 0.0,
            max_odometry_jump: 5.0,
            smoother_pose_std_xy: 0.01,
            smoother_pose_std_theta: 0.005,
            smoother_odom_std_xy: 0.01,
            smoother_odom_std_theta: 0.0175,
            loop_closure: true,
            loop_min_travel: 10.0,
            loop_search_radius: 4.0,
            loop_min_score: 0.75,
        }
    }
}

/// The widest loop-closure search radius, metres: the exhaustive search's cost grows with
/// its square.
pub const MAX_LOOP_SEARCH_RADIUS_M: f64 = 10.0;

/// The most particles a filter may have.
pub const MAX_PARTICLES: usize = 100_000;
/// The most worker threads (0 = one per core).
pub const MAX_THREADS: usize = 1024;
/// The most matcher halvings: after 40 the step is below 1e-13 m.
pub const MAX_ITERATIONS: usize = 40;
/// The widest likelihood window, in cells each side of the endpoint.
pub const MAX_KERNEL_SIZE: u32 = 16;
/// The finest map resolution, metres: a laser's range precision is a centimetre or so (LDS-01
/// ±1.5 cm, Hokuyo UTM ±3 cm, SICK LMS ±1.5 cm), and at 1 mm the map's tile limit spans
/// about 65 m, so a room's scans fit where at 0.1 mm (6.5 m) one scan would not.
pub const MIN_RESOLUTION: f64 = 1e-3;
/// The longest scan latency, seconds (the odometry of that long is kept for interpolation).
pub const MAX_SCAN_LATENCY_S: f64 = 60.0;
/// The most poses of the fused proposal's sample grid.
pub const MAX_PROPOSAL_SAMPLES: f64 = 4096.0;
/// The largest value of an integer field without a limit of its own (it fits 32 bits).
const MAX_PLAIN_INT: i128 = i32::MAX as i128;

/// A field's value given by name, as a caller outside Rust has it (see [`SlamConfig::set`]).
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum ConfigValue {
    /// A flag.
    Bool(bool),
    /// An integer, wide enough for any `u64` and for negative values to be refused by name.
    Int(i128),
    /// A number (an integer field does not take one).
    Float(f64),
    /// A name, for `method` and `resampler`.
    Str(String),
}

/// What a field holds.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FieldKind {
    /// `true` or `false`.
    Bool,
    /// A whole number ([`Bounds::Int`] gives its range).
    Int,
    /// A number; [`ConfigValue::Int`] is taken as its float.
    Float,
    /// One of the names of [`Bounds::OneOf`].
    Choice,
}

/// The values a field accepts. Every float bound but [`Bounds::NotNan`] also wants it finite.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Bounds {
    /// Any bool.
    AnyBool,
    /// An integer in `least..=most`.
    Int {
        /// The smallest value.
        least: i128,
        /// The largest value.
        most: i128,
    },
    /// Any finite number.
    Finite,
    /// Any number but NaN (±inf included).
    NotNan,
    /// Finite and > 0.
    Positive,
    /// A map resolution: finite, > 0 and at least [`MIN_RESOLUTION`] metres.
    MapResolution,
    /// Finite and >= 0.
    NonNegative,
    /// Finite, >= 0 and at most `most` (in `unit`).
    NonNegativeAtMost {
        /// The largest value.
        most: f64,
        /// The unit the message gives `most` in.
        unit: &'static str,
    },
    /// In the open interval (0, 1).
    OpenUnit,
    /// In the closed interval [0, 1].
    ClosedUnit,
    /// One of these names.
    OneOf(&'static [&'static str]),
}

impl Bounds {
    /// The largest value allowed, when there is one (the table behind Python's `_core.LIMITS`).
    pub fn most(&self) -> Option<ConfigValue> {
        match *self {
            Bounds::Int { most, .. } => Some(ConfigValue::Int(most)),
            Bounds::NonNegativeAtMost { most, .. } => Some(ConfigValue::Float(most)),
            _ => None,
        }
    }
}

/// A field's place in [`SlamConfig`], typed.
enum Slot<'a> {
    Bool(&'a mut bool),
    Usize(&'a mut usize),
    U32(&'a mut u32),
    U64(&'a mut u64),
    Float(&'a mut f64),
    Method(&'a mut Method),
    Resampler(&'a mut Resampler),
}

/// One field of [`SlamConfig`]: its name (the Python `SlamConfig`'s too), its bounds, and
/// where it lives. [`FIELDS`] lists them all.
pub struct Field {
    /// The field's name.
    pub name: &'static str,
    /// The values it accepts.
    pub bounds: Bounds,
    slot: for<'a> fn(&'a mut SlamConfig) -> Slot<'a>,
}

macro_rules! field {
    ($name:ident, $slot:ident, $bounds:expr) => {
        Field {
            name: stringify!($name),
            bounds: $bounds,
            slot: |c| Slot::$slot(&mut c.$name),
        }
    };
}

const METHODS: &[&str] = &["rbpf", "gmapping", "fusion"];
const RESAMPLERS: &[&str] = &["systematic", "residual", "multinomial"];

const fn ints(least: i128, most: i128) -> Bounds {
    Bounds::Int { least, most }
}

/// Every field of [`SlamConfig`] in declaration order, with its bounds: the one list the
/// bindings set fields by and Python's `SlamConfig` is checked against.
pub const FIELDS: &[Field] = &[
    field!(method, Method, Bounds::OneOf(METHODS)),
    field!(particles, Usize, ints(1, MAX_PARTICLES as i128)),
    field!(seed, U64, ints(0, u64::MAX as i128)),
    field!(threads, Usize, ints(0, MAX_THREADS as i128)),
    field!(resolution, Float, Bounds::MapResolution),
    field!(occ_threshold, Float, Bounds::OpenUnit),
    field!(max_range, Float, Bounds::NonNegative),
    field!(max_usable_range, Float, Bounds::NonNegative),
    field!(clear_no_return, Bool, Bounds::AnyBool),
    field!(kernel_size, U32, ints(0, MAX_KERNEL_SIZE as i128)),
    field!(score_sigma, Float, Bounds::Positive),
    field!(likelihood_sigma, Float, Bounds::Positive),
    field!(unmatched_distance, Float, Bounds::Positive),
    field!(observation_gain, Float, Bounds::Positive),
    field!(beam_skip, Usize, ints(0, MAX_PLAIN_INT)),
    field!(linear_step, Float, Bounds::Positive),
    field!(angular_step, Float, Bounds::Positive),
    field!(iterations, U32, ints(0, MAX_ITERATIONS as i128)),
    field!(min_score, Float, Bounds::Finite),
    field!(
        degenerate_ratio,
        Float,
        Bounds::NonNegativeAtMost {
            most: 1.0,
            unit: ""
        }
    ),
    field!(alpha1, Float, Bounds::NonNegative),
    field!(alpha2, Float, Bounds::NonNegative),
    field!(alpha3, Float, Bounds::NonNegative),
    field!(alpha4, Float, Bounds::NonNegative),
    // A floor > 0 keeps the motion density finite.
    field!(motion_min_std_xy, Float, Bounds::Positive),
    field!(motion_min_std_theta, Float, Bounds::Positive),
    field!(linear_update, Float, Bounds::NonNegative),
    field!(angular_update, Float, Bounds::NonNegative),
    // Negative (-inf included) = never.
    field!(temporal_update, Float, Bounds::NotNan),
    field!(resample_threshold, Float, Bounds::ClosedUnit),
    field!(resampler, Resampler, Bounds::OneOf(RESAMPLERS)),
    field!(sample_range_xy, Float, Bounds::NonNegative),
    field!(sample_step_xy, Float, Bounds::NonNegative),
    field!(sample_range_theta, Float, Bounds::NonNegative),
    field!(sample_step_theta, Float, Bounds::NonNegative),
    field!(fused_proposal, Bool, Bounds::AnyBool),
    field!(fused_weight, Bool, Bounds::AnyBool),
    field!(fused_resampling, Bool, Bounds::AnyBool),
    field!(
        scan_latency,
        Float,
        Bounds::NonNegativeAtMost {
            most: MAX_SCAN_LATENCY_S,
            unit: "s"
        }
    ),
    field!(max_odometry_jump, Float, Bounds::NonNegative),
    field!(smoother_pose_std_xy, Float, Bounds::Positive),
    field!(smoother_pose_std_theta, Float, Bounds::Positive),
    field!(smoother_odom_std_xy, Float, Bounds::Positive),
    field!(smoother_odom_std_theta, Float, Bounds::Positive),
    field!(loop_closure, Bool, Bounds::AnyBool),
    field!(loop_min_travel, Float, Bounds::NonNegative),
    field!(
        loop_search_radius,
        Float,
        Bounds::NonNegativeAtMost {
            most: MAX_LOOP_SEARCH_RADIUS_M,
            unit: "m"
        }
    ),
    field!(loop_min_score, Float, Bounds::OpenUnit),
];

/// The field named `name`.
pub fn field(name: &str) -> Result<&'static Field, SlamError> {
    FIELDS
        .iter()
        .find(|f| f.name == name)
        .ok_or_else(|| SlamError::config(format!("unknown configuration key {name:?}")))
}

fn choice_name(choices: &[&'static str], matches: impl Fn(&str) -> bool) -> &'static str {
    choices
        .iter()
        .copied()
        .find(|c| matches(c))
        .expect("every variant has a name in the table")
}

impl Field {
    /// What the field holds.
    pub fn kind(&self) -> FieldKind {
        match (self.slot)(&mut SlamConfig::default()) {
            Slot::Bool(_) => FieldKind::Bool,
            Slot::Usize(_) | Slot::U32(_) | Slot::U64(_) => FieldKind::Int,
            Slot::Float(_) => FieldKind::Float,
            Slot::Method(_) | Slot::Resampler(_) => FieldKind::Choice,
        }
    }

    /// The field's value in `config`.
    pub fn value_in(&self, config: &SlamConfig) -> ConfigValue {
        let mut c = config.clone();
        let choices = match self.bounds {
            Bounds::OneOf(names) => names,
            _ => &[],
        };
        match (self.slot)(&mut c) {
            Slot::Bool(v) => ConfigValue::Bool(*v),
            Slot::Usize(v) => ConfigValue::Int(*v as i128),
            Slot::U32(v) => ConfigValue::Int(*v as i128),
            Slot::U64(v) => ConfigValue::Int(*v as i128),
            Slot::Float(v) => ConfigValue::Float(*v),
            Slot::Method(v) => {
                let v = *v;
                ConfigValue::Str(choice_name(choices, |n| Method::parse(n) == Some(v)).into())
            }
            Slot::Resampler(v) => {
                let v = *v;
                ConfigValue::Str(choice_name(choices, |n| Resampler::parse(n) == Some(v)).into())
            }
        }
    }

    /// The field's default value.
    pub fn default_value(&self) -> ConfigValue {
        self.value_in(&SlamConfig::default())
    }

    /// Checks `value` against the field's bounds; the message names the field.
    pub fn check(&self, value: &ConfigValue) -> Result<(), SlamError> {
        let name = self.name;
        let fail = |what: String| Err(SlamError::config(format!("{name} must be {what}")));
        match (self.bounds, value) {
            (Bounds::AnyBool, ConfigValue::Bool(_)) => Ok(()),
            (Bounds::Int { least, .. }, ConfigValue::Int(v)) if *v < least => {
                fail(format!(">= {least}, got {v}"))
            }
            (Bounds::Int { most, .. }, ConfigValue::Int(v)) if *v > most => {
                fail(format!("<= {most}, got {v}"))
            }
            (Bounds::Int { .. }, ConfigValue::Int(_)) => Ok(()),
            (Bounds::OneOf(names), ConfigValue::Str(s)) => {
                if names.contains(&s.as_str()) {
                    Ok(())
                } else {
                    let listed: Vec<String> = names.iter().map(|n| format!("'{n}'")).collect();
                    fail(format!("one of ({}), got '{s}'", listed.join(", ")))
                }
            }
            (bounds, ConfigValue::Float(v)) if self.kind() == FieldKind::Float => {
                check_number(name, bounds, *v)
            }
            (_, ConfigValue::Int(v)) if self.kind() == FieldKind::Float => {
                check_number(name, self.bounds, *v as f64)
            }
            _ => fail(format!("{}, got {value:?}", self.kind().described())),
        }
    }

    /// Checks `value` and stores it in `config`.
    pub fn set(&self, config: &mut SlamConfig, value: ConfigValue) -> Result<(), SlamError> {
        self.check(&value)?;
        let choice = |v: &ConfigValue| match v {
            ConfigValue::Str(s) => s.clone(),
            _ => String::new(),
        };
        // `check` made sure the value is of the field's kind and within its bounds, so the
        // integer casts below cannot truncate.
        match ((self.slot)(config), value) {
            (Slot::Bool(s), ConfigValue::Bool(v)) => *s = v,
            (Slot::Usize(s), ConfigValue::Int(v)) => *s = v as usize,
            (Slot::U32(s), ConfigValue::Int(v)) => *s = v as u32,
            (Slot::U64(s), ConfigValue::Int(v)) => *s = v as u64,
            (Slot::Float(s), ConfigValue::Float(v)) => *s = v,
            (Slot::Float(s), ConfigValue::Int(v)) => *s = v as f64,
            (Slot::Method(s), v) => *s = Method::parse(&choice(&v)).expect("checked"),
            (Slot::Resampler(s), v) => *s = Resampler::parse(&choice(&v)).expect("checked"),
            _ => unreachable!("check refuses a value of another kind"),
        }
        Ok(())
    }
}

impl FieldKind {
    fn described(self) -> &'static str {
        match self {
            FieldKind::Bool => "a bool",
            FieldKind::Int => "an int",
            FieldKind::Float => "a number",
            FieldKind::Choice => "a string",
        }
    }
}

fn check_number(name: &str, bounds: Bounds, v: f64) -> Result<(), SlamError> {
    let fail = |what: String| {
        Err(SlamError::config(format!(
            "{name} must be {what}, got {}",
            Shown(v)
        )))
    };
    if bounds == Bounds::NotNan {
        return if v.is_nan() {
            fail("a number (negative = off)".into())
        } else {
            Ok(())
        };
    }
    if !v.is_finite() {
        return fail("finite".into());
    }
    match bounds {
        Bounds::Positive if v <= 0.0 => fail("> 0".into()),
        Bounds::MapResolution if v <= 0.0 => fail("> 0".into()),
        Bounds::MapResolution if v < MIN_RESOLUTION => Err(SlamError::config(format!(
            "{name} must be at least {MIN_RESOLUTION} m (1 mm), got {} m: cells that fine \
             resolve nothing a laser measures, and the map's tile limit would be reached within \
             metres",
            Shown(v)
        ))),
        Bounds::NonNegative if v < 0.0 => fail(">= 0".into()),
        Bounds::NonNegativeAtMost { .. } if v < 0.0 => fail(">= 0".into()),
        Bounds::NonNegativeAtMost { most, unit } if v > most => fail(format!("<= {most} {unit}")),
        Bounds::OpenUnit if !(v > 0.0 && v < 1.0) => fail("in (0, 1)".into()),
        Bounds::ClosedUnit if !(0.0..=1.0).contains(&v) => fail("in [0, 1]".into()),
        _ => Ok(()),
    }
}

impl SlamConfig {
    /// Sets the field `name` from `value`, checked against the field's bounds (the others are
    /// checked together by [`SlamConfig::validate`]).
    pub fn set(&mut self, name: &str, value: ConfigValue) -> Result<(), SlamError> {
        field(name)?.set(self, value)
    }

    /// The occupancy threshold as the grids and the beam model hold it (`f32`, as the cells'
    /// counts are compared in `f32`).
    pub fn occupancy_threshold(&self) -> f32 {
        self.occ_threshold as f32
    }

    /// Checks every value; the message names the parameter and what it must be.
    pub fn validate(&self) -> Result<(), SlamError> {
        for f in FIELDS {
            f.check(&f.value_in(self))?;
        }
        // Counted in floating point: a tiny step must not wrap an integer.
        let k = |r: f64, s: f64| {
            if r > 0.0 && s > 0.0 {
                2.0 * (r / s + 1e-9).floor() + 1.0
            } else {
                1.0
            }
        };
        let samples = k(self.sample_range_xy, self.sample_step_xy).powi(2)
            * k(self.sample_range_theta, self.sample_step_theta);
        if samples.is_nan() || samples > MAX_PROPOSAL_SAMPLES {
            return Err(SlamError::config(format!(
                "sample_range_xy = {} m with sample_step_xy = {} m and sample_range_theta = {} \
                 rad with sample_step_theta = {} rad give a fused proposal grid of {samples} \
                 poses; at most {MAX_PROPOSAL_SAMPLES} are allowed: raise the steps or lower \
                 the ranges",
                Shown(self.sample_range_xy),
                Shown(self.sample_step_xy),
                Shown(self.sample_range_theta),
                Shown(self.sample_step_theta),
            )));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_tiny_sample_step_is_refused_without_wrapping() {
        // 0.01 m / 1e-300 m poses per side: the count must not wrap to a small integer.
        let c = SlamConfig {
            sample_step_xy: 1e-300,
            ..SlamConfig::default()
        };
        let err = c.validate().unwrap_err().to_string();
        assert!(err.contains("fused proposal grid"), "{err}");
        assert!(err.contains("sample_step_xy = 1e-300 m"), "{err}");
        assert!(SlamConfig::default().validate().is_ok());
    }

    #[test]
    fn a_resolution_under_a_tenth_of_a_millimetre_is_refused() {
        let c = |r| SlamConfig {
            resolution: r,
            ..SlamConfig::default()
        };
        let err = c(1e-4).validate().unwrap_err().to_string();
        assert!(err.contains("resolution must be at least 0.001 m"), "{err}");
        assert!(c(MIN_RESOLUTION).validate().is_ok());
        assert!(c(0.01).validate().is_ok());
    }

    #[test]
    fn the_table_holds_every_field_once_with_defaults_that_pass() {
        let mut names: Vec<&str> = FIELDS.iter().map(|f| f.name).collect();
        let count = names.len();
        names.sort_unstable();
        names.dedup();
        assert_eq!(names.len(), count);
        // Setting every field to its default gives the default config back.
        let mut c = SlamConfig::default();
        for f in FIELDS {
            c.set(f.name, f.default_value()).unwrap();
            f.check(&f.default_value()).unwrap();
        }
        assert_eq!(format!("{c:?}"), format!("{:?}", SlamConfig::default()));
    }

    #[test]
    fn set_checks_the_value_and_names_the_field() {
        let mut c = SlamConfig::default();
        c.set("particles", ConfigValue::Int(7)).unwrap();
        c.set("resolution", ConfigValue::Int(1)).unwrap();
        c.set("method", ConfigValue::Str("rbpf".into())).unwrap();
        c.set("resampler", ConfigValue::Str("residual".into()))
            .unwrap();
        c.set("fused_weight", ConfigValue::Bool(false)).unwrap();
        assert_eq!(c.particles, 7);
        assert_eq!(c.resolution, 1.0);
        assert_eq!(c.method, Method::Rbpf);
        assert_eq!(c.resampler, Resampler::Residual);
        assert!(!c.fused_weight);
        let err = |name: &str, v: ConfigValue| c.clone().set(name, v).unwrap_err().to_string();
        assert!(err("particles", ConfigValue::Int(0)).contains("particles must be >= 1, got 0"));
        assert!(err("seed", ConfigValue::Int(1 << 64))
            .contains("seed must be <= 18446744073709551615, got 18446744073709551616"));
        assert!(err("threads", ConfigValue::Float(2.0)).contains("threads must be an int"));
        assert!(err("method", ConfigValue::Str("ekf".into()))
            .contains("method must be one of ('rbpf', 'gmapping', 'fusion'), got 'ekf'"));
        assert!(err("speed", ConfigValue::Int(3)).contains("unknown configuration key \"speed\""));
    }

    #[test]
    fn validate_names_the_field_out_of_bounds() {
        let d = SlamConfig::default;
        for (c, expected) in [
            (
                SlamConfig {
                    resolution: f64::INFINITY,
                    ..d()
                },
                "resolution must be finite, got inf",
            ),
            (
                SlamConfig {
                    occ_threshold: 1.5,
                    ..d()
                },
                "occ_threshold must be in (0, 1), got 1.5",
            ),
            (
                SlamConfig {
                    motion_min_std_xy: 0.0,
                    ..d()
                },
                "motion_min_std_xy must be > 0, got 0.0",
            ),
            (
                SlamConfig {
                    temporal_update: f64::NAN,
                    ..d()
                },
                "temporal_update must be a number",
            ),
            (
                SlamConfig {
                    particles: MAX_PARTICLES + 1,
                    ..d()
                },
                "particles must be <= 100000",
            ),
        ] {
            let msg = c.validate().unwrap_err().to_string();
            assert!(msg.contains(expected), "{msg}");
        }
        // Negative (and -inf) means never.
        let never = SlamConfig {
            temporal_update: f64::NEG_INFINITY,
            ..d()
        };
        assert!(never.validate().is_ok());
    }

    #[test]
    fn scan_latency_has_an_upper_bound() {
        let c = |s| SlamConfig {
            scan_latency: s,
            ..SlamConfig::default()
        };
        assert!(c(MAX_SCAN_LATENCY_S).validate().is_ok());
        assert!(c(MAX_SCAN_LATENCY_S * 2.0).validate().is_err());
    }
}
