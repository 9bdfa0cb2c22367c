"""The FLASER fan: the beam geometry a FLASER line, which carries no angles, is read with
(see :mod:`fusion_slam.io.carmen`, "FLASER beam geometry"), written here once for the reader,
the output files and the simulator."""

from __future__ import annotations

import math

from fusion_slam.laser import LaserSpec

__all__ = ["CARMEN_PRINTED_ANGLE_TOL", "FLASER_RANGE_MAX", "flaser_laser_spec", "is_flaser_fan"]

FLASER_RANGE_MAX = 50.0
"""Default ``range_max`` (metres) of FLASER scans: readings at or above it are no-return."""

CARMEN_PRINTED_ANGLE_TOL = 5e-7 + 1e-12
"""Radians a ROBOTLASER1 start angle or angular resolution may differ from the FLASER fan's
and still be that fan: CARMEN's logger writes them with ``%f``, six decimals, so a printed
angle is within half the last place, 5e-7 rad, of the laser's (0.5° prints as 0.008727, 3.5e-7
from pi/360); 1e-12 more for the parsing. Over 361 beams that is at most 1.8e-4 rad at the
last beam, less than the printed log itself can tell apart."""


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


def is_flaser_fan(
    laser: LaserSpec,
    *,
    start_tol: float = CARMEN_PRINTED_ANGLE_TOL,
    increment_tol: float = CARMEN_PRINTED_ANGLE_TOL,
) -> bool:
    """Whether a reader of FLASER lines would give ``laser``'s scans their beam angles: its
    first beam and its increment are :func:`flaser_laser_spec`'s for its beam count, to within
    ``start_tol`` and ``increment_tol`` radians (by default what a CARMEN log prints,
    :data:`CARMEN_PRINTED_ANGLE_TOL`)."""
    assumed = flaser_laser_spec(laser.count)
    return (
        abs(laser.angle_min - assumed.angle_min) <= start_tol
        and abs(laser.angle_increment - assumed.angle_increment) <= increment_tol
    )
