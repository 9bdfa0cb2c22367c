//! The Rao-Blackwellized particle filter: `rbpf`, `gmapping` and `fusion` (docs/ALGORITHM.md,
//! "The three filters"). This file holds the step's orchestration only.
//!
//! One `step` takes a scan and an odometry pose. Its input is checked first
//! ([`crate::step_input`]). Scans that pass the update gate are processed: every particle draws
//! its proposal ([`crate::proposal`]; in parallel, each from its own random stream keyed by
//! seed, processed-scan number and particle slot, so the result does not depend on threads),
//! the weights are normalised, the particle set may be resampled ([`crate::resampling`],
//! copying map tile pointers, never grids) and finally the surviving particles write the scan
//! into their maps ([`crate::map_update`]). With `loop_closure` on, the back end
//! ([`crate::loop_closure`]) then looks for a loop; when it corrects the trajectory, the map
//! is rebuilt from the optimised poses and every particle is re-seeded on it. What the step
//! did is in [`StepDiagnostics`].

use std::time::Instant;

use rayon::prelude::*;

use crate::config::SlamConfig;
use crate::diagnostics::StepDiagnostics;
use crate::error::{Shown, SlamError};
use crate::grid::{CellRect, OccupancyGrid};
use crate::laser::{LaserGeometry, PreparedScan};
use crate::latency::OdometryDelay;
use crate::loop_closure::{Closure, LoopCloser, LoopClosureParams, Node};
use crate::map_update::integrate_scan;
use crate::particle::Particle;
use crate::pool::worker_pool;
use crate::pose::Pose2;
use crate::proposal::{Proposal, ProposalOutcome};
use crate::resampling::{apply_resampling, effective_sample_size, ResamplingPolicy};
use crate::rng::Rng;
use crate::smoother::{smooth, SmootherNoise};
use crate::spread::pose_spread;
use crate::step_input::{StepGuards, StepRecord};
use crate::trajectory::{fill_steps, Between, ParticlePath};

mod snapshot;

/// The SLAM filter.
pub struct SlamFilter {
    config: SlamConfig,
    /// The laser geometry as the caller gave it (the constructor's, or the last step's).
    given_laser: LaserGeometry,
    /// The same, its range cut at `max_range`: what the steps use.
    laser: LaserGeometry,
    proposal: Proposal,
    max_usable_range: f64,
    pool: rayon::ThreadPool,
    particles: Vec<Particle>,
    steps: Vec<StepRecord>,
    initial_pose: Option<Pose2>,
    /// Odometry pose and stamp at the last processed step.
    last_processed: Option<(Pose2, f64)>,
    processed_count: u64,
    /// Odometry path length (m) and summed |rotation| (rad) since the last processed scan.
    travel_since_update: (f64, f64),
    /// The odometry at each scan's acquisition time (`config.scan_latency`).
    delay: OdometryDelay,
    diagnostics: StepDiagnostics,
    /// The loop-closure back end (`config.loop_closure`).
    loop_closer: Option<LoopCloser>,
}

impl SlamFilter {
    /// A filter for the given laser. `initial_pose` is the map-frame pose of the first step;
    /// `None` makes the map frame equal to the odometry frame.
    pub fn new(
        config: SlamConfig,
        laser: LaserGeometry,
        initial_pose: Option<Pose2>,
    ) -> Result<Self, SlamError> {
        config.validate()?;
        if let Some(p) = initial_pose {
            if !p.is_finite() {
                return Err(SlamError::config("initial_pose must be finite"));
            }
        }
        let given_laser = laser;
        let (laser, max_usable_range) = fitted_laser(&config, &given_laser)?;
        let proposal = Proposal::of(&config);
        let pool = worker_pool(config.threads)?;
        let particles = (0..config.particles)
            .map(|_| Particle {
                pose: initial_pose.unwrap_or_default(),
                log_weight: 0.0,
                path_log_weight: 0.0,
                grid: OccupancyGrid::new(config.resolution, config.occupancy_threshold()),
                path: ParticlePath::default(),
            })
            .collect();
        let delay = OdometryDelay::new(config.scan_latency);
        let loop_closer = config.loop_closure.then(|| {
            LoopCloser::new(
                LoopClosureParams::of(&config),
                proposal.model.clone(),
                proposal.matcher.clone(),
            )
        });
        Ok(Self {
            config,
            given_laser,
            laser,
            proposal,
            max_usable_range,
            pool,
            particles,
            steps: Vec::new(),
            initial_pose,
            last_processed: None,
            processed_count: 0,
            travel_since_update: (0.0, 0.0),
            delay,
            diagnostics: StepDiagnostics::default(),
            loop_closer,
        })
    }

