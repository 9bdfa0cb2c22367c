"""Going on from a saved filter with a new input: where the input's clock and odometry frame
meet the filter's.

A filter resumed from a state file (``fusion-slam run --resume``) expects the next scan after
its last one: a later stamp, and odometry that moves on from its last reading. The rest of the
same log meets both. A new recording (the robot mapped on the next day, its odometry reset)
meets neither, and is re-based: the robot is taken to start where the filter left it, so its
first odometry reading is moved onto the saved last reading (and every later one with it),
and its stamps are moved to start at the saved last stamp when they start earlier.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from fusion_slam.geometry import compose, inverse, wrap_angle
from fusion_slam.slam import FusionSlam

__all__ = ["Continuation", "continuation", "SAME_FRAME_M", "SAME_FRAME_RAD"]

SAME_FRAME_M = 1.0
"""A first odometry reading within this distance (metres) of the saved last one, and within
:data:`SAME_FRAME_RAD` of its heading, is taken to be in the same odometry frame."""
SAME_FRAME_RAD = 0.5
"""See :data:`SAME_FRAME_M` (radians)."""


@dataclass(frozen=True)
class Continuation:
    """How a new input's stamps and odometry are changed to go on from a saved filter."""

    stamp_shift_s: float
    """Seconds added to every stamp (0: the input starts after the saved last stamp)."""
    odometry_transform: tuple[float, float, float] | None
    """The pose (x m, y m, theta rad) every odometry reading is composed onto, ``None`` when
    the input's odometry goes on in the saved frame."""

    def stamps(self, stamps: np.ndarray) -> np.ndarray:
        """``stamps`` (seconds) moved onto the filter's clock."""
        return np.asarray(stamps, dtype=np.float64) + self.stamp_shift_s

    def odometry(self, odom: tuple[float, float, float]) -> tuple[float, float, float]:
        """One odometry reading (x m, y m, theta rad) in the filter's odometry frame."""
        if self.odometry_transform is None:
            return odom
        x, y, th = compose(np.array(self.odometry_transform), np.array(odom))
        return float(x), float(y), float(th)

    def notes(self) -> list[str]:
        """What was changed, for the user."""
        out = []
        if self.stamp_shift_s:
            out.append(
                f"the input's stamps start before the saved filter's last one: moved by "
                f"{self.stamp_shift_s:+.3f} s"
            )
        if self.odometry_transform is not None:
            out.append(
                "the input's first odometry reading is far from the saved filter's last one "
                f"(over {SAME_FRAME_M:g} m or {SAME_FRAME_RAD:g} rad): taken as a new odometry "
                "frame, assuming the robot starts where the filter left it; if it does not (a "
                "simulated route starts at its spawn again), the map will be corrupted: find "
                "the robot with `fusion-slam localize` first"
            )
        return out


def continuation(
    slam: FusionSlam, first_stamp: float, first_odom: tuple[float, float, float]
) -> Continuation:
    """How an input whose first scan has ``first_stamp`` (seconds) and ``first_odom`` goes on
    from ``slam`` (nothing changes for a filter that has not stepped yet)."""
    last = slam.last_reading
    if last is None:
        return Continuation(0.0, None)
    last_stamp, last_odom = last
    shift = last_stamp - first_stamp if first_stamp < last_stamp else 0.0
    d = math.hypot(first_odom[0] - last_odom.x, first_odom[1] - last_odom.y)
    turn = abs(wrap_angle(first_odom[2] - last_odom.theta))
    if d <= SAME_FRAME_M and turn <= SAME_FRAME_RAD:
        return Continuation(shift, None)
    t = compose(np.array(tuple(last_odom)), inverse(np.array(first_odom)))
    return Continuation(shift, (float(t[0]), float(t[1]), float(t[2])))
