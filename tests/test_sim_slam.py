"""SLAM on the simulator against its ground truth."""

from __future__ import annotations

import copy

import numpy as np
import pytest

from fusion_slam import FusionSlam, Simulator, SlamConfig
from fusion_slam.eval import absolute_trajectory_error, map_accuracy


@pytest.fixture(scope="module")
def world_run():
    sim = Simulator("turtlebot3_world", seed=0)
    frames = list(sim.run("explore"))
    return sim, frames


@pytest.mark.parametrize("method", ["gmapping", "fusion"])
def test_slam_on_turtlebot3_world_beats_odometry(world_run, method):
    sim, frames = world_run
    slam = FusionSlam(
        SlamConfig(method=method, particles=30, seed=1, linear_update=0.25, angular_update=0.25),
        sim.laser,
        initial_pose=frames[0].truth,
    )
    for f in frames:
        slam.step(f.ranges, f.odom, f.stamp)
    truth = np.array([f.truth for f in frames])
    stamps = np.array([f.stamp for f in frames])
    traj = slam.trajectory()
    slam_ate = absolute_trajectory_error(
        traj[:, 1:], truth, estimate_stamps=traj[:, 0], reference_stamps=stamps
    ).rmse
    # raw odometry started at the true pose
    odom = np.array([f.odom for f in frames])
    o0, t0 = odom[0], truth[0]
    c, s = np.cos(t0[2] - o0[2]), np.sin(t0[2] - o0[2])
    dx, dy = odom[:, 0] - o0[0], odom[:, 1] - o0[1]
    odo_xy = np.column_stack([t0[0] + c * dx - s * dy, t0[1] + s * dx + c * dy])
    odo_ate = float(np.sqrt(np.mean(np.sum((odo_xy - truth[:, :2]) ** 2, axis=1))))
    assert odo_ate > 0.1, "the simulated odometry must drift"
    assert slam_ate < 0.3 * odo_ate, f"{method}: ATE {slam_ate:.3f} m vs odometry {odo_ate:.3f} m"
    acc = map_accuracy(slam.map(), sim.true_grid(0.05), tolerance=0.1)
    assert acc.precision > 0.8, acc


@pytest.mark.parametrize("make_copy", [copy.copy, copy.deepcopy])
def test_a_copied_filter_is_independent_and_continues_identically(world_run, make_copy):
    _, frames = world_run
    frames = frames[:120]
    config = SlamConfig(method="fusion", particles=6, seed=3, threads=2, linear_update=0.2)
    slam = FusionSlam(config, world_run[0].laser, initial_pose=frames[0].truth)
    for f in frames[:60]:
        slam.step(f.ranges, f.odom, f.stamp)
    twin = make_copy(slam)
    before_map, before_traj = twin.map().data.copy(), twin.trajectory()
    for f in frames[60:]:
        slam.step(f.ranges, f.odom, f.stamp)
    # Stepping the original left the copy as it was (no shared core, no shared map tiles).
    assert twin.processed_scans < slam.processed_scans
    np.testing.assert_array_equal(twin.map().data, before_map)
    np.testing.assert_array_equal(twin.trajectory(), before_traj)
    # Given the same scans, the copy reaches the same state as the original.
    for f in frames[60:]:
        twin.step(f.ranges, f.odom, f.stamp)
    np.testing.assert_array_equal(twin.trajectory(), slam.trajectory())
    np.testing.assert_array_equal(twin.map().data, slam.map().data)
