//! The hot path's pieces one at a time (issue 18): one beam-endpoint evaluation of a 180-beam
//! and of a 360-beam scan, one scan match, the K-sample fused proposal of one particle, a
//! resampling with map sharing (and the map update that copies the shared tiles). Whole
//! processed scans at 30 and 100 particles are `filter_step`'s second group.
//!
//! `cargo bench -p fusion_slam_benches --bench hot_path`. The world is the core's synthetic
//! 20 m × 12 m office; the maps are built at the true poses of a drive through it, with the
//! filter's default settings (`SlamConfig::default()`).

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, BatchSize, Criterion};
use fusion_slam::likelihood::evaluate_robot_pose;
use fusion_slam::map_update::integrate_scan;
use fusion_slam::particle::Particle;
use fusion_slam::proposal::Proposal;
use fusion_slam::resampling::apply_resampling;
use fusion_slam::rng::Rng;
use fusion_slam::scan_matcher::match_scan;
use fusion_slam::synthetic::Room;
use fusion_slam::trajectory::ParticlePath;
use fusion_slam::{LaserGeometry, Method, OccupancyGrid, Pose2, PreparedScan, SlamConfig};

#[path = "drive.rs"]
mod drive;
use drive::{laser180, laser360, truth};

/// The office mapped from the first `n` poses of the drive with `laser`, and the scan of
/// pose `n` prepared as the filter prepares it.
fn mapped(office: &Room, laser: &LaserGeometry, n: usize) -> (OccupancyGrid, PreparedScan) {
    let config = SlamConfig::default();
    let prepare = |i: usize| {
        let ranges = office.scan(laser, &truth(i));
        // With the default max_range and max_usable_range (0), beams are used to range_max.
        PreparedScan::new(
            laser,
            &ranges,
            laser.range_max,
            config.beam_skip,
            config.clear_no_return,
        )
    };
    let mut grid = OccupancyGrid::new(config.resolution, config.occupancy_threshold());
    for i in 0..n {
        integrate_scan(&mut grid, &prepare(i), &truth(i));
    }
    (grid, prepare(n))
}

fn pieces(c: &mut Criterion) {
    let office = Room::office();
    let proposal = Proposal::of(&SlamConfig {
        method: Method::Fusion,
        ..SlamConfig::default()
    });
    let offset = Pose2::IDENTITY;
    // A pose 3 cm and 0.01 rad from the truth: where a particle's motion sample lands.
    let near = |p: Pose2| Pose2::new(p.x + 0.03, p.y - 0.02, p.theta + 0.01);
    let mut group = c.benchmark_group("hot_path");
    for (name, laser) in [("180_beams", laser180()), ("360_beams", laser360())] {
        let (grid, scan) = mapped(&office, &laser, 40);
        let at = near(truth(40));
        group.bench_function(format!("evaluate_{name}"), |b| {
            b.iter(|| evaluate_robot_pose(&proposal.model, &grid, &scan, &offset, black_box(&at)))
        });
        group.bench_function(format!("scan_match_{name}"), |b| {
            b.iter(|| {
                match_scan(
                    &proposal.model,
                    &grid,
                    &scan,
                    &offset,
                    black_box(at),
                    &proposal.matcher,
                )
            })
        });
        let particle = Particle {
            pose: near(truth(39)),
            log_weight: 0.0,
            path_log_weight: 0.0,
            grid: grid.clone(),
            path: ParticlePath::default(),
        };
        let u = truth(39).relative(&truth(40));
        group.bench_function(format!("fused_proposal_{name}"), |b| {
            let mut rng = Rng::from_keys(0, &[1]);
            b.iter(|| proposal.draw(&particle, &scan, &offset, &u, 30, &mut rng))
        });
    }
    // 30 particles sharing one map resample to 10 parents, then each writes the next scan:
    // the writes copy the tiles the parents shared.
    let laser = laser180();
    let (grid, scan) = mapped(&office, &laser, 40);
    let particles: Vec<Particle> = (0..30)
        .map(|_| Particle {
            pose: truth(40),
            log_weight: 0.0,
            path_log_weight: 0.0,
            grid: grid.clone(),
            path: ParticlePath::default(),
        })
        .collect();
    let parents: Vec<usize> = (0..30).map(|i| (i / 3) * 3).collect();
    group.bench_function("resample_and_write_30_particles", |b| {
        b.iter_batched(
            || particles.clone(),
            |mut ps| {
                apply_resampling(&mut ps, &parents);
                for p in &mut ps {
                    integrate_scan(&mut p.grid, &scan, &p.pose);
                }
                ps
            },
            BatchSize::PerIteration,
        )
    });
    group.finish();
}

criterion_group!(benches, pieces);
criterion_main!(benches);
