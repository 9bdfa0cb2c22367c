"""The FLASER fan: the beam geometry a FLASER line, which carries no angles, is read with
(see :mod:`fusion_slam.io.carmen`, "FLASER beam geometry")."""

from __future__ import annotations

import math

from fusion_slam.laser import LaserSpec

__all__ = ["FLASER_RANGE_MAX", "flaser_laser_spec"]

FLASER_RANGE_MAX = 50.0
"""Default ``range_max`` (metres) of FLASER scans: readings at or above it are no-return."""


def flaser_laser_spec(
    count: int,
    *,
    range_max: float = FLASER_RANGE_MAX,
    offset: tuple[float, float, float] = (0.0, 0.0, 0.0),
) -> LaserSpec:
    """The beam geometry of a FLASER scan with ``count`` beams over 180° (see module docs).

    Odd ``count``: −90°…+90° inclusive; even ``count``: −90° up to one increment short of +90°.
    """
    if count < 1:
        raise ValueError(f"FLASER scan needs at least one beam, got {count}")
    if count == 1:
        increment = math.pi
    elif count % 2 == 1:
        increment = math.pi / (count - 1)
    else:
        increment = math.pi / count
    return LaserSpec(
        angle_min=-math.pi / 2.0,
        angle_increment=increment,
        count=count,
        range_min=0.0,
        range_max=range_max,
        offset=offset,
    )
