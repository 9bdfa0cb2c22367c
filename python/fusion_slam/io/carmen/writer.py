"""Writing CARMEN logs: the one set of line writers, for corrected logs and simulated ones.

Each message has one writer here, :func:`odom_line`, :func:`truepos_line`, :func:`flaser_line`
and :func:`robotlaser1_line`, with its field list (``*_FIELDS``, for a file's ``#`` comments),
and :func:`write_carmen_lines` writes a file of them. What differs between the files written
with them is a parameter: the decimals of poses and ranges, and how a no-return beam is
written. :func:`write_carmen_corrected` writes the corrected logs; ``Simulator.write_carmen``
(:mod:`fusion_slam.sim`) the simulated ones.
"""

from __future__ import annotations

import math
import os
from collections.abc import Iterable, Sequence
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike

from fusion_slam.geometry import wrap_angle
from fusion_slam.io.records import LaserScanRecord
from fusion_slam.laser import LaserSpec

__all__ = [
    "FLASER_FIELDS",
    "ODOM_FIELDS",
    "ROBOTLASER1_FIELDS",
    "TRUEPOS_FIELDS",
    "flaser_line",
    "odom_line",
    "robotlaser1_line",
    "truepos_line",
    "write_carmen_corrected",
    "write_carmen_lines",
]

_STAMP_FIELDS = "ipc_timestamp ipc_hostname logger_timestamp"

ODOM_FIELDS = f"ODOM x y theta tv rv accel {_STAMP_FIELDS}"
"""The fields of an ``ODOM`` line, as a file's ``#`` comment names them."""

TRUEPOS_FIELDS = f"TRUEPOS true_x true_y true_theta odom_x odom_y odom_theta {_STAMP_FIELDS}"
"""The fields of a ``TRUEPOS`` line."""

FLASER_FIELDS = (
    f"FLASER num_readings [range_readings] x y theta odom_x odom_y odom_theta {_STAMP_FIELDS}"
)
"""The fields of a ``FLASER`` line."""

ROBOTLASER1_FIELDS = (
    "ROBOTLASER1 laser_type start_angle fov angular_resolution max_range accuracy "
    "remission_mode num_readings [range_readings] num_remissions laser_x laser_y "
    "laser_theta robot_x robot_y robot_theta tv rv forward_safety_dist "
    f"side_safty_dist turn_axis {_STAMP_FIELDS}"
)
"""The fields of a ``ROBOTLASER1`` line (``side_safty_dist`` as CARMEN spells it)."""

Pose = tuple[float, float, float]


def _stamps(stamp: float, hostname: str, logger_stamp: float | None) -> str:
    logger = stamp if logger_stamp is None else logger_stamp
    return f"{stamp:.6f} {hostname} {logger:.6f}"


def _pose(pose: Sequence[float] | np.ndarray, decimals: int) -> str:
    x, y, theta = pose
    return f"{x:.{decimals}f} {y:.{decimals}f} {theta:.{decimals}f}"


def _ranges(ranges: np.ndarray, decimals: int, no_return: float, cap: float | None) -> str:
    # The dtype is kept (a float32 scan stays float32), so a capped value prints as before.
    values = np.where(np.isfinite(ranges), ranges, no_return)
    if cap is not None:
        values = np.minimum(values, cap)
    return " ".join(f"{r:.{decimals}f}" for r in values.tolist())


def odom_line(
    pose: Sequence[float],
    tv: float,
    rv: float,
    stamp: float,
    hostname: str,
    *,
    accel: float = 0.0,
    logger_stamp: float | None = None,
    pose_decimals: int = 6,
) -> str:
    """An ``ODOM`` line (:data:`ODOM_FIELDS`, no newline): the odometry pose (x m, y m, theta
    rad) with ``pose_decimals`` decimals, velocities and acceleration with 6, the stamps with 6
    (``logger_stamp`` defaults to ``stamp``)."""
    return (
        f"ODOM {_pose(pose, pose_decimals)} {tv:.6f} {rv:.6f} {accel:.6f} "
        f"{_stamps(stamp, hostname, logger_stamp)}"
    )


