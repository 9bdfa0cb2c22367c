"""End to end: the three filters map a synthetic room driven with drifting odometry."""

from __future__ import annotations

import math

import numpy as np
import pytest

from _room import LASER, drive, room_segments, scan
from fusion_slam import FusionSlam, SlamConfig


def _run(method: str, seed: int = 0, threads: int = 0):
    segs = room_segments()
    truth, odom = drive()
    rng = np.random.default_rng(7)
    config = SlamConfig(
        method=method,
        particles=15,
        seed=seed,
        threads=threads,
        linear_update=0.3,
        angular_update=0.3,
    )
    slam = FusionSlam(config, LASER, initial_pose=tuple(truth[0]))
    for i, (t, o) in enumerate(zip(truth, odom, strict=True)):
        slam.step(scan(segs, tuple(t), rng=rng, sigma=0.01), tuple(o), stamp=0.2 * i)
    return slam, truth, odom


def _position_errors(traj: np.ndarray, truth: np.ndarray) -> np.ndarray:
    return np.hypot(traj[:, 0] - truth[:, 0], traj[:, 1] - truth[:, 1])


def _odometry_in_map_frame(odom: np.ndarray, start: np.ndarray) -> np.ndarray:
    # Odometry re-expressed from the true start pose.
    c0, s0 = math.cos(odom[0, 2]), math.sin(odom[0, 2])
    dx, dy = odom[:, 0] - odom[0, 0], odom[:, 1] - odom[0, 1]
    lx, ly = c0 * dx + s0 * dy, -s0 * dx + c0 * dy
    c, s = math.cos(start[2]), math.sin(start[2])
    return np.column_stack([start[0] + c * lx - s * ly, start[1] + s * lx + c * ly])


@pytest.fixture(scope="module")
def runs():
    return {m: _run(m) for m in ("rbpf", "gmapping", "fusion")}


@pytest.mark.parametrize("method,tolerance", [("rbpf", 0.30), ("gmapping", 0.10), ("fusion", 0.10)])
def test_final_pose_error(runs, method, tolerance):
    slam, truth, _ = runs[method]
    traj = slam.trajectory()
    assert traj.shape == (len(truth), 4)
    final = np.hypot(*(traj[-1, 1:3] - truth[-1, :2]))
    heading = abs(math.remainder(traj[-1, 3] - truth[-1, 2], math.tau))
    assert final < tolerance, f"{method}: final position error {final:.3f} m"
    assert heading < math.radians(5), (
        f"{method}: final heading error {math.degrees(heading):.2f} deg"
    )


def test_fusion_beats_raw_odometry(runs):
    slam, truth, odom = runs["fusion"]
    traj = slam.trajectory()
    slam_err = np.sqrt(np.mean(_position_errors(traj[:, 1:3], truth) ** 2))
    odo = _odometry_in_map_frame(odom, truth[0])
    odo_err = np.sqrt(np.mean(_position_errors(odo, truth) ** 2))
    assert odo_err > 0.3, "the drive must drift for the comparison to mean anything"
    assert slam_err < 0.5 * odo_err, f"fusion RMSE {slam_err:.3f} m vs odometry {odo_err:.3f} m"


def test_map_walls_where_the_room_is(runs):
    slam, _, _ = runs["fusion"]
    grid = slam.map()
    occ = grid.data == 100
    assert occ.sum() > 200
    xs, ys = grid.cell_centers()
    px, py = xs[occ], ys[occ]
    # distance of each occupied cell centre to the nearest true segment
    segs = room_segments()
    ax, ay, bx, by = (segs[:, i][None, :] for i in range(4))
    ex, ey = bx - ax, by - ay
    t = np.clip(((px[:, None] - ax) * ex + (py[:, None] - ay) * ey) / (ex * ex + ey * ey), 0, 1)
    d = np.hypot(ax + t * ex - px[:, None], ay + t * ey - py[:, None]).min(axis=1)
    assert np.median(d) < grid.resolution
    assert np.mean(d < 2 * grid.resolution) > 0.9


