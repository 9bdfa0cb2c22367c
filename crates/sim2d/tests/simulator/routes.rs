//! Every built-in world's exploration route completes, stays clear of walls and closes a loop.

use std::sync::Arc;

use sim2d::{OdometryNoise, Pose2, SimConfig, Simulator, WaypointFollower, World};

#[test]
fn every_exploration_route_completes() {
    for name in World::builtin_names() {
        let world = Arc::new(World::builtin(name).unwrap());
        let config = SimConfig {
            odometry: OdometryNoise::NONE,
            ..SimConfig::default()
        };
        let follower_config = config.follower;
        let radius = config.robot.body_radius;
        let mut sim = Simulator::new(world.clone(), config).unwrap();
        let waypoints = world
            .route()
            .expect("built-in worlds have a route")
            .to_vec();
        let length: f64 = std::iter::once([world.spawn().x, world.spawn().y])
            .chain(waypoints.iter().copied())
            .collect::<Vec<_>>()
            .windows(2)
            .map(|w| (w[1][0] - w[0][0]).hypot(w[1][1] - w[0][1]))
            .sum();
        let mut follower = WaypointFollower::new(waypoints, follower_config).unwrap();
        let mut min_clearance = f64::INFINITY;
        let mut trajectory: Vec<(f64, Pose2)> = Vec::new();
        let (states, ended) = sim.advance(
            |pose, dt| {
                min_clearance = min_clearance.min(world.distance_to_surface([pose.x, pose.y]));
                follower.command(pose, dt)
            },
            usize::MAX,
            3600.0,
        );
        trajectory.extend(states.iter().map(|s| (s.stamp, s.truth)));
        let time = sim.time();
        assert!(ended && follower.is_done(), "{name}: route not finished");
        assert!(
            follower.skipped().is_empty(),
            "{name}: skipped waypoints {:?}",
            follower.skipped()
        );
        // Cruise 0.2 m/s plus turning: allow twice the straight-line time plus 2 minutes.
        assert!(
            time < 2.0 * length / 0.2 + 120.0,
            "{name}: {time} s for {length} m"
        );
        assert!(
            min_clearance > radius + 0.05,
            "{name}: came within {min_clearance} m of a wall"
        );
        // A loop: some pose revisits (within 0.5 m) a place passed more than 60 s earlier.
        let closes_loop = trajectory.iter().any(|(t1, p1)| {
            trajectory
                .iter()
                .any(|(t0, p0)| t1 - t0 > 60.0 && p0.distance(p1) < 0.5)
        });
        assert!(closes_loop, "{name}: no loop closed");
        eprintln!("{name}: {length:.1} m in {time:.0} s simulated, clearance {min_clearance:.3} m");
    }
}

#[test]
fn unreachable_waypoints_are_skipped() {
    let world = Arc::new(World::builtin("long_corridor").unwrap());
    let mut sim = Simulator::new(world, SimConfig::default()).unwrap();
    // (20, 5) is outside the corridor, behind its north wall.
    let route = sim2d::Route::Waypoints(vec![[18.0, 0.0], [20.0, 5.0], [22.0, 0.0]]);
    let mut run = sim.start_route(&route, None).unwrap();
    let mut frames = Vec::new();
    while !run.is_finished() {
        frames.extend(sim.next_frames(&mut run, 1000));
    }
    assert!(run.route_done());
    assert_eq!(run.follower().skipped(), &[1]);
    let last = frames.last().unwrap().state.truth;
    assert!(last.distance(&Pose2::new(22.0, 0.0, 0.0)) < 0.06);
}
