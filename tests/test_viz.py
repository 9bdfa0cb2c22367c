"""The Rerun live view: what a recording holds, read back from the .rrd file."""

from __future__ import annotations

import collections
import json
import sys
from pathlib import Path

import numpy as np
import pytest

from fusion_slam import FusionSlam, Simulator, SlamConfig
from fusion_slam.cli import main
from fusion_slam.grid import OccupancyGrid

rr = pytest.importorskip("rerun")
from rerun.chunk import RrdReader  # noqa: E402

from fusion_slam.viz import RerunLogger, map_texture  # noqa: E402


def _rows(path: Path) -> collections.Counter[str]:
    rows: collections.Counter[str] = collections.Counter()
    for chunk in RrdReader(path).stream():
        rows[str(chunk.entity_path)] += chunk.num_rows
    return rows


def test_run_with_rerun_save_records_every_processed_scan(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    rrd = tmp_path / "run.rrd"
    out = tmp_path / "out"
    argv = ["run", "sim:turtlebot3_world", "--duration", "30", "--particles", "4", "-q"]
    assert main([*argv, "--no-figure", "--rerun-save", str(rrd), "--out", str(out)]) == 0
    capsys.readouterr()
    summary = json.loads((out / "summary.json").read_text())
    processed = summary["processed_scans"]
    rows = _rows(rrd)
    for entity in ("particles", "scan", "robot"):
        assert rows[f"/world/{entity}"] == processed
    for series in ("n_eff", "sample_variance", "match_score"):
        assert rows[f"/plots/{series}"] == processed
    # The map and the paths every MAP_EVERY processed scans, and once more at the end.
    maps = processed // 10 + 1
    for entity in ("map", "trajectory/estimate", "trajectory/odometry", "trajectory/truth"):
        assert rows[f"/world/{entity}"] == maps, entity


def test_a_users_own_loop_and_the_texture(tmp_path: Path) -> None:
    sim = Simulator("turtlebot3_world", seed=1)
    frames = list(sim.run("explore", duration=20.0))
    slam = FusionSlam(SlamConfig(particles=3), sim.laser, initial_pose=frames[0].truth)
    with RerunLogger(save=tmp_path / "own.rrd", map_every=2) as viz:
        for f in frames:
            slam.step(f.ranges, f.odom, f.stamp)
            viz.log_step(slam, f.ranges, f.odom, f.stamp)
    rows = _rows(tmp_path / "own.rrd")
    assert rows["/world/particles"] == slam.processed_scans
    assert rows["/world/map"] == slam.processed_scans // 2 + 1
    assert "/world/trajectory/truth" not in rows  # no truth given
    # Texture colours are map.pgm's: unknown 205, free 254, occupied 0; row 0 the lowest y.
    grid = OccupancyGrid(np.array([[-1, 0], [100, 50]], dtype=np.int8), 0.05)
    tex = map_texture(grid)
    assert tex.shape == (2, 2, 3) and tex.dtype == np.uint8
    assert tex[:, :, 0].tolist() == [[205, 254], [0, 205]]


def test_bad_arguments_and_no_rerun(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    with pytest.raises(ValueError, match="spawn=True or save"):
        RerunLogger()
    with pytest.raises(ValueError, match="map_every"):
        RerunLogger(save=tmp_path / "x.rrd", map_every=0)
    monkeypatch.setitem(sys.modules, "rerun", None)
    with pytest.raises(ImportError, match=r"fusion-slam\[viz\]"):
        RerunLogger(save=tmp_path / "y.rrd")