def truepos_line(
    true_pose: Sequence[float],
    odom_pose: Sequence[float],
    stamp: float,
    hostname: str,
    *,
    logger_stamp: float | None = None,
    pose_decimals: int = 6,
) -> str:
    """A ``TRUEPOS`` line (:data:`TRUEPOS_FIELDS`, no newline): the true pose and the odometry
    pose with ``pose_decimals`` decimals, the stamps with 6."""
    return (
        f"TRUEPOS {_pose(true_pose, pose_decimals)} {_pose(odom_pose, pose_decimals)} "
        f"{_stamps(stamp, hostname, logger_stamp)}"
    )


def flaser_line(
    ranges: np.ndarray,
    laser_pose: Sequence[float],
    robot_pose: Sequence[float],
    stamp: float,
    hostname: str,
    *,
    logger_stamp: float | None = None,
    pose_decimals: int = 6,
    range_decimals: int = 3,
    no_return: float = 0.0,
    cap: float | None = None,
) -> str:
    """A ``FLASER`` line (:data:`FLASER_FIELDS`, no newline) of a 1-D range array, metres.

    Non-finite ranges are written as ``no_return`` and, with ``cap``, readings above ``cap``
    as ``cap``; ranges with ``range_decimals`` decimals, both poses with ``pose_decimals``, the
    stamps with 6. FLASER has no range field, so ``no_return`` must be a value its readers
    take for no return (0.0, or at least their maximum range).
    """
    return (
        f"FLASER {ranges.size} {_ranges(ranges, range_decimals, no_return, cap)} "
        f"{_pose(laser_pose, pose_decimals)} {_pose(robot_pose, pose_decimals)} "
        f"{_stamps(stamp, hostname, logger_stamp)}"
    )


def robotlaser1_line(
    laser: LaserSpec,
    ranges: np.ndarray,
    robot_pose: Sequence[float],
    tv: float,
    rv: float,
    stamp: float,
    hostname: str,
    *,
    accuracy: float = 0.0,
    laser_type: int = 99,
    logger_stamp: float | None = None,
    pose_decimals: int = 6,
    range_decimals: int = 3,
) -> str:
    """A ``ROBOTLASER1`` line (:data:`ROBOTLASER1_FIELDS`, no newline) of ``laser``'s scan.

    The geometry fields are ``laser``'s (angles with 17 significant digits, ``max_range`` =
    ``range_max``), no remissions, zero safety distances and turn axis. Non-finite ranges and
    readings above ``range_max`` are written as ``range_max``, which readers take for no
    return. The laser pose is ``robot_pose ⊕ laser.offset``; both poses have
    ``pose_decimals`` decimals, the ranges ``range_decimals``, velocities and stamps 6.
    """
    x, y, theta = robot_pose
    ox, oy, oyaw = laser.offset
    c, s = math.cos(theta), math.sin(theta)
    laser_pose = (x + c * ox - s * oy, y + s * ox + c * oy, wrap_angle(theta + oyaw))
    fov = laser.angle_increment * (laser.count - 1)
    range_text = _ranges(ranges, range_decimals, laser.range_max, laser.range_max)
    return (
        f"ROBOTLASER1 {laser_type} {laser.angle_min:.17g} {fov:.17g} "
        f"{laser.angle_increment:.17g} {laser.range_max:g} {accuracy:g} 0 "
        f"{ranges.size} {range_text} 0 {_pose(laser_pose, pose_decimals)} "
        f"{_pose(robot_pose, pose_decimals)} {tv:.6f} {rv:.6f} 0 0 0 "
        f"{_stamps(stamp, hostname, logger_stamp)}"
    )


def write_carmen_lines(path: str | os.PathLike[str], lines: Iterable[str]) -> Path:
    """Write ``lines`` (without newlines) to a plain-text CARMEN log, UTF-8, one per line.

    Lines are written as they come: validate what they are made from first, or pass a list.
    """
    path = Path(path)
    with open(path, "w", encoding="utf-8") as out:
        for line in lines:
            out.write(line + "\n")
    return path


