//! The filter's snapshot: everything a resumed run needs, as the state file's payload
//! ([`crate::state_file`] wraps it). Saving reads the filter and changes nothing; loading
//! builds a filter that goes on exactly as the saved one would have, bit for bit, on any
//! number of threads.
//!
//! What is kept: the configuration (field by field, by name, so it is checked on load as any
//! configuration is), the laser as given, the particles (poses and weights; their maps with
//! every shared tile once, their paths with every shared node once), the step records, the
//! update gate's state, the odometry delay's history, the last diagnostics and the loop
//! closer. What is not: the random generator, which has no state (every draw is keyed by the
//! seed, the processed scan and the particle), the worker pool and the proposal's tables,
//! which the configuration gives, and the loop closer's submap cache.

use serde::{Deserialize, Serialize};

use super::{fitted_laser, SlamFilter};
use crate::config::{self, ConfigValue, SlamConfig};
use crate::diagnostics::StepDiagnostics;
use crate::error::SlamError;
use crate::grid::SavedGrids;
use crate::laser::LaserGeometry;
use crate::latency::OdometryDelay;
use crate::loop_closure::LoopCloser;
use crate::particle::Particle;
use crate::pool::worker_pool;
use crate::pose::Pose2;
use crate::proposal::Proposal;
use crate::state_file;
use crate::step_input::StepRecord;
use crate::trajectory::SavedPaths;

/// A laser geometry by its parameters (the beam tables are computed again).
#[derive(Serialize, Deserialize)]
struct SavedLaser {
    angle_min: f64,
    angle_increment: f64,
    count: usize,
    range_min: f64,
    range_max: f64,
    offset: Pose2,
}

impl SavedLaser {
    fn of(l: &LaserGeometry) -> Self {
        Self {
            angle_min: l.angle_min,
            angle_increment: l.angle_increment,
            count: l.count(),
            range_min: l.range_min,
            range_max: l.range_max,
            offset: l.offset,
        }
    }

    fn restore(&self) -> Result<LaserGeometry, SlamError> {
        LaserGeometry::new(
            self.angle_min,
            self.angle_increment,
            self.count,
            self.range_min,
            self.range_max,
            self.offset,
        )
    }
}

/// A particle without its map and path (those are in [`Snapshot::grids`] and
/// [`Snapshot::paths`], in slot order).
#[derive(Serialize, Deserialize)]
struct SavedParticle {
    pose: Pose2,
    log_weight: f64,
    path_log_weight: f64,
}

/// The payload of a state file.
#[derive(Serialize, Deserialize)]
struct Snapshot {
    config: Vec<(String, ConfigValue)>,
    laser: SavedLaser,
    initial_pose: Option<Pose2>,
    particles: Vec<SavedParticle>,
    grids: SavedGrids,
    paths: SavedPaths,
    steps: Vec<StepRecord>,
    last_processed: Option<(Pose2, f64)>,
    processed_count: u64,
    travel_since_update: (f64, f64),
    delay: OdometryDelay,
    diagnostics: StepDiagnostics,
    loop_closer: Option<LoopCloser>,
}

impl SlamFilter {
    /// The filter's state as a state file's bytes. The filter is not changed.
    pub fn save_state(&self) -> Vec<u8> {
        let snapshot = Snapshot {
            config: config::FIELDS
                .iter()
                .map(|f| (f.name.to_string(), f.value_in(&self.config)))
                .collect(),
            laser: SavedLaser::of(&self.given_laser),
            initial_pose: self.initial_pose,
            particles: self
                .particles
                .iter()
                .map(|p| SavedParticle {
                    pose: p.pose,
                    log_weight: p.log_weight,
                    path_log_weight: p.path_log_weight,
                })
                .collect(),
            grids: SavedGrids::of(self.particles.iter().map(|p| &p.grid)),
            paths: SavedPaths::of(self.particles.iter().map(|p| &p.path)),
            steps: self.steps.clone(),
            last_processed: self.last_processed,
            processed_count: self.processed_count,
            travel_since_update: self.travel_since_update,
            delay: self.delay.clone(),
            diagnostics: self.diagnostics,
            loop_closer: self.loop_closer.clone(),
        };
        let payload = postcard::to_stdvec(&snapshot).expect("the snapshot encodes");
        state_file::wrap(&payload)
    }

