//! Laser geometry (beam angles, valid range interval, mounting pose) and the prepared scan the
//! filter works on (beam endpoints in the laser frame, computed once per scan).

use crate::degeneracy::NormalScatter;
use crate::error::{Shown, SlamError};
use crate::pose::Pose2;

/// Geometry of a 2D laser scanner. Beam `k` points at `angle_min + k·angle_increment` radians
/// in the laser frame; the increment may be negative (upside-down mounting).
#[derive(Clone, Debug)]
pub struct LaserGeometry {
    /// Angle of beam 0, radians.
    pub angle_min: f64,
    /// Angle between consecutive beams, radians (non-zero).
    pub angle_increment: f64,
    /// Smallest valid range, metres.
    pub range_min: f64,
    /// Largest valid range, metres; a reading at or above it is "no return".
    pub range_max: f64,
    /// Pose of the laser on the robot.
    pub offset: Pose2,
    cos: Vec<f64>,
    sin: Vec<f64>,
}

/// The most beams a scan may have (a 0.001° fan has 360 000).
pub const MAX_BEAMS: usize = 1 << 20;
/// The smallest |angle_increment|, radians (about 0.00006°; a 0.001° fan has 1.7e-5).
pub const MIN_ANGLE_INCREMENT: f64 = 1e-6;
/// The largest |angle_min|, radians: a full turn either way.
pub const MAX_ANGLE_MIN: f64 = std::f64::consts::TAU;
/// How far the laser may sit from the robot's origin, metres, and the largest |yaw|, radians.
pub const MAX_OFFSET_M: f64 = 100.0;

impl LaserGeometry {
    /// Checks and stores the geometry: angles in radians, ranges in metres, `offset` the
    /// laser's pose on the robot.
    pub fn new(
        angle_min: f64,
        angle_increment: f64,
        count: usize,
        range_min: f64,
        range_max: f64,
        offset: Pose2,
    ) -> Result<Self, SlamError> {
        Self::check(
            angle_min,
            angle_increment,
            count as i128,
            range_min,
            range_max,
            offset,
        )?;
        let (sin, cos) = (0..count)
            .map(|k| (angle_min + k as f64 * angle_increment).sin_cos())
            .unzip();
        Ok(Self {
            angle_min,
            angle_increment,
            range_min,
            range_max,
            offset,
            cos,
            sin,
        })
    }

    /// The rules a geometry must follow, without building it; `count` is taken as any
    /// integer so that a caller's negative or huge count is refused by the same message.
    pub fn check(
        angle_min: f64,
        angle_increment: f64,
        count: i128,
        range_min: f64,
        range_max: f64,
        offset: Pose2,
    ) -> Result<(), SlamError> {
        let fail = |msg: String| Err(SlamError::config(format!("laser {msg}")));
        if !(1..=MAX_BEAMS as i128).contains(&count) {
            return fail(format!("count must be in 1..={MAX_BEAMS}, got {count}"));
        }
        for (name, v) in [
            ("angle_min", angle_min),
            ("angle_increment", angle_increment),
            ("range_min", range_min),
            ("range_max", range_max),
        ] {
            if !v.is_finite() {
                return fail(format!("{name} must be finite, got {}", Shown(v)));
            }
        }
        if angle_increment.abs() < MIN_ANGLE_INCREMENT {
            return fail(format!(
                "|angle_increment| must be at least {} rad (and non-zero), got {}: is it in \
                 radians?",
                Shown(MIN_ANGLE_INCREMENT),
                Shown(angle_increment)
            ));
        }
        if angle_min.abs() > MAX_ANGLE_MIN {
            return fail(format!(
                "angle_min must be within ±2π rad, got {}: is it in radians?",
                Shown(angle_min)
            ));
        }
        // Up to a full turn, give or take half a beam: drivers and logs round the increment
        // (the TurtleBot3 Gazebo laser's 360 beams run from 0 to 6.28319 rad, both ends
        // included; a CARMEN log prints 0.5° as 0.008727 rad).
        let span = angle_increment.abs() * (count - 1) as f64;
        if span > std::f64::consts::TAU + 0.5 * angle_increment.abs() {
            return fail(format!(
                "covers more than 360 degrees: |angle_increment| * (count - 1) = {} rad",
                Shown(span)
            ));
        }
        if range_min < 0.0 {
            return fail(format!(
                "range_min must be >= 0 metres, got {}",
                Shown(range_min)
            ));
        }
        if range_max <= range_min {
            return fail(format!(
                "range_max ({} m) must exceed range_min ({} m)",
                Shown(range_max),
                Shown(range_min)
            ));
        }
        if !offset.is_finite()
            || offset.x.hypot(offset.y) > MAX_OFFSET_M
            || offset.theta.abs() > std::f64::consts::TAU
        {
            return fail(format!(
                "offset must be finite, within {} m of the robot and with a yaw within ±2π \
                 rad, got ({}, \
                 {}, {}) (x m, y m, yaw rad)",
                Shown(MAX_OFFSET_M),
                Shown(offset.x),
                Shown(offset.y),
                Shown(offset.theta)
            ));
        }
        Ok(())
    }

    /// Number of beams.
    pub fn count(&self) -> usize {
        self.cos.len()
    }

    /// Whether a reading is a return (finite and strictly inside the valid interval).
    #[inline]
    pub fn is_return(&self, range: f64) -> bool {
        range.is_finite() && range > self.range_min && range < self.range_max
    }

