//! What the benchmarks share: the lasers, the drive through the core's synthetic 20 m × 12 m
//! office, and the timing of processed scans on a filter that has mapped part of it.

#![allow(dead_code)] // each benchmark uses its part

use std::f64::consts::PI;

use criterion::measurement::WallTime;
use criterion::{BatchSize, BenchmarkGroup};
use fusion_slam::synthetic::Room;
use fusion_slam::{LaserGeometry, Pose2, SlamConfig, SlamFilter};

/// A 180-beam laser over 180° (like the intel and aces logs), 30 m.
pub fn laser180() -> LaserGeometry {
    LaserGeometry::new(-PI / 2.0, PI / 180.0, 180, 0.0, 30.0, Pose2::IDENTITY).unwrap()
}

/// A 360-beam laser over 360° (the simulator's 30 m preset class).
pub fn laser360() -> LaserGeometry {
    LaserGeometry::new(-PI, PI / 180.0, 360, 0.0, 30.0, Pose2::IDENTITY).unwrap()
}

/// The true pose of scan `i` of a drive along the office's middle corridor, 0.25 m apart.
pub fn truth(i: usize) -> Pose2 {
    let t = i as f64;
    Pose2::new(
        1.0 + 0.25 * t,
        6.0 + 0.3 * (t * 0.3).sin(),
        0.1 * (t * 0.2).sin(),
    )
}

/// The first `n` scans of the drive (180 beams) with their odometry, which has a 2 % scale
/// error.
pub fn drive(office: &Room, n: usize) -> Vec<(Vec<f64>, Pose2)> {
    let l = laser180();
    (0..n)
        .map(|i| {
            let t = truth(i);
            (office.scan(&l, &t), Pose2::new(t.x * 1.02, t.y, t.theta))
        })
        .collect()
}

/// Benchmarks `name`: each iteration takes a filter of `config` that has mapped the first 40
/// of `frames` (built fresh, not timed) and processes the rest.
pub fn time_steps(
    group: &mut BenchmarkGroup<'_, WallTime>,
    name: &str,
    config: &SlamConfig,
    frames: &[(Vec<f64>, Pose2)],
) {
    group.bench_function(name, |b| {
        b.iter_batched(
            || {
                let mut f = SlamFilter::new(config.clone(), laser180(), None).unwrap();
                for (i, (r, o)) in frames[..40].iter().enumerate() {
                    f.step(r, *o, i as f64).unwrap();
                }
                f
            },
            |mut f| {
                for (i, (r, o)) in frames[40..].iter().enumerate() {
                    f.step(r, *o, 40.0 + i as f64).unwrap();
                }
                f
            },
            BatchSize::PerIteration,
        )
    });
}
