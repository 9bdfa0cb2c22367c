"""Monte Carlo localization on a frozen map (issue 19), against the simulator's ground truth:
global localization from an unknown start, recovery after a kidnap, and tracking accuracy
(each on one simulator seed here; docs/BENCHMARKS.md has them over 12 seeds)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from fusion_slam import (
    FusionSlam,
    Localizer,
    LocalizerConfig,
    OccupancyGrid,
    Simulator,
    SlamConfig,
    _core,
)
from fusion_slam.geometry import compose, relative


@pytest.fixture(scope="module")
def house():
    sim = Simulator("turtlebot3_house", seed=3)
    return sim, sim.true_grid(0.05), list(sim.run(duration=130))


def _error(pose, truth) -> tuple[float, float]:
    return (
        math.hypot(pose[0] - truth[0], pose[1] - truth[1]),
        abs(math.remainder(pose[2] - truth[2], math.tau)),
    )


def _found_after(loc: Localizer, frames, odom=None, stamps=None) -> float | None:
    """Seconds from the first frame until the estimate is within 0.1 m and 5 degrees."""
    for i, f in enumerate(frames):
        o = tuple(f.odom) if odom is None else odom[i]
        t = f.stamp if stamps is None else stamps[i]
        e, de = _error(loc.step(f.ranges, o, t), f.truth)
        if e < 0.1 and de < math.radians(5.0):
            return f.stamp - frames[0].stamp
    return None


def test_the_defaults_are_the_cores():
    from dataclasses import asdict

    assert asdict(LocalizerConfig()) == _core.LOCALIZER_DEFAULTS


def test_global_localization_finds_the_robot_within_30_s(house):
    sim, grid, frames = house
    loc = Localizer(grid, sim.laser, LocalizerConfig(seed=3))
    # Spread over the free space: max_particles poses, all in free cells.
    poses = loc.particles().poses
    assert poses.shape == (30_000, 3)
    rows = ((poses[:, 1] - grid.origin[1]) / grid.resolution).astype(int)
    cols = ((poses[:, 0] - grid.origin[0]) / grid.resolution).astype(int)
    assert (grid.data[rows, cols] == 0).all()
    found = _found_after(loc, [f for f in frames if f.stamp <= 30.0])
    assert found is not None and found <= 30.0
    assert loc.diagnostics().position_spread_m < 0.3


def test_a_kidnapped_robot_is_found_again_within_30_s(house):
    sim, grid, frames = house
    loc = Localizer(grid, sim.laser, LocalizerConfig(seed=3), initial_pose=tuple(frames[0].truth))
    before = [f for f in frames if f.stamp <= 30.0]
    for f in before:
        loc.step(f.ranges, tuple(f.odom), f.stamp)
    assert _error(loc.pose, before[-1].truth)[0] < 0.1
    # Carried 50 s along its route: the scans come from there, the odometry does not know.
    after = [f for f in frames if f.stamp >= 80.0][:151]
    start, first = np.array(before[-1].odom), np.array(after[0].odom)
    odom = [tuple(compose(start, relative(first, np.array(f.odom)))) for f in after]
    stamps = [30.2 + f.stamp - after[0].stamp for f in after]
    assert _error(after[0].truth, before[-1].truth)[0] > 1.0
    found = _found_after(loc, after, odom, stamps)
    assert found is not None and found <= 30.0


def test_tracking_stays_within_5_cm_rmse(house):
    sim, grid, frames = house
    loc = Localizer(grid, sim.laser, LocalizerConfig(seed=3), initial_pose=tuple(frames[0].truth))
    errors = [_error(loc.step(f.ranges, tuple(f.odom), f.stamp), f.truth)[0] for f in frames]
    rmse = math.sqrt(np.mean(np.square(errors[25:])))  # after the first 5 s
    assert rmse <= 0.05
    # The trajectory is the estimate at every step.
    traj = loc.trajectory()
    assert traj.shape == (len(frames), 4)
    assert abs(traj[-1, 1] - loc.pose.x) < 1e-12


def test_a_fixed_seed_gives_the_same_run_on_one_and_two_threads(house):
    sim, grid, frames = house
    runs = []
    for threads in (1, 2):
        loc = Localizer(grid, sim.laser, LocalizerConfig(seed=5, threads=threads))
        runs.append([loc.step(f.ranges, tuple(f.odom), f.stamp) for f in frames[:60]])
    assert runs[0] == runs[1]


def test_a_saved_slam_map_localizes(tmp_path: Path):
    # Map a room with the SLAM filter, save it, localize in its map from a state file and
    # from the map_server files it writes.
    from _room import LASER, drive, room_segments, scan

    segs = room_segments()
    truth, odom = drive()
    slam = FusionSlam(SlamConfig(particles=8, threads=1), LASER, initial_pose=tuple(truth[0]))
    for i, (t, o) in enumerate(zip(truth, odom, strict=True)):
        slam.step(scan(segs, tuple(t)), tuple(o), stamp=0.2 * i)
    slam.save(tmp_path / "room.fslam")
    slam.map().save(tmp_path / "room")
    for loc in (
        Localizer.from_state(tmp_path / "room.fslam", initial_pose=tuple(truth[0])),
        Localizer(OccupancyGrid.load(tmp_path / "room.yaml"), LASER, initial_pose=tuple(truth[0])),
    ):
        errors = [
            _error(loc.step(scan(segs, tuple(t)), tuple(o), 0.2 * i), t)[0]
            for i, (t, o) in enumerate(zip(truth, odom, strict=True))
        ]
        assert max(errors[10:]) < 0.1


def test_bad_settings_and_input_name_the_problem(house):
    sim, grid, frames = house
    with pytest.raises(ValueError, match="min_particles"):
        Localizer(grid, sim.laser, LocalizerConfig(min_particles=50, max_particles=10))
    with pytest.raises(ValueError, match="alpha_slow"):
        Localizer(grid, sim.laser, LocalizerConfig(alpha_slow=0.5, alpha_fast=0.1))
    with pytest.raises(TypeError, match="LocalizerConfig.beams must be an int"):
        LocalizerConfig(beams=2.5)
    with pytest.raises(ValueError, match="no occupied cell"):
        Localizer(OccupancyGrid(np.zeros((10, 10), np.int8), 0.05), sim.laser)
    with pytest.raises(ValueError, match="origin yaw must be 0"):
        Localizer(OccupancyGrid(grid.data, 0.05, (0.0, 0.0, 0.5)), sim.laser)
    loc = Localizer(grid, sim.laser, initial_pose=tuple(frames[0].truth))
    loc.step(frames[0].ranges, tuple(frames[0].odom), 1.0)
    with pytest.raises(ValueError, match="beams"):
        loc.step(frames[1].ranges[:10], tuple(frames[1].odom), 2.0)
    with pytest.raises(ValueError, match="decrease"):
        loc.step(frames[1].ranges, tuple(frames[1].odom), 0.5)
    with pytest.raises(ValueError, match="finite"):
        loc.step(frames[1].ranges, (math.nan, 0.0, 0.0), 2.0)
    assert loc.steps == 1


def test_the_localize_command_writes_its_outputs(house, tmp_path: Path, capsys):
    import json

    from fusion_slam.cli import main

    sim, grid, _ = house
    grid.save(tmp_path / "house")
    out = tmp_path / "loc"
    code = main(
        [
            "localize",
            str(tmp_path / "house.yaml"),
            "sim:turtlebot3_house",
            "--sim-seed",
            "3",
            "--duration",
            "30",
            "--seed",
            "3",
            "--out",
            str(out),
            "--quiet",
        ]
    )
    printed = capsys.readouterr().out
    assert code == 0 and "found the robot" in printed
    summary = json.loads((out / "summary.json").read_text())
    assert summary["found_after_s"] is not None and summary["found_after_s"] <= 30.0
    rows = [ln for ln in (out / "trajectory.tum").read_text().splitlines() if ln[:1] != "#"]
    assert len(rows) == summary["scans"] == 151


def test_the_localize_command_names_a_missing_map(tmp_path: Path, capsys):
    from fusion_slam.cli import main

    code = main(
        [
            "localize",
            str(tmp_path / "none.yaml"),
            "sim:turtlebot3_house",
            "--quiet",
            "--out",
            str(tmp_path),
        ]
    )
    err = capsys.readouterr().err.strip()
    assert code == 1 and err == f"fusion-slam: error: map not found: {tmp_path / 'none.yaml'}"


@pytest.mark.parametrize(
    ("extra", "expect"),
    [
        (["--set", "particles=500"], "unknown LocalizerConfig field(s) particles; known: min_"),
        (["--set", "min_particles=-5"], "min_particles must be a whole number from 0"),
        (["--initial-pose", "100,100,0"], "initial_pose (100.0, 100.0) m is not in a free cell"),
    ],
)
def test_localize_mistakes_are_one_line_naming_the_setting(house, tmp_path, capsys, extra, expect):
    from fusion_slam.cli import main

    _, grid, _ = house
    grid.save(tmp_path / "house")
    code = main(
        [
            "localize",
            str(tmp_path / "house.yaml"),
            "sim:turtlebot3_house",
            "--duration",
            "2",
            "--out",
            str(tmp_path / "o"),
            "--quiet",
            *extra,
        ]
    )
    err = capsys.readouterr().err.strip()
    assert code == 1 and err.count("\n") == 0 and "Traceback" not in err
    assert expect in err, err
    assert str(tmp_path / "house.yaml") not in err  # a setting's fault does not blame the map


def test_localize_takes_the_yaml_not_the_pgm_and_a_seed_set_twice(house, tmp_path, capsys):
    from fusion_slam.cli import main

    _, grid, _ = house
    grid.save(tmp_path / "house")
    code = main(["localize", str(tmp_path / "house.pgm"), "sim:turtlebot3_house", "--quiet"])
    assert code == 1 and "give the map's .yaml" in capsys.readouterr().err
    code = main(
        [
            "localize",
            str(tmp_path / "house.yaml"),
            "sim:turtlebot3_house",
            "--duration",
            "2",
            "--seed",
            "1",
            "--set",
            "seed=2",
            "--out",
            str(tmp_path / "o"),
            "--quiet",
        ]
    )
    assert code == 0, capsys.readouterr().err
    assert '"seed": 2' in (tmp_path / "o" / "summary.json").read_text()
    with pytest.raises(ValueError, match="not a map_server YAML"):
        OccupancyGrid.load(tmp_path / "house.pgm")