    /// An independent copy of the filter in its current state, with its own worker pool.
    /// The particles' maps share their tiles copy-on-write, so the copy is cheap. Random
    /// draws are keyed by the seed, the step and the particle, so the copy and the original
    /// give the same results when given the same scans.
    pub fn try_clone(&self) -> Result<Self, SlamError> {
        Ok(Self {
            config: self.config.clone(),
            given_laser: self.given_laser.clone(),
            laser: self.laser.clone(),
            proposal: self.proposal.clone(),
            max_usable_range: self.max_usable_range,
            pool: worker_pool(self.config.threads)?,
            particles: self.particles.clone(),
            steps: self.steps.clone(),
            initial_pose: self.initial_pose,
            last_processed: self.last_processed,
            processed_count: self.processed_count,
            travel_since_update: self.travel_since_update,
            delay: self.delay.clone(),
            diagnostics: self.diagnostics,
            loop_closer: self.loop_closer.clone(),
        })
    }

    /// The configuration the filter was made with.
    pub fn config(&self) -> &SlamConfig {
        &self.config
    }

    /// The laser geometry of the last step (the one the filter was made with, unless
    /// [`step_with_laser`](Self::step_with_laser) changed it), its range cut at `max_range`.
    pub fn laser(&self) -> &LaserGeometry {
        &self.laser
    }

    /// The laser geometry as the caller gave it: the constructor's, or the last
    /// [`step_with_laser`](Self::step_with_laser)'s.
    pub fn given_laser(&self) -> &LaserGeometry {
        &self.given_laser
    }

    /// The map-frame pose of the first step, if the constructor was given one.
    pub fn initial_pose(&self) -> Option<Pose2> {
        self.initial_pose
    }

    /// The stamp (s) and odometry pose of the last accepted step as they were given (before
    /// the scan latency's look-back), `None` before the first step.
    pub fn last_reading(&self) -> Option<(f64, Pose2)> {
        self.delay
            .last_reading()
            .or_else(|| self.steps.last().map(|s| (s.stamp, s.odom)))
    }

    /// The particles, in slot order.
    pub fn particles(&self) -> &[Particle] {
        &self.particles
    }

    /// What the last step did.
    pub fn diagnostics(&self) -> &StepDiagnostics {
        &self.diagnostics
    }

    /// Number of `step` calls so far.
    pub fn step_count(&self) -> usize {
        self.steps.len()
    }

    /// Number of processed scans so far.
    pub fn processed_count(&self) -> u64 {
        self.processed_count
    }

    /// Normalised particle weights.
    pub fn weights(&self) -> Vec<f64> {
        let m = self
            .particles
            .iter()
            .map(|p| p.log_weight)
            .fold(f64::NEG_INFINITY, f64::max);
        let w: Vec<f64> = self
            .particles
            .iter()
            .map(|p| (p.log_weight - m).exp())
            .collect();
        let s: f64 = w.iter().sum();
        w.into_iter().map(|x| x / s).collect()
    }

    /// Index of the best particle: the highest accumulated log weight (lowest index on ties).
    pub fn best_index(&self) -> usize {
        let mut best = 0;
        for (i, p) in self.particles.iter().enumerate() {
            if p.path_log_weight > self.particles[best].path_log_weight {
                best = i;
            }
        }
        best
    }

    /// Pose of particle `i` now (its last processed pose moved by the odometry since).
    pub fn particle_pose_now(&self, i: usize) -> Pose2 {
        let p = &self.particles[i];
        match (self.last_processed, self.steps.last()) {
            (Some((odom_then, _)), Some(now)) => p.pose.compose(&odom_then.relative(&now.odom)),
            _ => p.pose,
        }
    }

    /// Bytes of map memory held by all particles, each shared tile counted once.
    pub fn map_memory_bytes(&self) -> usize {
        let mut addrs: Vec<usize> = self
            .particles
            .iter()
            .flat_map(|p| p.grid.tile_addresses())
            .collect();
        addrs.sort_unstable();
        addrs.dedup();
        addrs.len() * OccupancyGrid::TILE_BYTES
    }

