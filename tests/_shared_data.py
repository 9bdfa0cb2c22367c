"""Where the tests find ../shared/ (beside the clone, in CI as in a session)."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

RADISH = Path(__file__).resolve().parents[1].parent / "shared" / "data" / "radish"


def require_data(path: Path) -> Path:
    """``path`` if it exists. Otherwise the test is skipped, naming the missing file, or fails
    when ``CI`` is set in the environment (CI must never pass by skipping)."""
    if not path.is_file():
        message = f"test data {path} is missing: the shared/ folder must sit beside the clone"
        if os.environ.get("CI"):
            pytest.fail(message)
        pytest.skip(message)
    return path


def radish_file(name: str) -> Path:
    """A file of the radish data set (see :func:`require_data`)."""
    return require_data(RADISH / name)
