//! Time per processed scan of the three filters: 180 beams over 180° (like the intel and aces
//! logs), 30 particles, in a synthetic 20 m × 12 m office of walls and boxes.
//!
//! `cargo bench --bench filter_step`; set `FUSION_SLAM_THREADS` to fix the thread count.

use std::f64::consts::PI;

use criterion::{criterion_group, criterion_main, BatchSize, Criterion};
use fusion_slam::{LaserGeometry, Method, Pose2, SlamConfig, SlamFilter};

struct Office {
    segments: Vec<[f64; 4]>,
}

impl Office {
    fn new() -> Self {
        let mut segments = Vec::new();
        let mut rect = |x0: f64, y0: f64, x1: f64, y1: f64| {
            let p = [(x0, y0), (x1, y0), (x1, y1), (x0, y1)];
            for i in 0..4 {
                let (a, b) = (p[i], p[(i + 1) % 4]);
                segments.push([a.0, a.1, b.0, b.1]);
            }
        };
        rect(0.013, 0.021, 20.013, 12.021);
        for i in 0..6 {
            let x = 2.0 + 3.0 * i as f64;
            rect(x, 3.0, x + 0.7, 3.5);
            rect(x + 1.0, 8.0, x + 1.4, 9.1);
        }
        Self { segments }
    }

    fn cast(&self, ox: f64, oy: f64, dx: f64, dy: f64) -> f64 {
        let mut best = f64::INFINITY;
        for s in &self.segments {
            let (ex, ey) = (s[2] - s[0], s[3] - s[1]);
            let den = dx * ey - dy * ex;
            if den.abs() < 1e-12 {
                continue;
            }
            let (wx, wy) = (s[0] - ox, s[1] - oy);
            let t = (wx * ey - wy * ex) / den;
            let u = (wx * dy - wy * dx) / den;
            if t > 0.0 && (0.0..=1.0).contains(&u) && t < best {
                best = t;
            }
        }
        best
    }
}

fn laser() -> LaserGeometry {
    LaserGeometry::new(-PI / 2.0, PI / 180.0, 180, 0.0, 30.0, Pose2::IDENTITY).unwrap()
}

/// Scans along a corridor drive, one per 0.25 m, with 2 % odometry scale error.
fn drive(office: &Office, n: usize) -> Vec<(Vec<f64>, Pose2)> {
    let l = laser();
    let mut out = Vec::new();
    for i in 0..n {
        let x = 1.0 + 0.25 * i as f64;
        let truth = Pose2::new(
            x,
            6.0 + 0.3 * (i as f64 * 0.3).sin(),
            0.1 * (i as f64 * 0.2).sin(),
        );
        let ranges = (0..l.count())
            .map(|k| {
                let a = truth.theta + l.angle_min + k as f64 * l.angle_increment;
                office.cast(truth.x, truth.y, a.cos(), a.sin())
            })
            .collect();
        out.push((ranges, Pose2::new(truth.x * 1.02, truth.y, truth.theta)));
    }
    out
}

fn bench(c: &mut Criterion) {
    let office = Office::new();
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
        // A filter that has mapped the first 40 scans; each iteration processes the next 20.
        let mut warm = SlamFilter::new(config.clone(), laser(), None).unwrap();
        for (i, (r, o)) in frames[..40].iter().enumerate() {
            warm.step(r, *o, i as f64).unwrap();
        }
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
        drop(warm);
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