    /// Checks a step's input without changing anything ([`StepGuards::validate_step`]).
    pub fn validate_step(&self, ranges: &[f64], odom: &Pose2, stamp: f64) -> Result<(), SlamError> {
        self.guards().validate_step(ranges, odom, stamp)
    }

    /// What the input guards check a step against.
    fn guards(&self) -> StepGuards<'_> {
        StepGuards {
            laser: &self.laser,
            resolution: self.config.resolution,
            max_odometry_jump: self.config.max_odometry_jump,
            previous: self.steps.last(),
            last_processed: self.last_processed,
            initial_pose: self.initial_pose,
            particles: &self.particles,
        }
    }

    /// The update gate. `travel` is the path length (metres) and the summed absolute rotation
    /// (radians) of the odometry since the last processed scan, as GMapping counts them, so a
    /// robot that drives away and back still gets its scans processed.
    fn should_process(&self, travel: (f64, f64), stamp: f64) -> bool {
        let Some((_, last_stamp)) = self.last_processed else {
            return true;
        };
        travel.0 >= self.config.linear_update
            || travel.1 >= self.config.angular_update
            || (self.config.temporal_update >= 0.0
                && stamp - last_stamp >= self.config.temporal_update)
    }

    /// [`step`](Self::step) for a scan taken with another laser geometry than the filter's
    /// (a driver whose beam count changes from scan to scan); it becomes the filter's geometry
    /// for the steps after it. The map and the particles do not depend on the geometry. A
    /// refused step keeps the previous geometry, like everything else.
    pub fn step_with_laser(
        &mut self,
        laser: &LaserGeometry,
        ranges: &[f64],
        odom: Pose2,
        stamp: f64,
    ) -> Result<Pose2, SlamError> {
        let (fitted, usable) = fitted_laser(&self.config, laser)?;
        let previous_given = std::mem::replace(&mut self.given_laser, laser.clone());
        let previous_laser = std::mem::replace(&mut self.laser, fitted);
        let previous_usable = std::mem::replace(&mut self.max_usable_range, usable);
        let result = self.step(ranges, odom, stamp);
        if result.is_err() {
            self.given_laser = previous_given;
            self.laser = previous_laser;
            self.max_usable_range = previous_usable;
        }
        result
    }

    /// Processes one scan and odometry pose; returns the best particle's pose (map frame).
    /// With a `scan_latency`, the odometry used (and recorded) is that at the scan's
    /// acquisition time, interpolated from this and earlier steps' readings.
    pub fn step(&mut self, ranges: &[f64], odom: Pose2, stamp: f64) -> Result<Pose2, SlamError> {
        self.validate_step(ranges, &odom, stamp)?;
        let started = Instant::now();
        let mut delay = self.delay.clone();
        let odom = delay.at_scan(stamp, odom);
        let index = self.steps.len();
        let travel = match self.steps.last() {
            Some(prev) => {
                let d = prev.odom.relative(&odom);
                (
                    self.travel_since_update.0 + d.x.hypot(d.y),
                    self.travel_since_update.1 + d.theta.abs(),
                )
            }
            None => (0.0, 0.0),
        };
        let process = self.should_process(travel, stamp);
        // Everything that can fail happens before the filter changes: a refused step leaves
        // it as it was.
        let work = if process {
            let scan = PreparedScan::new(
                &self.laser,
                ranges,
                self.max_usable_range,
                self.config.beam_skip,
                self.config.clear_no_return,
            );
            let outcomes = match self.last_processed {
                Some((odom_then, _)) => {
                    let outcomes = self.propose_all(&scan, &odom_then.relative(&odom));
                    self.guards().check_proposals(&scan, &outcomes)?;
                    Some(outcomes)
                }
                None => None,
            };
            Some((scan, outcomes))
        } else {
            None
        };
        self.delay = delay;
        self.travel_since_update = if process { (0.0, 0.0) } else { travel };
        self.steps.push(StepRecord { stamp, odom });
        if let Some((scan, outcomes)) = work {
            let integrate = match outcomes {
                None => {
                    self.first_scan(&scan, index);
                    false
                }
                Some(outcomes) => {
                    self.update(&scan, outcomes, index);
                    true
                }
            };
            self.last_processed = Some((odom, stamp));
            self.processed_count += 1;
            self.integrate_and_close_loops(scan, index, stamp, integrate);
        }
        let weights = self.weights();
        if !process {
            self.diagnostics = StepDiagnostics {
                processed: false,
                n_eff: effective_sample_size(&weights),
                ..StepDiagnostics::default()
            };
        }
        let poses: Vec<Pose2> = (0..self.particles.len())
            .map(|i| self.particle_pose_now(i))
            .collect();
        let (position, heading) = pose_spread(&poses, &weights);
        self.diagnostics.position_spread_m = position;
        self.diagnostics.heading_spread_rad = heading;
        self.diagnostics.step_time_s = started.elapsed().as_secs_f64();
        Ok(self.particle_pose_now(self.best_index()))
    }

    fn first_scan(&mut self, scan: &PreparedScan, index: usize) {
        let pose = self.initial_pose.unwrap_or(self.steps[index].odom);
        let mut grid =
            OccupancyGrid::new(self.config.resolution, self.config.occupancy_threshold());
        integrate_scan(&mut grid, scan, &pose.compose(&self.laser.offset));
        for p in &mut self.particles {
            p.pose = pose;
            p.grid = grid.clone();
            p.path.push(index, pose);
        }
        self.diagnostics = StepDiagnostics {
            processed: true,
            n_eff: self.particles.len() as f64,
            ..StepDiagnostics::default()
        };
    }

    /// Writes the processed scan into every particle's map (when `integrate`) and hands it to
    /// the loop closer, both at once: the closer reads none of the particles' maps, so the
    /// result is the same as one after the other. Then applies the correction the closer
    /// returns.
    fn integrate_and_close_loops(
        &mut self,
        scan: PreparedScan,
        index: usize,
        stamp: f64,
        integrate: bool,
    ) {
        let mut closer = self.loop_closer.take();
        let recent = closer
            .as_mut()
            .map(|c| self.add_loop_node(c, scan.clone(), index, stamp));
        let offset = self.laser.offset;
        let particles = &mut self.particles;
        let (_, correction) = self.pool.install(|| {
            rayon::join(
                || {
                    if integrate {
                        particles.par_iter_mut().for_each(|p| {
                            integrate_scan(&mut p.grid, &scan, &p.pose.compose(&offset))
                        });
                    }
                },
                || match (closer.as_mut(), recent) {
                    (Some(c), Some(recent)) => c.after_step(&recent),
                    _ => None,
                },
            )
        });
        let Some(closer) = closer else {
            return;
        };
        if let Some(poses) = correction {
            let grid = closer.map_at(&poses);
            let mut path = ParticlePath::default();
            for (step, pose) in closer.node_steps().zip(&poses) {
                path.push(step, *pose);
            }
            let now = poses[poses.len() - 1];
            for p in &mut self.particles {
                p.pose = now;
                p.grid = grid.clone();
                p.path = path.clone();
                p.log_weight = 0.0;
                p.path_log_weight = 0.0;
            }
        }
        let counts = closer.step_counts();
        self.diagnostics.loop_closures = counts.accepted;
        self.diagnostics.loop_rejections = counts.rejected;
        self.loop_closer = Some(closer);
    }

    /// Adds the processed scan to `closer` as a node at the best particle's pose; returns the
    /// best particle's recent poses (oldest first) that the closer's step takes.
    fn add_loop_node(
        &self,
        closer: &mut LoopCloser,
        scan: PreparedScan,
        index: usize,
        stamp: f64,
    ) -> Vec<Pose2> {
        let best = self.best_index();
        let node = Node {
            step: index,
            stamp,
            scan,
            laser_offset: self.laser.offset,
            travel_m: 0.0,
        };
        closer.add_node(node, &self.particles[best].pose);
        let mut recent: Vec<Pose2> = self.particles[best]
            .path
            .iter()
            .take(closer.recent_len())
            .map(|(_, pose)| pose)
            .collect();
        recent.reverse();
        recent
    }

    /// The loop closures accepted so far, oldest first (none without `loop_closure`).
    pub fn loop_closures(&self) -> &[Closure] {
        self.loop_closer.as_ref().map_or(&[], |c| c.closures())
    }

    /// Loop-closure candidates rejected so far.
    pub fn loop_rejections(&self) -> usize {
        self.loop_closer.as_ref().map_or(0, |c| c.rejected_count())
    }

    /// Every particle's proposal for the motion `u` (nothing changes yet).
    fn propose_all(&self, scan: &PreparedScan, u: &Pose2) -> Vec<ProposalOutcome> {
        let seed = self.config.seed;
        let step_key = self.processed_count;
        let offset = &self.laser.offset;
        let n = self.particles.len();
        self.pool.install(|| {
            self.particles
                .par_iter()
                .enumerate()
                .map(|(slot, p)| {
                    let mut rng = Rng::from_keys(seed, &[step_key, slot as u64, 1]);
                    self.proposal.draw(p, scan, offset, u, n, &mut rng)
                })
                .collect()
        })
    }

    /// Takes the proposals: the particles' poses and weights, the resampling, the diagnostics
    /// and the paths. The scan is written into the maps after it, by
    /// [`integrate_and_close_loops`](Self::integrate_and_close_loops).
    fn update(&mut self, scan: &PreparedScan, outcomes: Vec<ProposalOutcome>, index: usize) {
        let seed = self.config.seed;
        let step_key = self.processed_count;
        for (p, o) in self.particles.iter_mut().zip(&outcomes) {
            p.pose = o.pose;
            p.log_weight += o.log_weight_increment;
            p.path_log_weight += o.log_weight_increment;
        }
        let max_lw = self
            .particles
            .iter()
            .map(|p| p.log_weight)
            .fold(f64::NEG_INFINITY, f64::max);
        for p in &mut self.particles {
            p.log_weight -= max_lw;
        }
        let weights = self.weights();
        let n_eff = effective_sample_size(&weights);
        let n = self.particles.len();
        let best_before = self.best_index();
        let c = &self.config;
        let policy = ResamplingPolicy::of(
            c.method,
            c.fused_resampling,
            c.resampler,
            c.resample_threshold,
        );
        let mut rng = Rng::from_keys(seed, &[step_key, u64::MAX, 2]);
        let resampling = policy.decide(&weights, n_eff, &mut rng);
        if resampling.due {
            apply_resampling(&mut self.particles, &resampling.parents);
        }
        let best_outcome = &outcomes[best_before];
        self.diagnostics = StepDiagnostics {
            processed: true,
            n_eff,
            sample_variance: resampling.sample_variance,
            resampled: resampling.due,
            match_score: best_outcome.score,
            matched_fraction: best_outcome.matched as f64
                / scan.likelihood_beams.len().max(1) as f64,
            failed_matches: outcomes.iter().filter(|o| o.failed).count(),
            proposal_n_eff: outcomes.iter().map(|o| o.proposal_n_eff).sum::<f64>() / n as f64,
            ..StepDiagnostics::default()
        };
        for p in &mut self.particles {
            p.path.push(index, p.pose);
        }
    }

    /// `(stamp, pose)` of every step for the best particle's path, interpolated between the
    /// processed steps and smoothed against odometry ([`Between::Smoothed`]).
    pub fn trajectory(&self) -> Vec<(f64, Pose2)> {
        self.trajectory_of(self.best_index(), Between::Smoothed)
    }

    /// Like [`trajectory`](Self::trajectory), for particle `i`, with the unprocessed steps
    /// filled as `between` says.
    pub fn trajectory_of(&self, i: usize, between: Between) -> Vec<(f64, Pose2)> {
        let mut at: Vec<Option<Pose2>> = vec![None; self.steps.len()];
        for (step, pose) in self.particles[i].path.iter() {
            at[step] = Some(pose);
        }
        let odom: Vec<Pose2> = self.steps.iter().map(|s| s.odom).collect();
        let stamps: Vec<f64> = self.steps.iter().map(|s| s.stamp).collect();
        // The update gate's own exchange rate between metres and radians (1 m/rad if unset).
        let (lin, ang) = (self.config.linear_update, self.config.angular_update);
        let metres_per_radian = if lin > 0.0 && ang > 0.0 {
            lin / ang
        } else {
            1.0
        };
        let mut poses = fill_steps(&at, &odom, &stamps, metres_per_radian, between);
        if between == Between::Smoothed {
            let c = &self.config;
            let noise = SmootherNoise {
                pose_std_xy: c.smoother_pose_std_xy,
                pose_std_theta: c.smoother_pose_std_theta,
                odom_std_xy: c.smoother_odom_std_xy,
                odom_std_theta: c.smoother_odom_std_theta,
                metres_per_radian,
            };
            poses = smooth(&at, &odom, &poses, &noise);
        }
        stamps.into_iter().zip(poses).collect()
    }

    /// The best particle's map.
    pub fn best_grid(&self) -> &OccupancyGrid {
        &self.particles[self.best_index()].grid
    }

    /// The cells of the best particle's map a dense copy covers (its observed bounds),
    /// `None` before the first scan; refused above [`MAX_MAP_CELLS`].
    pub fn best_map_rect(&self) -> Result<Option<CellRect>, SlamError> {
        let grid = self.best_grid();
        let Some(rect) = grid.visited_bounds() else {
            return Ok(None);
        };
        let cells = rect.width() as u64 * rect.height() as u64;
        if cells > MAX_MAP_CELLS as u64 {
            let res = grid.resolution();
            return Err(SlamError::input(format!(
                "the map spans {} × {} cells ({:.0} m × {:.0} m at {} m), {cells} cells, above \
                 the limit of {MAX_MAP_CELLS} for a dense map (its {} MB); bounds that wide \
                 come from an odometry jump or a bad range reading, or ask for a coarser \
                 resolution",
                rect.width(),
                rect.height(),
                rect.width() as f64 * res,
                rect.height() as f64 * res,
                Shown(res),
                MAX_MAP_CELLS * 5 / 1_000_000,
            )));
        }
        Ok(Some(rect))
    }
}

