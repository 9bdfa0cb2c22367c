"""Where the tests find ../shared/ (beside the clone, in CI as in a session)."""

from __future__ import annotations

from pathlib import Path

import pytest

RADISH = Path(__file__).resolve().parents[1].parent / "shared" / "data" / "radish"


def radish_file(name: str) -> Path:
    """A file of the radish data set; fails the test (never skips) when it is missing."""
    path = RADISH / name
    if not path.is_file():
        pytest.fail(f"test data {path} is missing: the shared/ folder must sit beside the clone")
    return path
