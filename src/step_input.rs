//! The guards on a step's input: the checks that refuse a step before it changes the filter.
//!
//! [`StepGuards::validate_step`] checks the scan, the odometry and the stamp, and that the map
//! can take the step ([`MAX_TILES`], the cell index range); [`StepGuards::check_proposals`]
//! checks the particles' proposals before any of them is taken. A refused step leaves the
//! filter as it was.

use crate::error::{Shown, SlamError};
use crate::grid::{CellRect, OccupancyGrid, MAX_CELL_INDEX, MAX_TILES, TILE_SIDE};
use crate::laser::{LaserGeometry, PreparedScan};
use crate::particle::Particle;
use crate::pose::Pose2;
use crate::proposal::ProposalOutcome;

/// The largest stamp of a first step, in absolute value, seconds.
pub const MAX_STAMP_S: f64 = 1e11;
/// The longest time between two steps, seconds (about 11.6 days): a clock that jumps farther
/// would make every later stamp look earlier.
pub const MAX_STAMP_GAP_S: f64 = 1e6;

/// What the filter keeps of each step's input: its stamp and the odometry it used.
#[derive(Clone, Copy, Debug, serde::Serialize, serde::Deserialize)]
pub struct StepRecord {
    /// Stamp, seconds.
    pub stamp: f64,
    /// Odometry pose at the scan's acquisition time.
    pub odom: Pose2,
}

/// The filter's state that a step is checked against.
pub struct StepGuards<'a> {
    /// The laser geometry of this step.
    pub laser: &'a LaserGeometry,
    /// The map resolution, metres.
    pub resolution: f64,
    /// The farthest the odometry may move in one step, metres (0: no limit).
    pub max_odometry_jump: f64,
    /// The previous step, if any.
    pub previous: Option<&'a StepRecord>,
    /// Odometry pose and stamp at the last processed step.
    pub last_processed: Option<(Pose2, f64)>,
    /// The map-frame pose of the first step, if given.
    pub initial_pose: Option<Pose2>,
    /// The particles, in slot order.
    pub particles: &'a [Particle],
}