/// The most cells of a dense map ([`SlamFilter::best_map_rect`]): 2²⁶, about 67 million, or
/// 335 MB as int8 values with float32 probabilities; 410 m × 410 m at 0.05 m.
pub const MAX_MAP_CELLS: usize = 1 << 26;

/// The laser as the filter uses it, its range cut at the config's `max_range`, and the range
/// (metres) up to which a no-return clears free space.
fn fitted_laser(
    config: &SlamConfig,
    laser: &LaserGeometry,
) -> Result<(LaserGeometry, f64), SlamError> {
    let max_range = if config.max_range > 0.0 {
        config.max_range.min(laser.range_max)
    } else {
        laser.range_max
    };
    if max_range <= laser.range_min {
        return Err(SlamError::config(format!(
            "max_range = {} m cuts every beam: it must exceed the laser's range_min ({} m); \
             raise max_range, or set it to 0 to use the laser's range_max",
            Shown(config.max_range),
            Shown(laser.range_min)
        )));
    }
    let fitted = LaserGeometry::new(
        laser.angle_min,
        laser.angle_increment,
        laser.count(),
        laser.range_min,
        max_range,
        laser.offset,
    )?;
    let max_usable_range = if config.max_usable_range > 0.0 {
        config.max_usable_range.min(max_range)
    } else {
        max_range
    };
    Ok((fitted, max_usable_range))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::Method;
    use crate::synthetic::{laser360, Room};

    /// A loop through the synthetic room: true poses and odometry with a heading drift.
    fn drive(steps: usize) -> (Vec<Pose2>, Vec<Pose2>) {
        let mut truth = Vec::new();
        let mut odom = Vec::new();
        let mut t = Pose2::new(1.0, 0.8, 0.0);
        let mut o = t;
        let mut rng = Rng::from_keys(99, &[]);
        for i in 0..steps {
            truth.push(t);
            odom.push(o);
            // A rounded rectangle: straight, then turn.
            let phase = (i / 25) % 4;
            let u = if i % 25 < 20 {
                Pose2::new(0.16, 0.0, 0.0)
            } else {
                Pose2::new(0.02, 0.0, std::f64::consts::FRAC_PI_2 / 5.0)
            };
            let u = if phase % 2 == 1 {
                Pose2::new(u.x * 0.55, u.y, u.theta)
            } else {
                u
            };
            t = t.compose(&u);
            let noisy = Pose2::new(
                u.x * (1.0 + 0.05 * rng.normal()),
                0.0,
                u.theta * 1.03 + 0.01 * rng.normal(),
            );
            o = o.compose(&noisy);
        }
        (truth, odom)
    }

    fn run(method: Method, threads: usize, steps: usize) -> (Vec<(f64, Pose2)>, Vec<Pose2>) {
        let room = Room::new();
        let laser = laser360();
        let config = SlamConfig {
            method,
            particles: 12,
            seed: 42,
            threads,
            linear_update: 0.3,
            angular_update: 0.3,
            ..SlamConfig::default()
        };
        let (truth, odom) = drive(steps);
        let mut f = SlamFilter::new(config, laser.clone(), Some(truth[0])).unwrap();
        for (i, (t, o)) in truth.iter().zip(&odom).enumerate() {
            f.step(&room.scan(&laser, t), *o, i as f64 * 0.2).unwrap();
        }
        (f.trajectory(), truth)
    }

    /// Two laps and a half of the synthetic loop with loop closure on or off: the filter and
    /// the true poses.
    fn run_loops(threads: usize, loop_closure: bool) -> (SlamFilter, Vec<Pose2>) {
        let room = Room::new();
        let laser = laser360();
        let config = SlamConfig {
            method: Method::Fusion,
            particles: 8,
            seed: 7,
            threads,
            linear_update: 0.3,
            angular_update: 0.3,
            loop_closure,
            loop_min_travel: 6.0,
            ..SlamConfig::default()
        };
        let (truth, odom) = drive(250);
        let mut f = SlamFilter::new(config, laser.clone(), Some(truth[0])).unwrap();
        for (i, (t, o)) in truth.iter().zip(&odom).enumerate() {
            f.step(&room.scan(&laser, t), *o, i as f64 * 0.2).unwrap();
        }
        (f, truth)
    }

    #[test]
    fn loop_closures_are_true_and_the_same_on_one_and_two_threads() {
        let (one, truth) = run_loops(1, true);
        let (two, _) = run_loops(2, true);
        assert_eq!(one.trajectory(), two.trajectory());
        assert_eq!(one.loop_closures(), two.loop_closures());
        assert!(!one.loop_closures().is_empty(), "the loop is driven twice");
        for c in one.loop_closures() {
            let true_relative = truth[c.from_step].relative(&truth[c.to_step]);
            let off = true_relative.relative(&c.relative);
            assert!(
                off.x.hypot(off.y) < 0.1 && off.theta.abs() < 0.03,
                "closure {c:?} is {off:?} from the truth"
            );
        }
        // The optimised trajectory is at least as good as the paper's filter's.
        let mean_error = |f: &SlamFilter| {
            let traj = f.trajectory();
            traj.iter()
                .zip(&truth)
                .map(|((_, p), t)| p.distance(t))
                .sum::<f64>()
                / traj.len() as f64
        };
        let (paper, _) = run_loops(2, false);
        assert!(paper.loop_closures().is_empty() && paper.loop_rejections() == 0);
        let (with, without) = (mean_error(&one), mean_error(&paper));
        assert!(
            with < 0.08 && with <= 1.2 * without,
            "{with} m with, {without} m without"
        );
    }

    #[test]
    fn a_proposal_beyond_the_map_is_refused_and_the_filter_is_unchanged() {
        // Motion noise of 300 000 km passes validation; its draw must not reach the map.
        let room = Room::office();
        let laser = laser360();
        let config = SlamConfig {
            method: Method::Rbpf,
            particles: 2,
            motion_min_std_xy: 3e8,
            ..SlamConfig::default()
        };
        let start = Pose2::new(1.0, 0.8, 0.0);
        let mut f = SlamFilter::new(config, laser.clone(), Some(start)).unwrap();
        f.step(&room.scan(&laser, &start), start, 0.0).unwrap();
        let moved = Pose2::new(1.6, 0.8, 0.0);
        let err = f.step(&room.scan(&laser, &moved), moved, 1.0).unwrap_err();
        assert!(err.to_string().contains("proposal"), "{err}");
        assert_eq!((f.step_count(), f.processed_count), (1, 1));
        assert_eq!(f.particles()[0].pose, start);
    }

    #[test]
    fn same_seed_same_trajectory_on_one_and_two_threads() {
        for method in [Method::Rbpf, Method::Gmapping, Method::Fusion] {
            let (a, _) = run(method, 1, 60);
            let (b, _) = run(method, 2, 60);
            assert_eq!(a, b, "{method:?}");
        }
    }

    #[test]
    fn filters_track_the_synthetic_loop_better_than_odometry() {
        let steps = 100;
        let (_, odom) = drive(steps);
        for method in [Method::Gmapping, Method::Fusion] {
            let (traj, truth) = run(method, 2, steps);
            let err = |p: &Pose2, t: &Pose2| p.distance(t);
            let slam: f64 = traj
                .iter()
                .zip(&truth)
                .map(|((_, p), t)| err(p, t))
                .sum::<f64>()
                / steps as f64;
            // Odometry expressed from the true start pose.
            let o0 = odom[0];
            let t0 = truth[0];
            let odo: f64 = odom
                .iter()
                .zip(&truth)
                .map(|(o, t)| err(&t0.compose(&o0.relative(o)), t))
                .sum::<f64>()
                / steps as f64;
            assert!(slam < 0.08, "{method:?}: mean error {slam} m");
            assert!(
                slam < 0.5 * odo,
                "{method:?}: slam {slam} m vs odometry {odo} m"
            );
        }
    }

    #[test]
    fn rejected_step_changes_nothing() {
        let laser = laser360();
        let mut f = SlamFilter::new(SlamConfig::default(), laser.clone(), None).unwrap();
        let room = Room::new();
        let p = Pose2::new(1.0, 1.0, 0.0);
        f.step(&room.scan(&laser, &p), p, 1.0).unwrap();
        let before = f.trajectory();
        assert!(f.step(&[1.0; 10], p, 2.0).is_err());
        assert!(f
            .step(&room.scan(&laser, &p), Pose2 { x: f64::NAN, ..p }, 2.0)
            .is_err());
        assert!(f.step(&room.scan(&laser, &p), p, 0.5).is_err());
        assert_eq!(f.trajectory(), before);
        assert_eq!(f.step_count(), 1);
    }

    #[test]
    fn scans_of_changing_beam_counts_track_the_loop() {
        // Every third scan has one beam fewer and every fifth comes from a 180° laser at an
        // offset, as from a driver whose count changes; the trajectory must still follow the
        // truth as closely as with one laser.
        let steps = 100;
        let room = Room::new();
        let full = laser360();
        let short = LaserGeometry::new(
            full.angle_min,
            full.angle_increment,
            full.count() - 1,
            full.range_min,
            full.range_max,
            full.offset,
        )
        .unwrap();
        let half = LaserGeometry::new(
            -std::f64::consts::FRAC_PI_2,
            std::f64::consts::PI / 180.0,
            181,
            0.1,
            8.0,
            Pose2::new(0.1, 0.0, 0.0),
        )
        .unwrap();
        let (truth, odom) = drive(steps);
        let config = SlamConfig {
            method: Method::Fusion,
            particles: 12,
            seed: 42,
            linear_update: 0.3,
            angular_update: 0.3,
            ..SlamConfig::default()
        };
        let mut f = SlamFilter::new(config, full.clone(), Some(truth[0])).unwrap();
        for (i, (t, o)) in truth.iter().zip(&odom).enumerate() {
            let laser = match (i % 3, i % 5) {
                (_, 0) => &half,
                (0, _) => &short,
                _ => &full,
            };
            let stamp = i as f64 * 0.2;
            f.step_with_laser(laser, &room.scan(laser, t), *o, stamp)
                .unwrap();
            assert_eq!(f.laser().count(), laser.count());
        }
        let traj = f.trajectory();
        let mean: f64 = traj
            .iter()
            .zip(&truth)
            .map(|((_, p), t)| p.distance(t))
            .sum::<f64>()
            / steps as f64;
        assert!(mean < 0.08, "mean error {mean} m");
        // The last step (99) used `short`; a refused step with another geometry keeps it.
        assert_eq!(f.laser().count(), short.count());
        let p = truth[steps - 1];
        assert!(f
            .step_with_laser(&half, &room.scan(&full, &p), p, 1e3)
            .is_err());
        assert_eq!(f.laser().count(), short.count());
        assert_eq!(f.step_count(), steps);
    }

    #[test]
    fn resampling_shares_map_tiles() {
        let room = Room::new();
        let laser = laser360();
        let config = SlamConfig {
            method: Method::Rbpf,
            particles: 10,
            linear_update: 0.1,
            ..SlamConfig::default()
        };
        let mut f = SlamFilter::new(config, laser.clone(), None).unwrap();
        let (truth, odom) = drive(10);
        for (i, (t, o)) in truth.iter().zip(&odom).enumerate() {
            f.step(&room.scan(&laser, t), *o, i as f64).unwrap();
        }
        let per_particle = f.particles()[0].grid.tile_count() * OccupancyGrid::TILE_BYTES;
        // rbpf resamples every scan: ten particles must hold far less than ten separate maps.
        assert!(f.map_memory_bytes() < 10 * per_particle);
    }
}
