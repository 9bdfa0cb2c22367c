"""SE(2) pose helpers shared by the I/O, evaluation, simulator and pipeline modules, below all
of them (none of them owns it).

Poses are ``(x, y, theta)``: metres, metres, radians. Every function accepts a single pose of
shape ``(3,)`` or a stack of shape ``(n, 3)`` and broadcasts. This is the one place angles are
wrapped.
"""

from __future__ import annotations

from typing import overload

import numpy as np

__all__ = [
    "wrap_angle",
    "compose",
    "inverse",
    "relative",
    "yaw_from_quaternion",
    "interpolate_poses",
]


@overload
def wrap_angle(angle: float) -> float: ...
@overload
def wrap_angle(angle: np.ndarray) -> np.ndarray: ...
def wrap_angle(angle: np.ndarray | float) -> np.ndarray | float:
    """Wrap angles (radians) into ``(-pi, pi]``, as the Rust core does. Scalars in, scalar
    out. The package's one angle wrap in Python."""
    turns = np.mod(np.pi - np.asarray(angle, dtype=np.float64), 2.0 * np.pi)
    # np.mod rounds a value a few ulps under 0 (an angle just above pi) up to exactly 2 pi
    wrapped = np.pi - np.where(turns >= 2.0 * np.pi, 0.0, turns)
    if np.ndim(wrapped) == 0:
        return float(wrapped)
    return wrapped


def _as_poses(poses: np.ndarray, name: str) -> np.ndarray:
    arr = np.asarray(poses, dtype=np.float64)
    if arr.shape[-1:] != (3,):
        raise ValueError(
            f"{name} must have shape (3,) or (n, 3) (x m, y m, theta rad), got {arr.shape}"
        )
    return arr


def compose(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``a ⊕ b``: pose ``b`` (expressed in frame ``a``) expressed in the frame ``a`` lives in."""
    a = _as_poses(a, "a")
    b = _as_poses(b, "b")
    c, s = np.cos(a[..., 2]), np.sin(a[..., 2])
    x = a[..., 0] + c * b[..., 0] - s * b[..., 1]
    y = a[..., 1] + s * b[..., 0] + c * b[..., 1]
    return np.stack([x, y, wrap_angle(a[..., 2] + b[..., 2])], axis=-1)


def inverse(a: np.ndarray) -> np.ndarray:
    """``a⁻¹``, so that ``compose(a, inverse(a))`` is the identity."""
    a = _as_poses(a, "a")
    c, s = np.cos(a[..., 2]), np.sin(a[..., 2])
    x = -(c * a[..., 0] + s * a[..., 1])
    y = s * a[..., 0] - c * a[..., 1]
    return np.stack([x, y, wrap_angle(-a[..., 2])], axis=-1)


def relative(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``a⁻¹ ⊕ b``: pose ``b`` expressed in the frame of pose ``a``."""
    a = _as_poses(a, "a")
    b = _as_poses(b, "b")
    c, s = np.cos(a[..., 2]), np.sin(a[..., 2])
    dx = b[..., 0] - a[..., 0]
    dy = b[..., 1] - a[..., 1]
    return np.stack([c * dx + s * dy, -s * dx + c * dy, wrap_angle(b[..., 2] - a[..., 2])], axis=-1)


def yaw_from_quaternion(
    qx: np.ndarray | float, qy: np.ndarray | float, qz: np.ndarray | float, qw: np.ndarray | float
) -> np.ndarray | float:
    """Heading (rotation about z, radians) of a unit quaternion (ZYX Euler yaw)."""
    qx, qy, qz, qw = (np.asarray(q, dtype=np.float64) for q in (qx, qy, qz, qw))
    yaw = np.arctan2(2.0 * (qw * qz + qx * qy), 1.0 - 2.0 * (qy * qy + qz * qz))
    return wrap_angle(yaw)


def interpolate_poses(stamps: np.ndarray, poses: np.ndarray, query: np.ndarray) -> np.ndarray:
    """Poses at times ``query`` (seconds) by linear interpolation of x, y and the wrapped angle.

    ``stamps`` (seconds, shape (n,)) must be non-decreasing. Query times outside
    ``[stamps[0], stamps[-1]]`` get the first/last pose (no extrapolation).
    """
    stamps = np.asarray(stamps, dtype=np.float64)
    poses = _as_poses(poses, "poses")
    query = np.asarray(query, dtype=np.float64)
    if stamps.ndim != 1 or poses.shape != (stamps.size, 3) or stamps.size == 0:
        raise ValueError(
            f"need stamps (n,) and poses (n, 3) with n >= 1, got {stamps.shape} and {poses.shape}"
        )
    if np.any(np.diff(stamps) < 0):
        raise ValueError("interpolate_poses: stamps must be non-decreasing")
    if stamps.size == 1:
        return np.broadcast_to(poses[0], query.shape + (3,)).copy()
    hi = np.clip(np.searchsorted(stamps, query, side="right"), 1, stamps.size - 1)
    lo = hi - 1
    span = stamps[hi] - stamps[lo]
    with np.errstate(invalid="ignore", divide="ignore"):
        f = np.where(span > 0, (query - stamps[lo]) / np.where(span > 0, span, 1.0), 0.0)
    f = np.clip(f, 0.0, 1.0)
    out = np.empty(query.shape + (3,), dtype=np.float64)
    out[..., :2] = poses[lo, :2] + f[..., None] * (poses[hi, :2] - poses[lo, :2])
    dtheta = wrap_angle(poses[hi, 2] - poses[lo, 2])
    out[..., 2] = wrap_angle(poses[lo, 2] + f * dtheta)
    return out
