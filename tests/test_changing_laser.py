"""Scans whose laser geometry changes from scan to scan (an RPLidar-style driver that sends
359 or 360 beams, or a fan that changes its increment): each scan is used with its own
geometry, in the API, on a CARMEN log and on a bag."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from _room import LASER, drive, room_segments, scan
from fusion_slam import FusionSlam, LaserSpec, SlamConfig

SHORT = LaserSpec(LASER.angle_min, LASER.angle_increment, 359, LASER.range_min, LASER.range_max)
# Same field of view over 300 beams: another increment, as a driver without angle compensation
# gives. Its last beam points just short of +180°.
WIDE = LaserSpec(-math.pi, 2 * math.pi / 300, 300, LASER.range_min, LASER.range_max)


def laser_of_step(i: int) -> LaserSpec:
    return (LASER, SHORT, WIDE)[i % 3]


def test_the_room_is_tracked_with_a_laser_that_changes_every_scan() -> None:
    segs = room_segments()
    truth, odom = drive()
    rng = np.random.default_rng(3)
    config = SlamConfig(particles=10, seed=0, linear_update=0.3, angular_update=0.3)
    slam = FusionSlam(config, LASER, initial_pose=tuple(truth[0]))
    for i, (t, o) in enumerate(zip(truth, odom, strict=True)):
        laser = laser_of_step(i)
        ranges = scan(segs, tuple(t), laser=laser, rng=rng, sigma=0.01)
        slam.step(ranges, tuple(o), stamp=0.2 * i, laser=laser)
        assert slam.laser == laser
    traj = slam.trajectory()
    err = np.hypot(traj[:, 1] - truth[:, 0], traj[:, 2] - truth[:, 1])
    assert err.mean() < 0.1, err.mean()


def test_a_refused_step_keeps_the_laser_and_the_filter() -> None:
    segs = room_segments()
    slam = FusionSlam(SlamConfig(particles=3), LASER)
    pose = (1.0, 0.8, 0.0)
    slam.step(scan(segs, pose), pose, 0.0)
    before = slam.trajectory()
    with pytest.raises(ValueError, match="ranges has 360 values but the laser has 359 beams"):
        slam.step(scan(segs, pose), pose, 1.0, laser=SHORT)
    with pytest.raises(TypeError, match="laser must be a LaserSpec"):
        slam.step(scan(segs, pose), pose, 1.0, laser=(0.0, 1.0))  # type: ignore[arg-type]
    assert slam.laser == LASER and slam.steps == 1
    np.testing.assert_array_equal(slam.trajectory(), before)
    # The same geometry given explicitly is an ordinary step.
    slam.step(scan(segs, pose), pose, 1.0, laser=LASER)
    assert slam.steps == 2


def _flaser_log(path: Path, counts: list[int]) -> None:
    """A still robot in the room; FLASER lines of a 180° fan with the given beam counts
    (CARMEN spreads a FLASER fan over 180° whatever the count)."""
    segs = room_segments()
    pose = (4.0, 2.5, 0.3)
    lines = []
    for i, n in enumerate(counts):
        laser = LaserSpec(-math.pi / 2, math.pi / (n - 1), n, 0.0, 50.0)
        ranges = scan(segs, pose, laser=laser)
        stamp = 100.0 + 0.2 * i
        values = " ".join(f"{r:.3f}" for r in ranges)
        p = f"{pose[0]} {pose[1]} {pose[2]}"
        lines.append(f"FLASER {n} {values} {p} {p} {stamp:.3f} host {stamp:.3f}")
    path.write_text("\n".join(lines) + "\n")


def test_a_carmen_log_whose_beam_count_changes_runs_with_a_warning(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    from fusion_slam.cli import main

    log = tmp_path / "mixed.clf"
    _flaser_log(log, [181, 180, 181, 361, 181, 180] * 3)
    out = tmp_path / "out"
    assert (
        main(
            [
                "run",
                str(log),
                "--particles",
                "2",
                "--scan-latency",
                "0",
                "--no-figure",
                "--out",
                str(out),
            ]
        )
        == 0
    )
    err = capsys.readouterr().err
    assert "the laser geometry changes at 17 of 18 scans (180–361 beams)" in err
    assert "corrected.clf is not written: the laser geometry changes at 17 scans" in err
    # One FLASER geometry per corrected.clf: not written for a log that changes.
    assert (out / "trajectory.tum").is_file() and not (out / "corrected.clf").exists()
    # The robot stood still at its first pose: every scan must agree with that.
    traj = np.loadtxt(out / "trajectory.tum")
    assert np.abs(traj[:, 1:3] - traj[0, 1:3]).max() < 0.02
