"""Writing CARMEN logs of corrected poses."""

from __future__ import annotations

import math
import os
from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike

from fusion_slam.geometry import wrap_angle
from fusion_slam.io.records import LaserScanRecord

__all__ = ["write_carmen_corrected"]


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
    with open(path, "w", encoding="utf-8") as out:
        out.write("# corrected poses written by fusion_slam\n")
        out.write(
            "# FLASER num_readings [range_readings] x y theta odom_x odom_y odom_theta "
            "ipc_timestamp ipc_hostname logger_timestamp\n"
        )
        if any(offset):
            names = ("offset", "side_offset", "angular_offset")
            for name, value in zip(names, offset, strict=True):
                out.write(f"PARAM robot_frontlaser_{name} {value!r} {hostname} 0.0\n")
        for i in range(n):
            ranges = all_ranges[i]
            ranges = np.where(np.isfinite(ranges), ranges, 0.0)
            x, y = poses_arr[i, 0], poses_arr[i, 1]
            theta = float(wrap_angle(poses_arr[i, 2]))
            pose = f"{x:.6f} {y:.6f} {theta:.6f}"
            range_text = " ".join(f"{r:.3f}" for r in ranges.tolist())
            out.write(
                f"FLASER {ranges.size} {range_text} {pose} {pose} "
                f"{stamps_arr[i]:.6f} {hostname} {stamps_arr[i] - start:.6f}\n"
            )
