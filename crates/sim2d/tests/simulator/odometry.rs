//! Odometry drift follows the configured noise model, and is zero with noise off.

use std::sync::Arc;

use crate::common::open_field;
use sim2d::{OdometryNoise, Route, SimConfig, Simulator, World};

fn heading_errors(noise: OdometryNoise, distance: f64, seeds: u64) -> Vec<f64> {
    let world = Arc::new(open_field());
    let speed = 0.2;
    (0..seeds)
        .map(|seed| {
            let config = SimConfig {
                odometry: noise,
                seed,
                ..SimConfig::default()
            };
            let mut sim = Simulator::new(world.clone(), config).unwrap();
            sim.advance(|_, _| Some((speed, 0.0)), usize::MAX, distance / speed);
            let (odom, truth) = (sim.odom(), sim.truth());
            assert!((truth.x - distance).abs() < 1e-6, "truth {truth:?}");
            sim2d::wrap_angle(odom.theta - truth.theta)
        })
        .collect()
}

fn variance(v: &[f64]) -> f64 {
    let mean = v.iter().sum::<f64>() / v.len() as f64;
    v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (v.len() - 1) as f64
}

#[test]
fn heading_variance_grows_with_distance_as_the_model_predicts() {
    let noise = OdometryNoise {
        slip_std: 0.004,
        ..OdometryNoise::NONE
    };
    let b = SimConfig::default().robot.wheel_separation;
    let seeds = 400;
    let mut measured = Vec::new();
    for distance in [1.0, 4.0] {
        let errors = heading_errors(noise, distance, seeds);
        let predicted = 2.0 * noise.slip_std.powi(2) * distance / (b * b);
        let var = variance(&errors);
        let ratio = var / predicted;
        // The sample variance of 400 normal draws has a relative std of 7 %.
        assert!(
            (0.75..1.25).contains(&ratio),
            "D = {distance} m: variance {var}, model {predicted}"
        );
        measured.push(var);
    }
    let growth = measured[1] / measured[0];
    assert!(
        (2.8..5.5).contains(&growth),
        "variance grew {growth}x for 4x the distance"
    );
}

#[test]
fn systematic_radius_error_curves_the_odometry() {
    let noise = OdometryNoise {
        left_radius_error: 0.001,
        right_radius_error: -0.001,
        ..OdometryNoise::NONE
    };
    let b = SimConfig::default().robot.wheel_separation;
    let distance = 5.0;
    let errors = heading_errors(noise, distance, 2);
    // Right wheel reads 0.1 % short, left 0.1 % long: Δθ = D (e_r − e_l) / b.
    let predicted = distance * (-0.001 - 0.001) / b;
    for e in errors {
        assert!(
            (e - predicted).abs() < 1e-6,
            "heading error {e}, model {predicted}"
        );
    }
}

#[test]
fn separation_error_scales_turns() {
    let noise = OdometryNoise {
        separation_error: 0.01,
        ..OdometryNoise::NONE
    };
    let world = Arc::new(open_field());
    let config = SimConfig {
        odometry: noise,
        ..SimConfig::default()
    };
    let mut sim = Simulator::new(world, config).unwrap();
    // Turn in place for 10 s at 1 rad/s.
    sim.advance(|_, _| Some((0.0, 1.0)), usize::MAX, 10.0);
    let turned_truth = 10.0;
    let expected_odom = turned_truth / 1.01;
    let err = sim2d::wrap_angle(sim.odom().theta - sim.truth().theta);
    let predicted = sim2d::wrap_angle(expected_odom - turned_truth);
    assert!((err - predicted).abs() < 1e-6, "{err} vs {predicted}");
}

#[test]
fn noise_off_odometry_equals_truth_on_every_route() {
    for name in World::builtin_names() {
        let world = Arc::new(World::builtin(name).unwrap());
        let config = SimConfig {
            odometry: OdometryNoise::NONE,
            ..SimConfig::default()
        };
        let mut sim = Simulator::new(world, config).unwrap();
        let mut run = sim.start_route(&Route::Explore, Some(120.0)).unwrap();
        let mut worst = 0.0f64;
        while !run.is_finished() {
            for f in sim.next_frames(&mut run, 64) {
                let (o, t) = (f.state.odom, f.state.truth);
                worst = worst
                    .max(o.distance(&t))
                    .max(sim2d::wrap_angle(o.theta - t.theta).abs());
            }
        }
        assert!(
            worst < 1e-9,
            "{name}: odometry differs from truth by {worst}"
        );
    }
}

#[test]
fn default_noise_drifts() {
    let errors = heading_errors(OdometryNoise::burger_default(), 4.0, 20);
    assert!(errors.iter().all(|e| e.abs() > 0.0));
    assert!(variance(&errors) > 0.0);
}
