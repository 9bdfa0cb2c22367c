//! Noise-free ranges equal an independent analytic ray–segment / ray–circle intersection.

use crate::common::{random_free_pose, AnalyticWorld};
use sim2d::{worlds, LidarSpec, Pcg32, World};

fn check_world(name: &str, lidar: &LidarSpec, poses: usize) {
    let world = World::builtin(name).unwrap();
    let analytic = AnalyticWorld::from_json(worlds::builtin_json(name).unwrap());
    let mut rng = Pcg32::new(42, 7);
    let mut lidar = lidar.clone();
    lidar.range_noise_std = 0.0;
    let (mut compared, mut hits, mut delicate_skipped) = (0usize, 0usize, 0usize);
    let mut worst = 0.0f64;
    for _ in 0..poses {
        let pose = random_free_pose(&world, &mut rng, 0.11);
        let ranges = lidar.scan(&world, &pose, &mut rng);
        for (k, &r) in ranges.iter().enumerate() {
            let a = pose.theta + lidar.angle_min + k as f64 * lidar.angle_increment;
            let (t, delicate) = analytic.cast([pose.x, pose.y], [a.cos(), a.sin()]);
            let expected = if t >= lidar.range_min && t < lidar.range_max {
                t
            } else {
                f64::INFINITY
            };
            let near_limit =
                (t - lidar.range_max).abs() < 1e-3 || (t - lidar.range_min).abs() < 1e-3;
            if delicate || near_limit {
                delicate_skipped += 1;
                continue;
            }
            compared += 1;
            if expected.is_finite() {
                hits += 1;
                let err = (f64::from(r) - expected).abs();
                worst = worst.max(err);
                assert!(
                    err < 1e-3,
                    "{name}: beam {k} at {pose:?}: simulated {r} m, analytic {expected} m"
                );
            } else {
                assert!(
                    r.is_infinite(),
                    "{name}: beam {k} at {pose:?}: simulated {r} m, analytic no return"
                );
            }
        }
    }
    assert!(
        hits > compared / 10,
        "{name}: too few hits ({hits} of {compared})"
    );
    assert!(
        delicate_skipped * 1000 < compared,
        "{name}: skipped {delicate_skipped}"
    );
    assert!(worst < 1e-3, "{name}: worst error {worst} m");
}

#[test]
fn lds01_ranges_match_analytic_intersections_in_every_world() {
    for name in World::builtin_names() {
        check_world(name, &LidarSpec::lds01(), 40);
    }
}

#[test]
fn utm30lx_ranges_match_analytic_intersections_in_every_world() {
    for name in World::builtin_names() {
        check_world(name, &LidarSpec::utm30lx(), 10);
    }
}

#[test]
fn laser_offset_moves_the_origin() {
    let world = World::builtin("long_corridor").unwrap();
    let mut lidar = LidarSpec::lds01();
    lidar.range_noise_std = 0.0;
    let pose = sim2d::Pose2::new(20.0, 0.0, 0.0);
    let mut rng = Pcg32::new(0, 0);
    let centred = lidar.scan(&world, &pose, &mut rng);
    lidar.offset = sim2d::Pose2::new(0.0, 0.3, 0.0);
    let shifted = lidar.scan(&world, &pose, &mut rng);
    // Beam 90 points at +y (towards the wall at y = 1 - 0.075): 0.3 m shorter with the offset.
    assert!((centred[90] - shifted[90] - 0.3).abs() < 1e-4);
    assert!((centred[270] - shifted[270] + 0.3).abs() < 1e-4);
}
