//! Simulated LDS-01 scans per second: one scan on one thread, and batches of scans on all
//! threads (rayon), at poses along each world's exploration route.
//!
//! `cargo bench -p fusion_slam_benches --bench raycast`

use std::hint::black_box;
use std::sync::Arc;

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use sim2d::{FrameState, Route, SimConfig, Simulator, World};

/// Frame states along the first `frames` frames of the world's exploration route.
fn route_states(sim: &mut Simulator, frames: usize) -> Vec<FrameState> {
    let mut run = sim.start_route(&Route::Explore, None).unwrap();
    let mut states = Vec::new();
    while states.len() < frames && !run.is_finished() {
        states.extend(sim.next_frames(&mut run, 64).into_iter().map(|f| f.state));
    }
    states.truncate(frames);
    states
}

fn scans(c: &mut Criterion) {
    let mut group = c.benchmark_group("lds01");
    for name in ["turtlebot3_house", "office_loop"] {
        let world = Arc::new(World::builtin(name).unwrap());
        let mut sim = Simulator::new(world, SimConfig::default()).unwrap();
        let states = route_states(&mut sim, 2048);
        group.throughput(Throughput::Elements(1));
        group.bench_with_input(BenchmarkId::new("one_scan", name), &states, |b, states| {
            let mut i = 0;
            b.iter(|| {
                i = (i + 1) % states.len();
                black_box(sim.scan(&states[i]))
            })
        });
        // The same scan with one BVH traversal per beam (World::cast_ray), for comparison
        // with the angular sweep of World::cast_fan that scans use.
        let lidar = sim.lidar().clone();
        let directions = lidar.beam_fan().directions().to_vec();
        let world = sim.world().clone();
        group.bench_with_input(
            BenchmarkId::new("one_scan_ray_per_beam", name),
            &states,
            |b, states| {
                let mut i = 0;
                b.iter(|| {
                    i = (i + 1) % states.len();
                    let pose = states[i].truth;
                    let (s, c) = pose.theta.sin_cos();
                    let ranges: Vec<f64> = directions
                        .iter()
                        .map(|d| {
                            let dir = [c * d[0] - s * d[1], s * d[0] + c * d[1]];
                            world
                                .cast_ray([pose.x, pose.y], dir, lidar.range_max)
                                .unwrap_or(f64::INFINITY)
                        })
                        .collect();
                    black_box(ranges)
                })
            },
        );
        group.throughput(Throughput::Elements(states.len() as u64));
        group.bench_with_input(
            BenchmarkId::new("batch_parallel", name),
            &states,
            |b, states| b.iter(|| black_box(sim.render(states))),
        );
    }
    group.finish();
}

criterion_group!(benches, scans);
criterion_main!(benches);
