"""Python numbers as floats: an int beyond the float range is an infinity, not an error."""

from __future__ import annotations

import math
from typing import SupportsFloat

__all__ = ["as_float"]


def as_float(value: SupportsFloat) -> float:
    """``float(value)``, except that an int too large for a float (``10**400``) gives ±inf,
    which the callers refuse as "not finite" with a ValueError, instead of OverflowError."""
    try:
        return float(value)
    except OverflowError:  # only an int gets here
        return math.inf if value > 0 else -math.inf  # type: ignore[operator]
