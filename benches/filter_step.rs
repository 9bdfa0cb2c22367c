//! Time per processed scan: the three filters at 30 particles, and `fusion` at 30 and 100
//! particles on one thread; 180 beams over 180° (like the intel and aces logs), in the core's
//! synthetic 20 m × 12 m office of walls and boxes. Each figure is per 20 processed scans.
//!
//! `cargo bench -p fusion_slam_benches --bench filter_step` (the office comes from the core's
//! `synthetic` feature); set `FUSION_SLAM_THREADS` to fix the thread count of the first group.

use criterion::{criterion_group, criterion_main, Criterion};
use fusion_slam::synthetic::Room;
use fusion_slam::{Method, SlamConfig};

#[path = "drive.rs"]
mod drive;
use drive::{drive, time_steps};

fn config(method: Method, particles: usize, threads: usize) -> SlamConfig {
    SlamConfig {
        method,
        particles,
        threads,
        linear_update: 0.2,
        ..SlamConfig::default()
    }
}

fn methods(c: &mut Criterion) {
    let frames = drive(&Room::office(), 60);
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
        time_steps(&mut group, name, &config(method, 30, threads), &frames);
    }
    group.finish();
}

fn particles(c: &mut Criterion) {
    let frames = drive(&Room::office(), 60);
    let mut group = c.benchmark_group("processed_scan_180_beams_fusion");
    group.sample_size(10);
    for n in [30, 100] {
        let name = format!("{n}_particles_1_thread");
        time_steps(&mut group, &name, &config(Method::Fusion, n, 1), &frames);
    }
    group.finish();
}

criterion_group!(benches, methods, particles);
criterion_main!(benches);
