"""The README runs as written: every Python block (the log one on a short excerpt of the intel
log), the bag writer's one-liner, the test command that CI runs, and every link."""

from __future__ import annotations

import bz2
import re
import subprocess
import sys
from pathlib import Path

from _shared_data import RADISH, require_data

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "README.md"
INTEL = RADISH / "intel.clf.bz2"


def _blocks(language: str, path: Path = README) -> list[str]:
    return re.findall(rf"```{language}\n(.*?)```", path.read_text(), re.S)


def _block(keyword: str) -> str:
    """The one Python block that uses ``keyword``."""
    found = [b for b in _blocks("python") if keyword in b]
    assert len(found) == 1, f"{len(found)} Python blocks use {keyword}"
    return found[0]


def _run_block(code: str) -> dict[str, object]:
    scope: dict[str, object] = {}
    exec(compile(code, "README.md", "exec"), scope)
    return scope


# Each Python block and the test that runs it; the first screen's order after the commands.
EXAMPLES = ["Simulator(", "read_carmen(", "read_bag("]


def test_every_python_block_is_one_of_the_tested_examples():
    blocks = _blocks("python")
    assert len(blocks) == len(EXAMPLES)
    for block, keyword in zip(blocks, EXAMPLES, strict=True):
        assert keyword in block
        assert [k for k in EXAMPLES if k in block] == [keyword]


def test_readme_test_command_is_what_ci_runs():
    ci = [ln for ln in (ROOT / ".ci" / "run").read_text().splitlines() if ln.strip()]
    command = ci[-1]
    assert not command.startswith(("#", "set ", "cd ")), command
    bash = [b.strip() for b in _blocks("bash")]
    assert bash[:2] == ["pip install . && fusion-slam demo", command]


def test_readme_links_point_at_files():
    targets = re.findall(r"\]\(([^)#\s]+)(?:#[^)]*)?\)", README.read_text())
    local = [t for t in targets if "://" not in t]
    for name in ["CLI", "BENCHMARKS", "ALGORITHM", "ALGORITHM_NOTES", "PYTHON"]:
        assert f"docs/{name}.md" in local
    assert "docs/images/demo_map.png" in local
    for target in local:
        assert (ROOT / target).is_file(), target


def test_docs_links_point_at_files():
    for page in (ROOT / "docs").glob("*.md"):
        for target in re.findall(r"\]\(([^)#\s]+)(?:#[^)]*)?\)", page.read_text()):
            if "://" not in target:
                assert (page.parent / target).is_file(), (page.name, target)
        assert "../shared/ALGORITHM.md" not in page.read_text(), page.name


def test_readme_simulator_example():
    scope = _run_block(_block("Simulator("))
    assert scope["slam"].processed_scans > 10  # type: ignore[attr-defined]
    # What it prints: the final estimate, close to the simulator's ground truth.
    pose, truth = scope["pose"], scope["frame"].truth  # type: ignore[attr-defined]
    assert abs(complex(pose[0] - truth[0], pose[1] - truth[1])) < 0.3, (pose, truth)


def test_readme_log_example(tmp_path, monkeypatch):
    require_data(INTEL)
    excerpt = tmp_path / "intel_excerpt.clf"
    with bz2.open(INTEL, "rt") as f:
        lines = [next(f) for _ in range(4000)]
    excerpt.write_text("".join(lines))
    code = _block("read_carmen(")
    assert "../shared/data/radish/intel.clf.bz2" in code
    code = code.replace("../shared/data/radish/intel.clf.bz2", str(excerpt))
    monkeypatch.chdir(tmp_path)
    scope = _run_block(code)
    assert (tmp_path / "intel_map.pgm").exists() and (tmp_path / "intel_map.yaml").exists()
    traj = scope["traj"]
    assert traj.shape[1] == 4 and traj.shape[0] == len(scope["log"].scans)  # type: ignore[union-attr,attr-defined]


def test_readme_bag_example_on_the_bag_its_one_liner_writes(tmp_path, monkeypatch, capsys):
    import pytest

    pytest.importorskip("rosbags", reason="rosbags not installed: pip install fusion-slam[bags]")
    # The README's way to make a bag, run from the clone's root as it says; run.bag then moves
    # to tmp_path so the clone stays clean.
    writers = [b.strip() for b in _blocks("bash") if "_bag_writer" in b]
    assert len(writers) == 1 and writers[0].startswith('python -c "'), writers
    snippet = writers[0].removeprefix('python -c "').removesuffix('"')
    assert "'run.bag'" in snippet
    snippet = snippet.replace("'run.bag'", repr(str(tmp_path / "run.bag")))
    subprocess.run([sys.executable, "-c", snippet], cwd=ROOT, check=True)
    monkeypatch.chdir(tmp_path)
    scope = _run_block(_block("read_bag("))
    bag = scope["bag"]
    assert scope["slam"].steps == len(bag.scans) == 5  # type: ignore[attr-defined]
    # What the block prints is what the README says it prints.
    printed = capsys.readouterr().out.strip()
    said = re.search(r"the example prints `([^`]*)`", README.read_text().replace("\n", " "))
    assert said is not None and printed == said[1], printed


def test_readme_bag_example_on_an_upside_down_laser(tmp_path, monkeypatch):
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
    scope = _run_block(_block("read_bag("))
    bag = scope["bag"]
    assert bag.odometry_source == "/tf odom -> base_link"  # type: ignore[attr-defined]
    assert bag.laser_offset_source == "tf base_link -> laser (upside down)"  # type: ignore[attr-defined]
    assert scope["slam"].steps == len(bag.scans) == 5  # type: ignore[attr-defined]
