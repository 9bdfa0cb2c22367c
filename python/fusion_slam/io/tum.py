"""Trajectories in the TUM RGB-D benchmark text format (read by ``evo``).

One pose per line: ``timestamp tx ty tz qx qy qz qw`` (seconds, metres, unit quaternion with
the scalar last); ``#`` starts a comment. A planar pose ``(x, y, θ)`` is written with ``tz = 0``
and the quaternion of a rotation by θ about z.
"""

from __future__ import annotations

import math
import os

import numpy as np
from numpy.typing import ArrayLike

from fusion_slam._text import numeric_rows
from fusion_slam.geometry import wrap_angle, yaw_from_quaternion

__all__ = ["write_tum", "read_tum"]


def write_tum(path: str | os.PathLike[str], stamps: ArrayLike, poses: ArrayLike) -> None:
    """Write planar poses as a TUM trajectory.

    Args:
        path: output file.
        stamps: seconds, shape (n,); written with nanosecond precision.
        poses: shape (n, 3): x m, y m, theta rad.
    """
    stamps_arr = np.asarray(stamps, dtype=np.float64)
    poses_arr = np.asarray(poses, dtype=np.float64)
    if stamps_arr.ndim != 1:
        raise ValueError(f"stamps must have shape (n,), got {stamps_arr.shape}")
    if poses_arr.shape != (stamps_arr.size, 3):
        raise ValueError(f"poses must have shape ({stamps_arr.size}, 3), got {poses_arr.shape}")
    if not (np.all(np.isfinite(stamps_arr)) and np.all(np.isfinite(poses_arr))):
        raise ValueError("stamps and poses must be finite")
    half = 0.5 * np.asarray(wrap_angle(poses_arr[:, 2]))
    with open(path, "w", encoding="utf-8") as out:
        out.write("# timestamp tx ty tz qx qy qz qw\n")
        for t, (x, y, _), h in zip(stamps_arr, poses_arr, half, strict=True):
            out.write(f"{t:.9f} {x:.9f} {y:.9f} 0 0 0 {math.sin(h):.9f} {math.cos(h):.9f}\n")


def read_tum(
    path: str | os.PathLike[str], *, max_out_of_plane: float | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """Read a TUM trajectory as planar poses.

    The pose is projected onto the plane: x, y and the heading (yaw) are kept; z, roll and
    pitch are dropped.

    Args:
        path: the file.
        max_out_of_plane: if given, raise ``ValueError`` when ``|tz|`` (m) or the tilt of the
            rotation's z axis (rad) exceed it, i.e. when the trajectory is not planar.

    Returns:
        ``(stamps, poses)``: seconds, shape (n,); and (n, 3) x m, y m, theta rad.
    """
    stamps: list[float] = []
    rows: list[list[float]] = []
    for lineno, values in numeric_rows(path, 8, "a TUM pose (timestamp tx ty tz qx qy qz qw)"):
        if math.hypot(*values[4:8]) < 1e-9:
            raise ValueError(f"{path}:{lineno}: quaternion has zero norm")
        stamps.append(values[0])
        rows.append(values[1:])
    data = np.array(rows, dtype=np.float64).reshape(-1, 7)
    # Scaled by the largest component first, so 1e300-sized components do not overflow.
    q = data[:, 3:7] / np.abs(data[:, 3:7]).max(axis=1, keepdims=True)
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    qx, qy, qz, qw = q.T
    if max_out_of_plane is not None and data.shape[0]:
        # z component of the rotated z axis is cos(tilt).
        cos_tilt = 1.0 - 2.0 * (qx * qx + qy * qy)
        tilt = np.arccos(np.clip(cos_tilt, -1.0, 1.0))
        worst = max(float(np.abs(data[:, 2]).max()), float(tilt.max()))
        if worst > max_out_of_plane:
            raise ValueError(
                f"{path}: trajectory is not planar (|z| or tilt up to {worst:.6g} > "
                f"{max_out_of_plane})"
            )
    poses = np.column_stack([data[:, 0], data[:, 1], yaw_from_quaternion(qx, qy, qz, qw)])
    return np.array(stamps, dtype=np.float64), poses.reshape(-1, 3)
