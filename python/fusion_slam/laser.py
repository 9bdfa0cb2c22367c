"""Laser scanner geometry: the beam angles, the valid range interval and the mounting pose."""

from __future__ import annotations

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
        # Python's part is the types (plain floats and an int, a 3-tuple offset; TypeError
        # otherwise); the geometry's rules are the core's (src/laser.rs,
        # LaserGeometry::check), which raises ValueError naming the field.
        def number(name: str, value: object) -> float:
            if isinstance(value, bool) or not isinstance(
                value, (int, float, np.floating, np.integer)
            ):
                raise TypeError(f"LaserSpec.{name} must be a number, got {type(value).__name__}")
            return as_float(value)

        for name in ("angle_min", "angle_increment", "range_min", "range_max"):
            object.__setattr__(self, name, number(name, getattr(self, name)))
        if isinstance(self.count, bool) or not isinstance(self.count, (int, np.integer)):
            raise TypeError(f"LaserSpec.count must be an int, got {type(self.count).__name__}")
        object.__setattr__(self, "count", int(self.count))
        try:
            off = tuple(number(f"offset[{i}]", v) for i, v in enumerate(self.offset))
        except TypeError as exc:
            raise TypeError(f"LaserSpec.offset must be (x, y, yaw): {exc}") from None
        if len(off) != 3:
            raise ValueError(f"LaserSpec.offset must have 3 values (x, y, yaw), got {len(off)}")
        object.__setattr__(self, "offset", off)
        _core.validate_laser(
            self.angle_min,
            self.angle_increment,
            self.count,
            self.range_min,
            self.range_max,
            self.offset,
        )

    @property
    def angle_max(self) -> float:
        """Angle of the last beam, radians."""
        return self.angle_min + (self.count - 1) * self.angle_increment

    def angles(self) -> np.ndarray:
        """Beam angles in the laser frame, radians, shape (count,)."""
        return self.angle_min + self.angle_increment * np.arange(self.count, dtype=np.float64)
