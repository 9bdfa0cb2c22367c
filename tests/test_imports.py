"""The package's imports point one way: the import-linter contracts in pyproject.toml hold."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import fusion_slam

PYPROJECT = Path(__file__).resolve().parents[1] / "pyproject.toml"
PACKAGE = Path(fusion_slam.__file__).resolve().parent


def _lint_imports(package_parent: Path) -> subprocess.CompletedProcess[str]:
    """``lint-imports`` with this repository's contracts, on the ``fusion_slam`` package found
    in ``package_parent``. import-linter is in the test extra: without it this fails rather
    than skips, so that no run passes without the check."""
    code = (
        "import sys\n"
        "from importlinter.cli import lint_imports\n"
        f"sys.exit(lint_imports(config_filename={str(PYPROJECT)!r}, no_cache=True, "
        "no_logo=True))\n"
    )
    env = dict(os.environ, PYTHONPATH=str(package_parent))
    return subprocess.run(
        [sys.executable, "-c", code],
        capture_output=True,
        text=True,
        env=env,
        cwd=package_parent,
        timeout=120,
    )


def test_the_import_contracts_hold():
    done = _lint_imports(PACKAGE.parent)
    assert done.returncode == 0, done.stdout + done.stderr
    assert "kept, 0 broken" in done.stdout, done.stdout


def test_an_import_against_the_arrows_breaks_the_contract(tmp_path):
    # The contract has teeth: io importing the pipeline (the cycle io <-> pipeline this
    # package once had) is reported.
    copy = tmp_path / "fusion_slam"
    shutil.copytree(PACKAGE, copy, ignore=shutil.ignore_patterns("*.so", "*.pyd", "__pycache__"))
    tum = copy / "io" / "tum.py"
    tum.write_text(
        tum.read_text(encoding="utf-8") + "\nfrom fusion_slam.pipeline import InputError\n",
        encoding="utf-8",
    )
    done = _lint_imports(tmp_path)
    assert done.returncode != 0, done.stdout
    assert "fusion_slam.io is not allowed to import fusion_slam.pipeline" in done.stdout, (
        done.stdout
    )
