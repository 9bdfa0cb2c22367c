"""One laser scan with the odometry that goes with it: what every log reader produces."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from fusion_slam.laser import LaserSpec

__all__ = ["LaserScanRecord"]


@dataclass(frozen=True, eq=False)
class LaserScanRecord:
    """A 2D laser scan as read from a log.

    Attributes:
        stamp: acquisition time, seconds (CARMEN: the ipc timestamp as written in the log;
            ROS: the message header stamp). Not guaranteed to be monotone across a log.
        ranges: measured ranges, metres, float32, shape ``(laser.count,)``. Readings that are
            not returns (see :class:`~fusion_slam.laser.LaserSpec`) are kept as read.
        odom: the robot's odometry pose at ``stamp``: (x metres, y metres, theta radians).
        laser: beam geometry, valid range interval and mounting pose on the robot.
        truth: the robot's true pose (x m, y m, theta rad) at ``stamp`` when the log has one
            (CARMEN ``TRUEPOS``, simulators), else ``None``.
    """

    stamp: float
    ranges: np.ndarray
    odom: tuple[float, float, float]
    laser: LaserSpec
    truth: tuple[float, float, float] | None = None

    def __post_init__(self) -> None:
        ranges = np.asarray(self.ranges, dtype=np.float32)
        if ranges.shape != (self.laser.count,):
            raise ValueError(
                f"LaserScanRecord.ranges has shape {ranges.shape}, "
                f"but the laser has {self.laser.count} beams"
            )
        object.__setattr__(self, "ranges", ranges)
        object.__setattr__(self, "stamp", float(self.stamp))
        object.__setattr__(self, "odom", _pose_tuple(self.odom, "odom"))
        if self.truth is not None:
            object.__setattr__(self, "truth", _pose_tuple(self.truth, "truth"))

    def valid_mask(self) -> np.ndarray:
        """Boolean mask of the beams that are returns (finite, strictly inside the range limits)."""
        r = self.ranges
        with np.errstate(invalid="ignore"):
            return np.isfinite(r) & (r > self.laser.range_min) & (r < self.laser.range_max)


def _pose_tuple(value: object, name: str) -> tuple[float, float, float]:
    arr = np.asarray(value, dtype=np.float64)
    if arr.shape != (3,):
        raise ValueError(f"LaserScanRecord.{name} must be (x, y, theta), got shape {arr.shape}")
    return (float(arr[0]), float(arr[1]), float(arr[2]))
