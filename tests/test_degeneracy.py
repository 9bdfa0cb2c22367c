"""degenerate_ratio: in a corridor the odometry, not the matcher, says how far along it the
robot is (the simulator's ground truth is the reference)."""

from __future__ import annotations

import math

from fusion_slam import FusionSlam, Simulator, SlamConfig

# The filter's motion noise nearly off: each particle's sample is the (perfect) odometry, so
# the matcher is the only source of error.
_TINY_MOTION = dict(
    alpha1=1e-4,
    alpha2=1e-5,
    alpha3=1e-5,
    alpha4=1e-4,
    motion_min_std_xy=1e-4,
    motion_min_std_theta=1e-4,
)


def _final_error(ratio: float) -> float:
    sim = Simulator("long_corridor", seed=0, odom_noise=0.0)
    frames = list(sim.run("explore", duration=80.0))
    config = SlamConfig(
        method="gmapping",
        particles=3,
        loop_closure=False,
        degenerate_ratio=ratio,
        **_TINY_MOTION,
    )
    slam = FusionSlam(config, sim.laser, initial_pose=frames[0].truth)
    for f in frames:
        slam.step(f.ranges, f.odom, f.stamp)
    truth = frames[-1].truth
    return math.hypot(slam.pose.x - truth[0], slam.pose.y - truth[1])


def test_a_corridor_keeps_the_odometry_along_it() -> None:
    # Measured: 0.148 m with the paper's matcher, 0.053 m with the correction.
    plain, kept = _final_error(0.0), _final_error(1.0)
    assert plain > 0.1
    assert kept < 0.5 * plain