impl StepGuards<'_> {
    /// Checks a step's input without changing anything.
    pub fn validate_step(&self, ranges: &[f64], odom: &Pose2, stamp: f64) -> Result<(), SlamError> {
        let ranges_len = ranges.len();
        if ranges_len != self.laser.count() {
            return Err(SlamError::input(format!(
                "ranges has {ranges_len} values but the laser has {} beams",
                self.laser.count()
            )));
        }
        if !odom.is_finite() {
            return Err(SlamError::input(format!(
                "odometry must be finite, got ({}, {}, {})",
                odom.x, odom.y, odom.theta
            )));
        }
        if !stamp.is_finite() {
            return Err(SlamError::input(format!(
                "stamp must be finite, got {stamp}"
            )));
        }
        if let Some(last) = self.previous {
            if stamp < last.stamp {
                return Err(SlamError::input(format!(
                    "stamps must not decrease: got {stamp} s after {} s",
                    last.stamp
                )));
            }
            if stamp - last.stamp > MAX_STAMP_GAP_S {
                return Err(SlamError::input(format!(
                    "stamp {} s is {} s after the last step's ({} s), more than {} s: a clock \
                     that jumped, or stamps in another unit than seconds; a stamp accepted \
                     here would make every later one look earlier",
                    Shown(stamp),
                    Shown(stamp - last.stamp),
                    Shown(last.stamp),
                    Shown(MAX_STAMP_GAP_S)
                )));
            }
            let d = last.odom.relative(odom);
            let moved = d.x.hypot(d.y);
            if self.max_odometry_jump > 0.0 && moved > self.max_odometry_jump {
                return Err(SlamError::input(format!(
                    "the odometry jumped {} m in one step, from ({}, {}) to ({}, {}) m over \
                     {} s: more than max_odometry_jump = {} m. An odometry reset or glitch \
                     would scatter the particles that far; give continuous odometry, start a \
                     new filter, or raise max_odometry_jump (0: no limit)",
                    metres(moved),
                    metres(last.odom.x),
                    metres(last.odom.y),
                    metres(odom.x),
                    metres(odom.y),
                    Shown(stamp - last.stamp),
                    Shown(self.max_odometry_jump)
                )));
            }
        } else if stamp.abs() > MAX_STAMP_S {
            return Err(SlamError::input(format!(
                "stamp {} s is beyond ±{} s (about 3000 years from 1970): stamps are seconds",
                Shown(stamp),
                Shown(MAX_STAMP_S)
            )));
        }
        self.check_map_extent(ranges, odom)
    }

    /// Refuses a step after which some particle's map would hold more than [`MAX_TILES`]
    /// tiles or reach beyond the cell index range. Only an odometry jump or an absurd range
    /// reading gets there, and either would otherwise exhaust the memory.
    fn check_map_extent(&self, ranges: &[f64], odom: &Pose2) -> Result<(), SlamError> {
        let laser = self.laser;
        let longest = ranges
            .iter()
            .copied()
            .filter(|r| r.is_finite() && *r > laser.range_min && *r < laser.range_max)
            .fold(0.0, f64::max);
        let jump = self.previous.map_or(0.0, |prev| {
            let d = prev.odom.relative(odom);
            d.x.hypot(d.y)
        });
        // Tiles the grid would hold after this step with the robot at `pose`.
        let tiles_after = |pose: Pose2, grid: &OccupancyGrid, margin: f64| {
            let reach = longest + laser.offset.x.hypot(laser.offset.y) + margin;
            tiles_after_scan(grid, &pose, reach).ok_or_else(|| {
                SlamError::input(format!(
                    "this step would put the robot at ({}, {}) m with readings up to {} m \
                     (laser offset {} m), beyond the map's reach of ±{:.0} m from its origin \
                     (the odometry moved {} m since the last step): {}",
                    metres(pose.x),
                    metres(pose.y),
                    metres(longest),
                    metres(laser.offset.x.hypot(laser.offset.y)),
                    MAX_CELL_INDEX * grid.resolution(),
                    metres(jump),
                    if jump > 1.0 {
                        "check the odometry for a jump"
                    } else {
                        "check the initial pose, the laser offset and the ranges"
                    },
                ))
            })
        };
        let most = match self.last_processed {
            Some((odom_then, _)) => {
                let u = odom_then.relative(odom);
                // The motion model's noise stays well within the motion itself.
                let margin = 1.0 + u.x.hypot(u.y);
                let mut most = 0;
                for p in self.particles {
                    most = most.max(tiles_after(p.pose.compose(&u), &p.grid, margin)?);
                }
                most
            }
            None => tiles_after(
                self.initial_pose.unwrap_or(*odom),
                &self.particles[0].grid,
                1.0,
            )?,
        };
        if most > MAX_TILES {
            let res = self.resolution;
            return Err(SlamError::input(format!(
                "this step would grow the map to {most} tiles of {side} m (resolution {res} m), \
                 above the limit of {MAX_TILES} (about {span:.0} m × {span:.0} m at this \
                 resolution); the odometry moved {} m since the last step and the longest range \
                 reading is {} m: check the odometry for a jump, the ranges for bad values, and \
                 whether the resolution is too fine for ranges this long",
                metres(jump),
                metres(longest),
                side = TILE_SIDE as f64 * res,
                span = (MAX_TILES as f64).sqrt() * TILE_SIDE as f64 * res,
            )));
        }
        Ok(())
    }

    /// Refuses proposals that the map could not take or the weights could not hold: a pose
    /// that is not finite, or whose scan would grow the particle's map past [`MAX_TILES`] or
    /// the cell index range, or a weight increment that is not finite. The odometry is checked
    /// before (by [`validate_step`](Self::validate_step)); this catches what the settings do
    /// on top of it (a motion noise of kilometres, a matcher or sample step of kilometres,
    /// weights that overflow).
    pub fn check_proposals(
        &self,
        scan: &PreparedScan,
        outcomes: &[ProposalOutcome],
    ) -> Result<(), SlamError> {
        let offset = self.laser.offset;
        let reach = scan
            .hit_points
            .iter()
            .chain(&scan.free_points)
            .map(|p| p[0].hypot(p[1]))
            .fold(0.0, f64::max)
            + offset.x.hypot(offset.y)
            + 1.0;
        for (i, (p, o)) in self.particles.iter().zip(outcomes).enumerate() {
            let tiles = tiles_after_scan(&p.grid, &o.pose, reach);
            if tiles.is_none_or(|t| t > MAX_TILES) {
                let moved = p.pose.relative(&o.pose);
                return Err(SlamError::input(format!(
                    "particle {i}'s proposal for this step is ({}, {}) m, {} m from its last \
                     pose, which its map cannot take (at most {MAX_TILES} tiles within ±{:.0} m \
                     of the origin): check the motion noise (alpha1-alpha4, motion_min_std_*) \
                     and the matcher and sample step sizes",
                    metres(o.pose.x),
                    metres(o.pose.y),
                    metres(moved.x.hypot(moved.y)),
                    MAX_CELL_INDEX * p.grid.resolution(),
                )));
            }
            if !o.log_weight_increment.is_finite() {
                return Err(SlamError::input(format!(
                    "particle {i}'s weight increment for this step is {} (not a finite number): \
                     check likelihood_sigma, unmatched_distance and observation_gain",
                    o.log_weight_increment
                )));
            }
        }
        Ok(())
    }
}

