"""Laser scanner geometry: the beam angles, the valid range interval and the mounting pose."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from fusion_slam import _core
from fusion_slam._numbers import as_float

__all__ = ["LaserSpec"]


@dataclass(frozen=True)
class LaserSpec:
    """Geometry of a 2D laser scanner.

    Beam ``k`` (0-based) points at ``angle_min + k * angle_increment`` radians in the laser's
    frame. ``angle_increment`` may be negative (a laser mounted upside down). A range is a
    return only when it is finite and strictly between ``range_min`` and ``range_max``
    (metres); anything else (NaN, inf, 0, max range) is "no return".

    Attributes:
        angle_min: angle of the first beam, radians.
        angle_increment: angle between consecutive beams, radians (non-zero, may be negative).
        count: number of beams (>= 1).
        range_min: smallest valid range, metres (>= 0).
        range_max: largest valid range, metres (> range_min).
        offset: the laser's pose on the robot, (x metres, y metres, yaw radians).
    """

    angle_min: float
    angle_increment: float
    count: int
    range_min: float
    range_max: float
    offset: tuple[float, float, float] = (0.0, 0.0, 0.0)

    def __post_init__(self) -> None:
        def finite(name: str, value: object) -> float:
            if isinstance(value, bool) or not isinstance(
                value, (int, float, np.floating, np.integer)
            ):
                raise TypeError(f"LaserSpec.{name} must be a number, got {type(value).__name__}")
            v = as_float(value)
            if not math.isfinite(v):
                raise ValueError(f"LaserSpec.{name} must be finite, got {v}")
            return v

        object.__setattr__(self, "angle_min", finite("angle_min", self.angle_min))
        object.__setattr__(self, "angle_increment", finite("angle_increment", self.angle_increment))
        object.__setattr__(self, "range_min", finite("range_min", self.range_min))
        object.__setattr__(self, "range_max", finite("range_max", self.range_max))
        if isinstance(self.count, bool) or not isinstance(self.count, (int, np.integer)):
            raise TypeError(f"LaserSpec.count must be an int, got {type(self.count).__name__}")
        object.__setattr__(self, "count", int(self.count))
        most = int(_core.LIMITS["beams"])
        if not 1 <= self.count <= most:
            raise ValueError(f"LaserSpec.count must be in 1..{most}, got {self.count}")
        if self.angle_increment == 0.0:
            raise ValueError("LaserSpec.angle_increment must be non-zero (radians)")
        # Up to a full turn, give or take half a beam: drivers and logs round the increment
        # (the TurtleBot3 Gazebo laser's 360 beams run from 0 to 6.28319 rad, both ends
        # included; a CARMEN log prints 0.5° as 0.008727 rad).
        span = abs(self.angle_increment) * (self.count - 1)
        if span > 2.0 * math.pi + 0.5 * abs(self.angle_increment):
            raise ValueError(
                "LaserSpec covers more than 360 degrees: |angle_increment| * (count - 1) = "
                f"{span} rad"
            )
        if self.range_min < 0.0:
            raise ValueError(f"LaserSpec.range_min must be >= 0 metres, got {self.range_min}")
        if self.range_max <= self.range_min:
            raise ValueError(
                f"LaserSpec.range_max ({self.range_max} m) must exceed "
                f"range_min ({self.range_min} m)"
            )
        try:
            off = tuple(finite(f"offset[{i}]", v) for i, v in enumerate(self.offset))
        except TypeError as exc:
            raise TypeError(f"LaserSpec.offset must be (x, y, yaw): {exc}") from None
        if len(off) != 3:
            raise ValueError(f"LaserSpec.offset must have 3 values (x, y, yaw), got {len(off)}")
        object.__setattr__(self, "offset", off)

    @property
    def angle_max(self) -> float:
        """Angle of the last beam, radians."""
        return self.angle_min + (self.count - 1) * self.angle_increment

    def angles(self) -> np.ndarray:
        """Beam angles in the laser frame, radians, shape (count,)."""
        return self.angle_min + self.angle_increment * np.arange(self.count, dtype=np.float64)