    /// The filter a state file holds. `threads` (0 = all cores) replaces the saved thread
    /// count when given; the results do not depend on it.
    pub fn load_state(bytes: &[u8], threads: Option<usize>) -> Result<Self, SlamError> {
        let payload = state_file::unwrap(bytes)?;
        let s: Snapshot = postcard::from_bytes(payload).map_err(|e| {
            SlamError::state(format!(
                "the state file's checksum holds but its contents do not decode ({e}): it was \
                 not written by this format version"
            ))
        })?;
        let bad =
            |what: String| SlamError::state(format!("the state file is inconsistent: {what}"));
        let mut config = SlamConfig::default();
        for (name, value) in s.config {
            config.set(&name, value).map_err(|e| bad(e.to_string()))?;
        }
        if let Some(t) = threads {
            config.set("threads", ConfigValue::Int(t as i128))?;
        }
        config.validate().map_err(|e| bad(e.to_string()))?;
        let given_laser = s.laser.restore().map_err(|e| bad(e.to_string()))?;
        let (laser, max_usable_range) = fitted_laser(&config, &given_laser)?;
        let n = s.particles.len();
        if n != config.particles {
            return Err(bad(format!(
                "{n} particles, the configuration says {}",
                config.particles
            )));
        }
        let grids = s.grids.restore().map_err(bad)?;
        let paths = s.paths.restore().map_err(bad)?;
        if grids.len() != n || paths.len() != n {
            return Err(bad(format!(
                "{n} particles with {} maps and {} paths",
                grids.len(),
                paths.len()
            )));
        }
        if grids.iter().any(|g| g.resolution() != config.resolution) {
            return Err(bad("a map's resolution is not the configuration's".into()));
        }
        if s.processed_count > s.steps.len() as u64 {
            return Err(bad(format!(
                "{} processed scans in {} steps",
                s.processed_count,
                s.steps.len()
            )));
        }
        if s.loop_closer.is_some() != config.loop_closure {
            return Err(bad("the loop closer does not match loop_closure".into()));
        }
        let particles = s
            .particles
            .into_iter()
            .zip(grids.into_iter().zip(paths))
            .map(|(p, (grid, path))| Particle {
                pose: p.pose,
                log_weight: p.log_weight,
                path_log_weight: p.path_log_weight,
                grid,
                path,
            })
            .collect();
        Ok(Self {
            proposal: Proposal::of(&config),
            pool: worker_pool(config.threads)?,
            config,
            given_laser,
            laser,
            max_usable_range,
            particles,
            steps: s.steps,
            initial_pose: s.initial_pose,
            last_processed: s.last_processed,
            processed_count: s.processed_count,
            travel_since_update: s.travel_since_update,
            delay: s.delay,
            diagnostics: s.diagnostics,
            loop_closer: s.loop_closer,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::Method;
    use crate::synthetic::{laser360, Room};
    use crate::trajectory::Between;

    /// Drives `filter` round the room for `steps` steps from step `from`, returning each pose.
    fn drive(filter: &mut SlamFilter, room: &Room, from: usize, steps: usize) -> Vec<Pose2> {
        let laser = laser360();
        (from..from + steps)
            .map(|i| {
                let t = i as f64 * 0.2;
                let truth = Pose2::new(1.5 * t.cos(), 1.0 * t.sin(), t + 1.57);
                let ranges = room.scan(&laser, &truth);
                filter.step(&ranges, truth, i as f64 * 0.1).unwrap()
            })
            .collect()
    }

    fn config(method: Method, loop_closure: bool, threads: usize) -> SlamConfig {
        SlamConfig {
            method,
            particles: 8,
            threads,
            loop_closure,
            linear_update: 0.1,
            angular_update: 0.1,
            ..SlamConfig::default()
        }
    }

    #[test]
    fn a_resumed_filter_goes_on_bit_for_bit() {
        let room = Room::office();
        for (method, lc) in [
            (Method::Fusion, true),
            (Method::Gmapping, false),
            (Method::Rbpf, true),
        ] {
            let mut whole = SlamFilter::new(config(method, lc, 1), laser360(), None).unwrap();
            let mut first = SlamFilter::new(config(method, lc, 1), laser360(), None).unwrap();
            let a = drive(&mut whole, &room, 0, 40);
            let b = drive(&mut first, &room, 0, 20);
            let bytes = first.save_state();
            assert_eq!(bytes, first.save_state(), "saving changes nothing");
            // Resumed on another thread count.
            let mut resumed = SlamFilter::load_state(&bytes, Some(2)).unwrap();
            assert_eq!(resumed.config().threads, 2);
            let c = drive(&mut resumed, &room, 20, 20);
            let joined: Vec<Pose2> = b.into_iter().chain(c).collect();
            assert_eq!(a, joined, "{method:?}");
            for between in [Between::Forward, Between::Smoothed] {
                let i = whole.best_index();
                assert_eq!(
                    whole.trajectory_of(i, between),
                    resumed.trajectory_of(i, between)
                );
            }
            assert_eq!(whole.weights(), resumed.weights());
            assert_eq!(whole.map_memory_bytes(), resumed.map_memory_bytes());
            assert_eq!(whole.loop_closures(), resumed.loop_closures());
        }
    }

    #[test]
    fn a_state_file_that_decodes_to_nonsense_is_refused() {
        let mut f = SlamFilter::new(config(Method::Fusion, false, 1), laser360(), None).unwrap();
        drive(&mut f, &Room::office(), 0, 3);
        let bytes = f.save_state();
        let payload = state_file::unwrap(&bytes).unwrap();
        // A payload cut short, re-wrapped with a valid checksum: decodes to an error, not a
        // panic.
        let cut = state_file::wrap(&payload[..payload.len() / 2]);
        let e = SlamFilter::load_state(&cut, None).err().unwrap();
        assert!(matches!(e, SlamError::State(_)), "{e}");
    }
}
