"""The .pyi stub and the compiled module never drift apart."""

from __future__ import annotations

import ast
import importlib.metadata
import os
import re
import subprocess
import sys
from pathlib import Path

import fusion_slam
from fusion_slam import _core

STUB = Path(fusion_slam.__file__).with_name("_core.pyi")
PACKAGE_ROOT = Path(fusion_slam.__file__).resolve().parents[1]


def _stub_typed_dict(name: str) -> list[str]:
    """The keys of a TypedDict in the stub, in order."""
    tree = ast.parse(STUB.read_text())
    for node in tree.body:
        if isinstance(node, ast.ClassDef) and node.name == name:
            return [
                f.target.id
                for f in node.body
                if isinstance(f, ast.AnnAssign) and isinstance(f.target, ast.Name)
            ]
    raise AssertionError(f"{name} is not in the stub")


def _stub_names():
    tree = ast.parse(STUB.read_text())
    out: dict[str, set[str]] = {}
    for node in tree.body:
        if isinstance(node, ast.ClassDef) and node.name.startswith("_"):
            continue  # a stub-only type (a TypedDict), not a name of the module
        if isinstance(node, ast.ClassDef):
            out[node.name] = {
                f.name
                for f in node.body
                if isinstance(f, ast.FunctionDef) and not f.name.startswith("__")
            }
        elif isinstance(node, ast.FunctionDef):
            out[node.name] = set()
        elif isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name):
            out[node.target.id] = set()
    return out


def test_stub_matches_module():
    stub = _stub_names()
    public = {n for n in dir(_core) if not n.startswith("_") or n == "__version__"}
    public.discard("__all__")
    assert public - set(stub) == set(), "in the module but not in the stub"
    assert set(stub) - public == set(), "in the stub but not in the module"
    for name, methods in stub.items():
        obj = getattr(_core, name)
        for m in methods:
            assert hasattr(obj, m), f"{name}.{m} is in the stub but not in the module"
        if isinstance(obj, type):
            real = {m for m in vars(obj) if not m.startswith("_")}
            assert real - methods == set(), f"{name}: methods missing from the stub"


# A user's script that types its use of the public API. Under --strict every assert_type must
# hold exactly: an untyped package (no py.typed, so mypy sees Any everywhere) or an Any that
# leaks out of the API fails it. The test also runs the script, so it is correct usage.
GOOD_USE = """\
from typing import assert_type

import numpy as np

from fusion_slam import Diagnostics, FusionSlam, LaserSpec, OccupancyGrid, Pose, Simulator
from fusion_slam import SlamConfig
from fusion_slam.io import read_carmen

config = SlamConfig(method="fusion", particles=3, seed=1, linear_update=0.1)
assert_type(config.particles, int)
assert_type(config.linear_update, float)
sim = Simulator("turtlebot3_world", seed=0)
assert_type(sim.laser, LaserSpec)
slam = FusionSlam(config, sim.laser)
for frame in sim.run(duration=2.0):
    pose = slam.step(frame.ranges, frame.odom, frame.stamp)
    assert_type(pose, Pose)
assert_type(pose.theta, float)
assert_type(slam.processed_scans, int)
assert_type(slam.map(), OccupancyGrid)
assert_type(slam.map().resolution, float)
assert_type(slam.diagnostics(), Diagnostics)
assert_type(slam.diagnostics().n_eff, float)
assert_type(slam.trajectory(between="interpolated"), np.ndarray)

laser = LaserSpec(-1.5707963, 0.0174533, 181, 0.1, 30.0, offset=(0.1, 0.0, 0.0))
assert_type(laser.count, int)
other = FusionSlam(SlamConfig(method="gmapping", particles=2), laser)
assert_type(other.step(np.full(181, 2.0), (0.0, 0.0, 0.0), 0.0, laser=laser), Pose)


def first_laser(path: str) -> LaserSpec:  # returning Any would be an error under --strict
    return read_carmen(path).scans[0].laser
"""

