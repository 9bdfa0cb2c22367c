//! Same seed, same frames; different seeds, different noise.

use std::sync::Arc;

use sim2d::{Frame, Route, SimConfig, Simulator, World};

fn frames(seed: u64, duration: f64) -> Vec<Frame> {
    let world = Arc::new(World::builtin("turtlebot3_house").unwrap());
    let config = SimConfig {
        seed,
        ..SimConfig::default()
    };
    let mut sim = Simulator::new(world, config).unwrap();
    sim.run(&Route::Explore, Some(duration)).unwrap()
}

#[test]
fn same_seed_same_frames() {
    let a = frames(11, 20.0);
    let b = frames(11, 20.0);
    assert_eq!(a.len(), 101);
    assert_eq!(a, b);
    // Also when the frames come in different batch sizes (and threads).
    let world = Arc::new(World::builtin("turtlebot3_house").unwrap());
    let config = SimConfig {
        seed: 11,
        ..SimConfig::default()
    };
    let mut sim = Simulator::new(world, config).unwrap();
    let mut run = sim.start_route(&Route::Explore, Some(20.0)).unwrap();
    let mut c = Vec::new();
    while !run.is_finished() {
        c.extend(sim.next_frames(&mut run, 7));
    }
    assert_eq!(a, c);
}

#[test]
fn batch_size_does_not_change_a_finished_route() {
    let world = Arc::new(World::builtin("turtlebot3_world").unwrap());
    let mut all = Vec::new();
    for batch in [1, 13, 10_000] {
        let mut sim = Simulator::new(world.clone(), SimConfig::default()).unwrap();
        let mut run = sim.start_route(&Route::Explore, None).unwrap();
        let mut frames = Vec::new();
        while !run.is_finished() {
            frames.extend(sim.next_frames(&mut run, batch));
        }
        assert!(run.route_done());
        all.push(frames);
    }
    assert_eq!(all[0], all[1]);
    assert_eq!(all[0], all[2]);
}

#[test]
fn different_seeds_different_noise() {
    let a = frames(1, 10.0);
    let b = frames(2, 10.0);
    assert_eq!(a.len(), b.len());
    let differing_scans = a
        .iter()
        .zip(&b)
        .filter(|(x, y)| x.ranges != y.ranges)
        .count();
    assert_eq!(differing_scans, a.len());
    assert_ne!(a.last().unwrap().state.odom, b.last().unwrap().state.odom);
    // The route is driven from the true pose, so the truth does not depend on the noise.
    assert_eq!(a.last().unwrap().state.truth, b.last().unwrap().state.truth);
}

#[test]
fn range_noise_has_the_configured_spread() {
    let world = Arc::new(World::builtin("turtlebot3_world").unwrap());
    let mut exact_cfg = SimConfig::default();
    exact_cfg.lidar.range_noise_std = 0.0;
    let exact = Simulator::new(world.clone(), exact_cfg).unwrap();
    let noisy = Simulator::new(world, SimConfig::default()).unwrap();
    let mut residuals = Vec::new();
    let mut state = sim2d::FrameState {
        index: 0,
        stamp: 0.0,
        odom: exact.truth(),
        truth: exact.truth(),
        command: (0.0, 0.0),
    };
    for index in 0..50 {
        state.index = index;
        let e = exact.scan(&state);
        let n = noisy.scan(&state);
        for (a, b) in e.iter().zip(&n) {
            if a.is_finite() && b.is_finite() && *a > 0.2 && *a < 3.3 {
                residuals.push(f64::from(b - a));
            }
        }
    }
    let n = residuals.len() as f64;
    let mean = residuals.iter().sum::<f64>() / n;
    let std = (residuals.iter().map(|r| (r - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt();
    assert!(mean.abs() < 5e-4, "mean {mean}");
    assert!((std - 0.01).abs() < 5e-4, "std {std}");
}

#[test]
fn scans_do_not_depend_on_the_thread_count() {
    let world = Arc::new(World::builtin("office_loop").unwrap());
    let mut sim = Simulator::new(world, SimConfig::default()).unwrap();
    let mut run = sim.start_route(&Route::Explore, Some(30.0)).unwrap();
    let states: Vec<_> = sim
        .next_frames(&mut run, 200)
        .into_iter()
        .map(|f| f.state)
        .collect();
    let render_on = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| sim.render(&states))
    };
    assert_eq!(render_on(1), render_on(2));
}
