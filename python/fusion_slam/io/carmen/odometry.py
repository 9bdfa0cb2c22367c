"""The scans' odometry in a CARMEN log: resynchronised to each scan's own stamp (see
:mod:`fusion_slam.io.carmen`, "Odometry at the scan's time"), and stamps made non-decreasing."""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Iterator
from typing import Literal, get_args

import numpy as np
from numpy.typing import ArrayLike

from fusion_slam.geometry import wrap_angle
from fusion_slam.io.records import LaserScanRecord

__all__ = [
    "ODOMETRY_MODES",
    "OdometryMode",
    "OdometrySync",
    "monotone_stamps",
    "stamps_never_decrease",
]

OdometryMode = Literal["auto", "interpolate", "as_logged"]
ODOMETRY_MODES: tuple[str, ...] = get_args(OdometryMode)
"""The values of ``odometry=`` in :func:`~fusion_slam.io.carmen.read_carmen` and
:func:`~fusion_slam.io.carmen.iter_carmen_scans`."""


def monotone_stamps(stamps: ArrayLike) -> np.ndarray:
    """A non-decreasing copy of ``stamps`` (seconds): each one raised to the running maximum.

    Causal (it can be applied while streaming) and the identity on an ordered log.
    """
    arr = np.asarray(stamps, dtype=np.float64)
    if arr.ndim != 1:
        raise ValueError(f"stamps must be one-dimensional, got shape {arr.shape}")
    return np.maximum.accumulate(arr) if arr.size else arr.copy()


class OdometrySync:
    """Gives scans the odometry at their own stamp (module docs, "Odometry at the scan's time").

    Scans wait until the next ODOM line; a scan whose logged odometry is the last ODOM reading
    and whose stamp lies between it and the next one gets the interpolated pose.
    """

    def __init__(self, mode: OdometryMode) -> None:
        if mode not in ODOMETRY_MODES:
            raise ValueError(f"odometry must be one of {', '.join(ODOMETRY_MODES)}, got {mode!r}")
        self.mode = mode
        self.interpolated = 0

    def messages(self, messages: Iterator[tuple[str, object]]) -> Iterator[tuple[str, object]]:
        """The messages with scans' odometry resynchronised; "auto" here (streaming) stops
        interpolating at the first stamp that decreases."""
        if self.mode == "as_logged":
            yield from messages
            return
        last: tuple[float, float, float, float] | None = None
        waiting: list[LaserScanRecord] = []
        clocks = _MonotoneClocks()
        for kind, value in messages:
            if self.mode == "auto" and not clocks.still_monotone(kind, value):
                self.mode = "as_logged"
            if kind == "odom":
                row: tuple[float, float, float, float] = value  # type: ignore[assignment]
                for scan in waiting:
                    yield ("scan", self._at_stamp(scan, last, row))
                waiting.clear()
                last = row
                yield (kind, value)
            elif kind == "scan" and last is not None and self.mode != "as_logged":
                waiting.append(value)  # type: ignore[arg-type]
            else:
                yield (kind, value)
        for scan in waiting:
            yield ("scan", scan)

    def _at_stamp(
        self,
        scan: LaserScanRecord,
        before: tuple[float, float, float, float] | None,
        after: tuple[float, float, float, float],
    ) -> LaserScanRecord:
        if before is None or self.mode == "as_logged":
            return scan
        t0, t1, t = before[0], after[0], scan.stamp
        logged_is_before = all(
            abs(a - b) <= 1e-5 for a, b in zip(scan.odom, before[1:], strict=True)
        )
        if not (logged_is_before and t1 > t0 and t0 <= t <= t1):
            return scan
        f = (t - t0) / (t1 - t0)
        theta = wrap_angle(before[3] + f * wrap_angle(after[3] - before[3]))
        pose = (
            before[1] + f * (after[1] - before[1]),
            before[2] + f * (after[2] - before[2]),
            float(theta),
        )
        self.interpolated += 1
        return dataclasses.replace(scan, odom=pose)


class _MonotoneClocks:
    """Tracks whether the scan stamps and the ODOM stamps have each never decreased."""

    def __init__(self) -> None:
        self.last_scan = -math.inf
        self.last_odom = -math.inf
        self.monotone = True

    def still_monotone(self, kind: str, value: object) -> bool:
        if kind == "scan":
            stamp = value.stamp  # type: ignore[attr-defined]
            self.monotone &= stamp >= self.last_scan
            self.last_scan = stamp
        elif kind == "odom":
            stamp = value[0]  # type: ignore[index]
            self.monotone &= stamp >= self.last_odom
            self.last_odom = stamp
        return self.monotone


def stamps_never_decrease(messages: list[tuple[str, object]]) -> bool:
    clocks = _MonotoneClocks()
    return all(clocks.still_monotone(kind, value) for kind, value in messages)
