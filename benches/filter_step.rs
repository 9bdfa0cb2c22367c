//! Time per processed scan of the three filters: 180 beams over 180° (like the intel and aces
//! logs), 30 particles, in a synthetic 20 m × 12 m office of walls and boxes.
//!
//! `cargo bench -p fusion_slam_benches --bench filter_step` (the office comes from the core's
//! `synthetic` feature); set `FUSION_SLAM_THREADS` to fix the thread count.

use std::f64::consts::PI;

use criterion::{criterion_group, criterion_main, BatchSize, Criterion};
use fusion_slam::synthetic::Room;
use fusion_slam::{LaserGeometry, Method, Pose2, SlamConfig, SlamFilter};

fn laser() -> LaserGeometry {
    LaserGeometry::new(-PI / 2.0, PI / 180.0, 180, 0.0, 30.0, Pose2::IDENTITY).unwrap()
}

/// Scans along a corridor drive, one per 0.25 m, with 2 % odometry scale error.
fn drive(office: &Room, n: usize) -> Vec<(Vec<f64>, Pose2)> {
    let l = laser();
    let mut out = Vec::new();
    for i in 0..n {
        let x = 1.0 + 0.25 * i as f64;
        let truth = Pose2::new(
            x,
            6.0 + 0.3 * (i as f64 * 0.3).sin(),
            0.1 * (i as f64 * 0.2).sin(),
        );
        let ranges = office.scan(&l, &truth);
        out.push((ranges, Pose2::new(truth.x * 1.02, truth.y, truth.theta)));
    }
    out
}

fn bench(c: &mut Criterion) {
    let office = Room::office();
    let frames = drive(&office, 60);
    let threads = std::env::var("FUSION_SLAM_THREADS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(0);
    let mut group = c.benchmark_group("processed_scan_180_beams_30_particles");
    group.sample_size(10);
    for (name, method) in [
        ("rbpf", Method::Rbpf),
        ("gmapping", Method::Gmapping),
        ("fusion", Method::Fusion),
    ] {
        let config = SlamConfig {
            method,
            particles: 30,
            threads,
            linear_update: 0.2,
            ..SlamConfig::default()
        };
        // Each iteration takes a filter that has mapped the first 40 scans (built fresh, not
        // timed) and processes the next 20.
        group.bench_function(name, |b| {
            b.iter_batched(
                || {
                    let mut f = SlamFilter::new(config.clone(), laser(), None).unwrap();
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
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