/// Tiles `grid` would hold after a scan reaching `reach` metres around `pose`; `None` when
/// the pose is not finite or the scan would reach beyond the cell index range.
fn tiles_after_scan(grid: &OccupancyGrid, pose: &Pose2, reach: f64) -> Option<u64> {
    let res = grid.resolution();
    let corners = [
        (pose.x - reach) / res,
        (pose.y - reach) / res,
        (pose.x + reach) / res,
        (pose.y + reach) / res,
    ];
    if !pose.is_finite() || !corners.iter().all(|c| c.abs() <= MAX_CELL_INDEX) {
        return None;
    }
    Some(grid.tiles_after_covering(CellRect {
        min_x: corners[0].floor() as i32,
        min_y: corners[1].floor() as i32,
        max_x: corners[2].floor() as i32,
        max_y: corners[3].floor() as i32,
    }))
}

/// A length for a message: two decimals, or three significant digits when huge.
fn metres(v: f64) -> String {
    if v.abs() < 1e6 {
        format!("{v:.2}")
    } else {
        format!("{v:.3e}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::synthetic::laser360;
    use crate::trajectory::ParticlePath;

    fn particle() -> Particle {
        Particle {
            pose: Pose2::IDENTITY,
            log_weight: 0.0,
            path_log_weight: 0.0,
            grid: OccupancyGrid::new(0.05, 0.25),
            path: ParticlePath::default(),
        }
    }

    #[test]
    fn a_step_is_checked_against_the_laser_and_the_previous_step() {
        let laser = laser360();
        let particles = [particle()];
        let previous = StepRecord {
            stamp: 2.0,
            odom: Pose2::IDENTITY,
        };
        let mut guards = StepGuards {
            laser: &laser,
            resolution: 0.05,
            max_odometry_jump: 5.0,
            previous: Some(&previous),
            last_processed: Some((Pose2::IDENTITY, 2.0)),
            initial_pose: None,
            particles: &particles,
        };
        let ranges = vec![3.0; laser.count()];
        let at = Pose2::new(0.1, 0.0, 0.0);
        assert!(guards.validate_step(&ranges, &at, 2.5).is_ok());
        let err = |r: Result<(), SlamError>| r.unwrap_err().to_string();
        assert!(err(guards.validate_step(&ranges[1..], &at, 2.5)).contains("beams"));
        let nan = Pose2 { x: f64::NAN, ..at };
        assert!(err(guards.validate_step(&ranges, &nan, 2.5)).contains("odometry"));
        assert!(err(guards.validate_step(&ranges, &at, 1.0)).contains("decrease"));
        // A jump beyond max_odometry_jump, with both poses and the field in the message.
        let jump = Pose2::new(1400.0, 3.0, 0.0);
        let e = err(guards.validate_step(&ranges, &jump, 2.5));
        assert!(
            e.contains("jumped 1400.00 m") && e.contains("max_odometry_jump = 5.0 m"),
            "{e}"
        );
        assert!(guards
            .validate_step(&ranges, &Pose2::new(4.9, 0.0, 0.0), 2.5)
            .is_ok());
        // A stamp that jumps ahead by more than MAX_STAMP_GAP_S.
        let e = err(guards.validate_step(&ranges, &at, 1e300));
        assert!(e.contains("a clock that jumped"), "{e}");
        assert!(guards
            .validate_step(&ranges, &at, 2.0 + 0.9 * MAX_STAMP_GAP_S)
            .is_ok());
        // Without a limit, the map's reach is what refuses an absurd jump.
        guards.max_odometry_jump = 0.0;
        let far = Pose2::new(1e12, 0.0, 0.0);
        assert!(err(guards.validate_step(&ranges, &far, 2.5)).contains("map's reach"));
        // A first stamp far beyond any clock.
        guards.previous = None;
        guards.last_processed = None;
        assert!(err(guards.validate_step(&ranges, &at, 1e300)).contains("stamps are seconds"));
    }

    #[test]
    fn tiles_after_a_scan_within_and_beyond_the_cell_range() {
        let grid = OccupancyGrid::new(0.05, 0.25);
        // 2 m around the origin at 0.05 m: cells -40..40, tiles of 32 cells -2..1 in x and y.
        assert_eq!(tiles_after_scan(&grid, &Pose2::IDENTITY, 2.0), Some(16));
        let nan = Pose2::new(f64::NAN, 0.0, 0.0);
        assert_eq!(tiles_after_scan(&grid, &nan, 2.0), None);
        let beyond = Pose2::new(MAX_CELL_INDEX * 0.05, 0.0, 0.0);
        assert_eq!(tiles_after_scan(&grid, &beyond, 2.0), None);
    }

    #[test]
    fn lengths_in_messages() {
        assert_eq!(metres(1.234), "1.23");
        assert_eq!(metres(-2.5e7), "-2.500e7");
    }
}
