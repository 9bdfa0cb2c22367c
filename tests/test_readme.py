"""The README's Python examples run as written (on a short excerpt of the intel log)."""

from __future__ import annotations

import bz2
import re
from pathlib import Path

from _shared_data import RADISH, require_data

ROOT = Path(__file__).resolve().parents[1]
INTEL = RADISH / "intel.clf.bz2"


def _python_blocks() -> list[str]:
    return re.findall(r"```python\n(.*?)```", (ROOT / "README.md").read_text(), re.S)


def test_readme_has_the_three_examples():
    blocks = _python_blocks()
    assert len(blocks) == 3
    assert "read_carmen" in blocks[0] and "Simulator" in blocks[1] and "read_bag" in blocks[2]


def test_readme_log_example(tmp_path, monkeypatch):
    require_data(INTEL)
    excerpt = tmp_path / "intel_excerpt.clf"
    with bz2.open(INTEL, "rt") as f:
        lines = [next(f) for _ in range(4000)]
    excerpt.write_text("".join(lines))
    code = _python_blocks()[0].replace("../shared/data/radish/intel.clf.bz2", str(excerpt))
    monkeypatch.chdir(tmp_path)
    scope: dict[str, object] = {}
    exec(compile(code, "README.md", "exec"), scope)
    assert (tmp_path / "intel_map.pgm").exists() and (tmp_path / "intel_map.yaml").exists()
    traj = scope["traj"]
    assert traj.shape[1] == 4 and traj.shape[0] == len(scope["log"].scans)  # type: ignore[union-attr,attr-defined]


def test_readme_simulator_example():
    scope: dict[str, object] = {}
    exec(compile(_python_blocks()[1], "README.md", "exec"), scope)
    assert scope["slam"].processed_scans > 10  # type: ignore[attr-defined]
    # What it prints: the final estimate, close to the simulator's ground truth.
    pose, truth = scope["pose"], scope["frame"].truth  # type: ignore[attr-defined]
    assert abs(complex(pose[0] - truth[0], pose[1] - truth[1])) < 0.3, (pose, truth)


def test_readme_bag_example(tmp_path, monkeypatch):
    import math

    import pytest

    pytest.importorskip("rosbags", reason="rosbags not installed: pip install fusion-slam[bags]")
    from _bag_writer import BagSpec, Mount, roll, write

    # An upside-down laser on a ROS 1 bag, odometry on /tf only: what the snippet prints says so.
    spec = BagSpec(
        ros1=True,
        mounts=[Mount("base_link", "laser", (0.2, 0.0, 0.3), roll(math.pi))],
        odom_tf=("odom", "base_link"),
    )
    write(tmp_path / "run.bag", spec)
    monkeypatch.chdir(tmp_path)
    scope: dict[str, object] = {}
    exec(compile(_python_blocks()[2], "README.md", "exec"), scope)
    bag = scope["bag"]
    assert bag.odometry_source == "/tf odom -> base_link"  # type: ignore[attr-defined]
    assert bag.laser_offset_source == "tf base_link -> laser (upside down)"  # type: ignore[attr-defined]
    assert scope["slam"].steps == len(bag.scans) == 5  # type: ignore[attr-defined]