def write_carmen_corrected(
    path: str | os.PathLike[str],
    stamps: ArrayLike,
    poses: ArrayLike,
    scans: Sequence[LaserScanRecord] | Sequence[np.ndarray],
    *,
    hostname: str = "fusion_slam",
    laser_offset: tuple[float, float, float] = (0.0, 0.0, 0.0),
) -> None:
    """Write a CARMEN log of corrected poses: one FLASER line per scan.

    Each line carries the scan's ranges, the estimated robot pose in *both* pose triples and
    the original ipc timestamp — what the Freiburg SLAM evaluation tools read. Non-finite
    ranges are written as 0.0 (a no-return for any CARMEN reader). A non-zero
    ``laser_offset`` (the laser's pose on the robot: forward m, left m, yaw rad) is written
    as the three ``PARAM robot_frontlaser_*`` lines first, so that reading the file back
    gives the scans their mounting again.

    Args:
        path: output file (plain text).
        stamps: ipc timestamps, seconds, shape (n,); written with microsecond precision.
        poses: estimated robot poses, shape (n, 3): x m, y m, theta rad (wrapped on output).
        scans: n scan records (their ``ranges`` are written) or n range arrays, metres.
        hostname: the hostname field.
        laser_offset: the laser's mounting pose on the robot.
    """
    stamps_arr = np.asarray(stamps, dtype=np.float64)
    poses_arr = np.asarray(poses, dtype=np.float64)
    if stamps_arr.ndim != 1:
        raise ValueError(f"stamps must have shape (n,), got {stamps_arr.shape}")
    n = stamps_arr.size
    if poses_arr.shape != (n, 3):
        raise ValueError(
            f"poses must have shape ({n}, 3) to match the stamps, got {poses_arr.shape}"
        )
    if len(scans) != n:
        raise ValueError(f"need one scan per stamp: {n} stamps, {len(scans)} scans")
    if not np.all(np.isfinite(poses_arr)) or not np.all(np.isfinite(stamps_arr)):
        raise ValueError("poses and stamps must be finite")
    if not hostname or any(c.isspace() for c in hostname):
        raise ValueError(f"hostname must be one non-empty word, got {hostname!r}")
    offset = tuple(float(v) for v in laser_offset)
    if len(offset) != 3 or not all(math.isfinite(v) for v in offset):
        raise ValueError(f"laser_offset must be 3 finite numbers, got {laser_offset!r}")
    all_ranges = [
        np.asarray(scan.ranges if isinstance(scan, LaserScanRecord) else scan, dtype=np.float64)
        for scan in scans
    ]
    for i, ranges in enumerate(all_ranges):
        if ranges.ndim != 1 or ranges.size == 0:
            raise ValueError(f"scan {i}: ranges must be 1-D and non-empty, got {ranges.shape}")
        if ranges.size != all_ranges[0].size:
            raise ValueError(
                f"scan {i} has {ranges.size} ranges and scan 0 {all_ranges[0].size}: one laser "
                "gives one beam count"
            )
    start = stamps_arr[0] if n else 0.0

    def lines() -> Iterable[str]:
        yield "# corrected poses written by fusion_slam"
        yield f"# {FLASER_FIELDS}"
        if any(offset):
            names = ("offset", "side_offset", "angular_offset")
            for name, value in zip(names, offset, strict=True):
                yield f"PARAM robot_frontlaser_{name} {value!r} {hostname} 0.0"
        for i in range(n):
            pose = (poses_arr[i, 0], poses_arr[i, 1], float(wrap_angle(poses_arr[i, 2])))
            yield flaser_line(
                all_ranges[i],
                pose,
                pose,
                stamps_arr[i],
                hostname,
                logger_stamp=stamps_arr[i] - start,
                pose_decimals=6,
                range_decimals=3,
                no_return=0.0,
            )

    write_carmen_lines(path, lines())