def test_trajectory_covers_every_step_and_interpolates_unprocessed_ones(runs):
    slam, truth, odom = runs["gmapping"]
    interp = slam.trajectory(between="interpolated")
    forward = slam.trajectory(between="forward")
    assert slam.steps == len(truth)
    assert 0 < slam.processed_scans < slam.steps
    np.testing.assert_allclose(interp[:, 0], 0.2 * np.arange(len(truth)))
    # The last step's pose is what step() returned, in both versions.
    assert tuple(interp[-1, 1:]) == pytest.approx(tuple(slam.pose))
    assert tuple(forward[-1, 1:]) == pytest.approx(tuple(slam.pose))
    # Processed steps agree; the steps between them differ, and the interpolated ones are
    # closer to the true poses than odometry from the last processed pose.
    same = np.all(np.abs(interp[:, 1:] - forward[:, 1:]) < 1e-12, axis=1)
    assert slam.processed_scans <= same.sum() < slam.steps
    err_interp = _position_errors(interp[~same, 1:], truth[~same])
    err_forward = _position_errors(forward[~same, 1:], truth[~same])
    assert err_interp.mean() < err_forward.mean()


def test_smoothed_trajectory_is_closer_to_the_truth(runs):
    slam, truth, _ = runs["fusion"]
    smoothed = slam.trajectory()
    np.testing.assert_array_equal(smoothed, slam.trajectory(between="smoothed"))
    interp = slam.trajectory(between="interpolated")
    assert smoothed.shape == interp.shape
    np.testing.assert_array_equal(smoothed[:, 0], interp[:, 0])
    # Every step moves a little (the processed ones too), none by much.
    moved = _position_errors(smoothed[:, 1:], interp[:, 1:])
    assert moved.max() < 0.05
    assert np.mean(moved > 1e-6) > 0.5
    err_smoothed = _position_errors(smoothed[:, 1:], truth)
    err_interp = _position_errors(interp[:, 1:], truth)
    assert err_smoothed.mean() < err_interp.mean()


def test_unknown_trajectory_mode_is_refused(runs):
    slam, _, _ = runs["fusion"]
    with pytest.raises(ValueError, match="between must be one of"):
        slam.trajectory(between="spline")  # type: ignore[arg-type]


def test_diagnostics_and_particles(runs):
    for method, (slam, _, _) in runs.items():
        d = slam.diagnostics()
        assert 1.0 <= d.n_eff <= slam.config.particles + 1e-9
        assert d.step_time_s >= 0.0
        p = slam.particles()
        assert p.poses.shape == (15, 3)
        assert p.weights.sum() == pytest.approx(1.0)
        if method == "rbpf":
            assert d.match_score >= 0.0
        assert slam.map_memory_bytes() > 0
        # The spread, computed here from the particles themselves.
        w = p.weights
        xy = p.poses[:, :2] - w @ p.poses[:, :2]
        widest = np.sqrt(np.linalg.eigvalsh((w[:, None] * xy).T @ xy)[-1])
        assert d.position_spread_m == pytest.approx(widest, rel=1e-9, abs=1e-12)
        dt = np.angle(np.exp(1j * (p.poses[:, 2] - p.poses[0, 2])))
        assert d.heading_spread_rad == pytest.approx(
            np.sqrt(w @ (dt - w @ dt) ** 2), rel=1e-9, abs=1e-12
        )
        # After the last, processed, steps the particles differ: rbpf's by the motion noise.
        assert d.position_spread_m > 0.0


def test_same_seed_same_result_on_one_and_two_threads():
    a, _, _ = _run("fusion", seed=3, threads=1)
    b, _, _ = _run("fusion", seed=3, threads=2)
    np.testing.assert_array_equal(a.trajectory(), b.trajectory())
    np.testing.assert_array_equal(a.map().data, b.map().data)
    c, _, _ = _run("fusion", seed=4, threads=2)
    assert not np.array_equal(a.trajectory(), c.trajectory())


def test_pose_before_and_after_steps():
    segs = room_segments()
    truth, odom = drive()
    slam = FusionSlam(SlamConfig(particles=5), LASER, initial_pose=(1.0, 2.0, 0.5))
    assert tuple(slam.pose) == (1.0, 2.0, 0.5)
    assert tuple(FusionSlam(SlamConfig(particles=5), LASER).pose) == (0.0, 0.0, 0.0)
    for i in range(5):
        returned = slam.step(scan(segs, tuple(truth[i])), tuple(odom[i]), stamp=0.2 * i)
        assert tuple(slam.pose) == tuple(returned)
