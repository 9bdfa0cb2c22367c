//! The robot never ends inside an obstacle, even when driven straight into walls.

use std::sync::Arc;

use crate::common::random_free_pose;
use sim2d::{Pcg32, SimConfig, Simulator, World};

#[test]
fn driving_into_walls_never_penetrates() {
    for name in World::builtin_names() {
        let world = Arc::new(World::builtin(name).unwrap());
        let config = SimConfig::default();
        let radius = config.robot.body_radius;
        let mut sim = Simulator::new(world.clone(), config).unwrap();
        let mut rng = Pcg32::new(3, 3);
        for trial in 0..12 {
            let start = random_free_pose(&world, &mut rng, radius + 0.01);
            sim.reset(Some(start)).unwrap();
            // Full speed ahead with a slight curve, for 40 s: every trial hits something in
            // these worlds or drives a long way.
            let turn = if trial % 2 == 0 { 0.0 } else { 0.05 };
            let mut min_clearance = f64::INFINITY;
            let w = world.clone();
            sim.advance(
                |pose, _| {
                    min_clearance = min_clearance.min(w.distance_to_surface([pose.x, pose.y]));
                    assert!(
                        !w.is_inside_solid([pose.x, pose.y]),
                        "{name}: inside at {pose:?}"
                    );
                    Some((10.0, turn))
                },
                200,
                f64::INFINITY,
            );
            let end = sim.truth();
            min_clearance = min_clearance.min(world.distance_to_surface([end.x, end.y]));
            assert!(
                min_clearance >= radius - 1e-4,
                "{name} trial {trial}: clearance {min_clearance} m < body radius"
            );
        }
    }
}

#[test]
fn a_blocked_robot_stops_at_the_wall_and_can_still_turn() {
    let world = Arc::new(World::builtin("long_corridor").unwrap());
    let mut sim = Simulator::new(world.clone(), SimConfig::default()).unwrap();
    // Facing the corridor's north wall (inner face at y = 0.925).
    sim.reset(Some(sim2d::Pose2::new(
        20.0,
        0.0,
        std::f64::consts::FRAC_PI_2,
    )))
    .unwrap();
    sim.advance(|_, _| Some((0.22, 0.0)), 50, f64::INFINITY);
    let p = sim.truth();
    let gap = 0.925 - p.y - 0.105;
    assert!((0.0..0.005).contains(&gap), "gap to the wall {gap} m");
    // Noise-free odometry would follow; with noise the odometry keeps its own estimate, but
    // the blocked wheels do not spin: the x drift stays tiny.
    assert!((p.x - 20.0).abs() < 1e-6);
    sim.advance(|_, _| Some((0.0, 1.0)), 10, f64::INFINITY);
    assert!((sim.truth().theta - std::f64::consts::FRAC_PI_2).abs() > 1.0);
}