    /// Unit direction of beam `k` in the laser frame.
    #[inline]
    pub fn direction(&self, k: usize) -> (f64, f64) {
        (self.cos[k], self.sin[k])
    }
}

/// A scan prepared once per step: what the likelihood, the matcher and the map update need.
#[derive(Clone, Debug, Default, serde::Serialize, serde::Deserialize)]
pub struct PreparedScan {
    /// Endpoints of the beams used by the likelihood (every `beam_skip+1`-th return within the
    /// usable range), laser frame, metres; `[x, y, dir_x, dir_y]` with the unit beam direction.
    pub likelihood_beams: Vec<[f64; 4]>,
    /// Endpoints of all returns within the usable range (map hits), laser frame, metres.
    pub hit_points: Vec<[f64; 2]>,
    /// Ends of beams that only clear free space (returns beyond the usable range, and no-returns
    /// when enabled), cut at the usable range; laser frame, metres.
    pub free_points: Vec<[f64; 2]>,
    /// The scatter of the hits' surface normals: which direction the scan barely constrains.
    /// Only the proposal reads it, on the step's own scan; a state file does not store it (a
    /// loaded scan has the default, which corrects nothing).
    #[serde(skip)]
    pub scatter: NormalScatter,
}

impl PreparedScan {
    /// Splits the readings into hits and free-space rays.
    ///
    /// `max_usable_range` (metres) cuts long beams: beyond it a return only clears free space.
    /// When `clear_no_return` is set, a no-return clears free space up to the usable range.
    pub fn new(
        laser: &LaserGeometry,
        ranges: &[f64],
        max_usable_range: f64,
        beam_skip: usize,
        clear_no_return: bool,
    ) -> Self {
        let mut scan = PreparedScan::default();
        let mut used = 0usize;
        for (k, &r) in ranges.iter().enumerate() {
            let (c, s) = laser.direction(k);
            if laser.is_return(r) {
                if r <= max_usable_range {
                    scan.hit_points.push([r * c, r * s]);
                    if used.is_multiple_of(beam_skip + 1) {
                        scan.likelihood_beams.push([r * c, r * s, c, s]);
                    }
                    used += 1;
                } else {
                    scan.free_points
                        .push([max_usable_range * c, max_usable_range * s]);
                }
            } else if clear_no_return && !r.is_nan() && r >= laser.range_max {
                scan.free_points
                    .push([max_usable_range * c, max_usable_range * s]);
            }
        }
        scan.scatter = NormalScatter::of(&scan.hit_points);
        scan
    }

    /// Returns within the usable range (the map's hits).
    pub fn hit_count(&self) -> usize {
        self.hit_points.len()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_full_turn_is_allowed_give_or_take_half_a_beam() {
        let inc = std::f64::consts::TAU / 360.0;
        let laser = |count| LaserGeometry::new(0.0, inc, count, 0.1, 5.0, Pose2::IDENTITY);
        assert!(laser(361).is_ok()); // both ends at exactly 2π apart
        let err = laser(362).unwrap_err().to_string();
        assert!(err.contains("more than 360 degrees"), "{err}");
        // The TurtleBot3 Gazebo laser: 360 beams from 0 to 6.28319 rad, both ends included.
        #[allow(clippy::approx_constant)]
        let tb3 = 6.28319 / 359.0;
        assert!(LaserGeometry::new(0.0, tb3, 360, 0.12, 3.5, Pose2::IDENTITY).is_ok());
        // A negative increment counts the same.
        assert!(LaserGeometry::new(0.0, -inc, 362, 0.1, 5.0, Pose2::IDENTITY).is_err());
    }

    #[test]
    fn a_count_out_of_range_is_refused_by_value() {
        let check = |count| LaserGeometry::check(0.0, 0.01, count, 0.1, 5.0, Pose2::IDENTITY);
        for count in [0, -3, MAX_BEAMS as i128 + 1] {
            let err = check(count).unwrap_err().to_string();
            assert!(
                err.contains(&format!("count must be in 1..={MAX_BEAMS}, got {count}")),
                "{err}"
            );
        }
        assert!(check(1).is_ok());
    }

    #[test]
    fn negative_increment_and_no_returns() {
        let laser = LaserGeometry::new(0.5, -0.5, 3, 0.1, 10.0, Pose2::IDENTITY).unwrap();
        let ranges = [1.0, f64::NAN, 10.0];
        let scan = PreparedScan::new(&laser, &ranges, 8.0, 0, true);
        assert_eq!(scan.hit_points.len(), 1);
        let p = scan.hit_points[0];
        assert!((p[0] - 0.5f64.cos()).abs() < 1e-12 && (p[1] - 0.5f64.sin()).abs() < 1e-12);
        // beam 2 (angle -0.5) is a no-return at max range: free to the usable range.
        assert_eq!(scan.free_points.len(), 1);
        let f = scan.free_points[0];
        assert!(
            (f[0] - 8.0 * 0.5f64.cos()).abs() < 1e-12 && (f[1] + 8.0 * 0.5f64.sin()).abs() < 1e-12
        );
        let scan = PreparedScan::new(&laser, &[0.05, f64::INFINITY, -1.0], 8.0, 0, false);
        assert_eq!(scan.hit_count() + scan.free_points.len(), 0);
    }
}
