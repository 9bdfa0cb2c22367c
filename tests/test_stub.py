"""The .pyi stub and the compiled module never drift apart."""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

import fusion_slam
from fusion_slam import _core

STUB = Path(fusion_slam.__file__).with_name("_core.pyi")


def _stub_names():
    tree = ast.parse(STUB.read_text())
    out: dict[str, set[str]] = {}
    for node in tree.body:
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


def test_package_is_typed():
    assert Path(fusion_slam.__file__).with_name("py.typed").exists()


def test_stubtest_finds_no_difference():
    # mypy's stubtest compares every signature, default and decorator with the compiled
    # module (names alone, above, would miss a renamed parameter). mypy is in the test extra.
    done = subprocess.run(
        [sys.executable, "-m", "mypy.stubtest", "fusion_slam._core"],
        capture_output=True,
        text=True,
    )
    assert done.returncode == 0, done.stdout + done.stderr