# Wrong uses, one a line; mypy must report each on its own line, and nothing else (line
# number: error code; line 8 swaps both arguments, so it has two errors).
WRONG_USE = """\
from fusion_slam import FusionSlam, LaserSpec, SlamConfig
laser = LaserSpec(-1.5707963, 0.0174533, 181, 0.1, 30.0)
SlamConfig(particles="x")
slam = FusionSlam(SlamConfig(), laser)
slam.step([2.0] * 181, (0.0, 0.0, 0.0), "late")
slam.step([2.0] * 181, (0.0, 0.0, 0.0), 1.0, laser="lidar")
slam.trajectory(between="backwards")
FusionSlam(laser, SlamConfig())
n: str = slam.processed_scans
"""
WRONG_LINES = {3: "arg-type", 5: "arg-type", 6: "arg-type", 7: "arg-type", 8: "arg-type"}
WRONG_LINES[9] = "assignment"


def _mypy(tmp_path: Path, **files: str) -> dict[str, list[tuple[int, str]]]:
    """Runs mypy --strict on the given scripts outside the repository (so no project config
    applies and fusion_slam is found as an installed package, which needs py.typed); returns
    each script's (line, error code) pairs."""
    for name, text in files.items():
        (tmp_path / f"{name}.py").write_text(text)
    # mypy finds the package the tests import, as it would an installed one.
    search_path = [p for p in os.environ.get("PYTHONPATH", "").split(os.pathsep) if p]
    done = subprocess.run(
        [sys.executable, "-m", "mypy", "--strict", "--no-incremental", "--cache-dir=/dev/null"]
        + ["--hide-error-context", "--no-pretty", "--show-error-codes"]
        + [f"{name}.py" for name in files],
        capture_output=True,
        text=True,
        cwd=tmp_path,
        env={**os.environ, "PYTHONPATH": os.pathsep.join([str(PACKAGE_ROOT), *search_path])},
    )
    errors: dict[str, list[tuple[int, str]]] = {name: [] for name in files}
    for line in done.stdout.splitlines():
        m = re.match(r"(\w+)\.py:(\d+): error: .*\[([\w-]+)\]$", line)
        if m:
            errors[m[1]].append((int(m[2]), m[3]))
        else:
            assert ": note: " in line or line.startswith(("Found ", "Success")), done.stdout
    assert done.returncode in (0, 1), done.stdout + done.stderr
    return errors


def test_package_is_typed(tmp_path):
    # Without py.typed mypy would skip the package ([import-untyped]) and see Any: the good
    # script's assert_types would then fail, and the wrong uses go unreported.
    errors = _mypy(tmp_path, good=GOOD_USE, wrong=WRONG_USE)
    assert errors["good"] == [], errors["good"]
    assert set(errors["wrong"]) == set(WRONG_LINES.items()), errors["wrong"]
    exec(compile(GOOD_USE, "good.py", "exec"), {})


def test_py_typed_ships_with_the_package():
    # The marker sits beside the package mypy and Python import (an editable install's .pth
    # points at python/); a regular install from a wheel lists it in the wheel's RECORD.
    assert Path(fusion_slam.__file__).with_name("py.typed").is_file()
    try:
        record = {f.as_posix() for f in importlib.metadata.files("fusion-slam") or []}
    except importlib.metadata.PackageNotFoundError:
        record = set()  # run from the source tree (PYTHONPATH=python)
    if "fusion_slam/__init__.py" in record:
        assert "fusion_slam/py.typed" in record


def test_stubtest_finds_no_difference():
    # mypy's stubtest compares every signature, default and decorator with the compiled
    # module (names alone, above, would miss a renamed parameter). mypy is in the test extra.
    done = subprocess.run(
        [sys.executable, "-m", "mypy.stubtest", "fusion_slam._core"],
        capture_output=True,
        text=True,
    )
    assert done.returncode == 0, done.stdout + done.stderr


def test_diagnostics_follow_the_cores_list():
    # The core lists the step diagnostics once (src/diagnostics.rs); the stub's TypedDict, the
    # Python dataclass and the dict a step returns must all have exactly those keys, in order.
    import dataclasses

    from fusion_slam import Diagnostics, FusionSlam, LaserSpec, SlamConfig

    core = list(_core.DIAGNOSTICS_FIELDS)
    assert core[:2] == ["processed", "n_eff"] and core[-1] == "best_particle"
    assert _stub_typed_dict("_StepDiagnostics") == core
    assert [f.name for f in dataclasses.fields(Diagnostics)] == core
    laser = LaserSpec(angle_min=-1.5, angle_increment=0.1, count=31, range_min=0.1, range_max=8.0)
    slam = FusionSlam(SlamConfig(particles=2), laser)
    slam.step([3.0] * 31, (0.0, 0.0, 0.0), 0.0)
    assert list(slam._core.diagnostics()) == core
