"""Trajectory errors against a reference: ATE and RPE for planar poses.

Poses are arrays of shape (n, 3): x metres, y metres, theta radians.

- **ATE** (absolute trajectory error): the position error ``|p̂_i − p_i|`` of every associated
  pose pair, summarised (RMSE is the usual headline number). No alignment by default: the runs
  of this project start at the true pose, so the raw frames are comparable. With
  ``align=True`` the estimate is first moved by the SE(2) transform minimising the squared
  position error (closed-form 2D Kabsch/Umeyama without scale).
- **RPE** (relative pose error, Sturm et al. 2012): for pose pairs ``(i, j)`` a fixed distance
  apart (``delta`` frames, or the first ``j`` at least ``delta`` metres along the reference
  path from ``i``), the error transform ``E = (Q_i⁻¹ Q_j)⁻¹ (P̂_i⁻¹ P̂_j)``; translational
  error ``|t(E)|`` (m), rotational error ``|θ(E)|`` (rad). Independent of any global alignment.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike

from fusion_slam.eval.statistics import ErrorStats
from fusion_slam.geometry import compose, relative, wrap_angle

__all__ = [
    "TrajectoryError",
    "associate",
    "align_se2",
    "absolute_trajectory_error",
    "relative_pose_error",
]

_PATH_TOLERANCE_M = 1e-6
"""How much shorter than ``delta`` (metres) an RPE segment may be: rounding, not motion."""


@dataclass(frozen=True)
class TrajectoryError:
    """Errors of an estimated trajectory.

    Attributes:
        translational: position errors, metres.
        rotational: heading errors, radians.
        pairs: the (estimate index, reference index) pairs compared, shape (n, 2); for RPE the
            start indices ``i`` of the segments.
        alignment: the SE(2) transform (x m, y m, theta rad) applied to the estimate, or
            ``None`` when not aligned.
    """

    translational: ErrorStats
    rotational: ErrorStats
    pairs: np.ndarray
    alignment: tuple[float, float, float] | None = None

    @property
    def rmse(self) -> float:
        """Translational RMSE, metres."""
        return self.translational.rmse


def _check_poses(poses: ArrayLike, name: str) -> np.ndarray:
    arr = np.asarray(poses, dtype=np.float64)
    if arr.ndim != 2 or arr.shape[1] != 3 or arr.shape[0] == 0:
        raise ValueError(f"{name} must have shape (n, 3) with n >= 1, got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be finite")
    return arr


def _check_stamps(stamps: ArrayLike, n: int, name: str) -> np.ndarray:
    arr = np.asarray(stamps, dtype=np.float64)
    if arr.shape != (n,):
        raise ValueError(f"{name} must have shape ({n},) to match the poses, got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be finite")
    return arr


def associate(
    stamps_a: ArrayLike, stamps_b: ArrayLike, *, max_difference: float = 0.01
) -> np.ndarray:
    """Pair timestamps of two trajectories by nearest stamp.

    Each stamp of ``a`` is paired with the nearest stamp of ``b`` if they are at most
    ``max_difference`` seconds apart; a stamp of ``b`` is used at most once (the closest
    claimant wins). Returns index pairs ``(i_a, i_b)``, shape (k, 2), sorted by ``i_a``.
    """
    a = np.asarray(stamps_a, dtype=np.float64).ravel()
    b = np.asarray(stamps_b, dtype=np.float64).ravel()
    if not max_difference >= 0:
        raise ValueError(f"max_difference must be >= 0 seconds, got {max_difference}")
    if a.size == 0 or b.size == 0:
        return np.empty((0, 2), dtype=np.int64)
    order = np.argsort(b, kind="stable")
    sb = b[order]
    right = np.clip(np.searchsorted(sb, a), 0, sb.size - 1)
    left = np.clip(right - 1, 0, sb.size - 1)
    nearest = np.where(np.abs(a - sb[left]) <= np.abs(a - sb[right]), left, right)
    diff = np.abs(a - sb[nearest])
    candidates = np.flatnonzero(diff <= max_difference)
    candidates = candidates[np.argsort(diff[candidates], kind="stable")]
    used: set[int] = set()
    pairs = []
    for i in candidates.tolist():
        j = int(order[nearest[i]])
        if j not in used:
            used.add(j)
            pairs.append((i, j))
    pairs.sort()
    return np.array(pairs, dtype=np.int64).reshape(-1, 2)


def align_se2(source: ArrayLike, target: ArrayLike) -> tuple[float, float, float]:
    """The SE(2) transform ``T`` minimising ``Σ |T·source_i − target_i|²`` over positions.

    Args:
        source, target: positions, shape (n, 2) or poses (n, 3) (only x, y used), metres.

    Returns:
        ``(x, y, theta)`` (m, m, rad): apply with ``compose(T, pose)``.
    """
    s = np.asarray(source, dtype=np.float64)[:, :2]
    t = np.asarray(target, dtype=np.float64)[:, :2]
    if s.shape != t.shape or s.shape[0] == 0:
        raise ValueError(
            f"source and target must be matching (n, 2) arrays, got {s.shape}, {t.shape}"
        )
    sc = s - s.mean(axis=0)
    tc = t - t.mean(axis=0)
    cross = float(np.sum(sc[:, 0] * tc[:, 1] - sc[:, 1] * tc[:, 0]))
    dot = float(np.sum(sc[:, 0] * tc[:, 0] + sc[:, 1] * tc[:, 1]))
    theta = math.atan2(cross, dot) if (cross or dot) else 0.0
    c, si = math.cos(theta), math.sin(theta)
    ms, mt = s.mean(axis=0), t.mean(axis=0)
    x = mt[0] - (c * ms[0] - si * ms[1])
    y = mt[1] - (si * ms[0] + c * ms[1])
    return (float(x), float(y), float(theta))


def _paired(
    estimate: ArrayLike,
    reference: ArrayLike,
    estimate_stamps: ArrayLike | None,
    reference_stamps: ArrayLike | None,
    max_time_difference: float,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    est = _check_poses(estimate, "estimate")
    ref = _check_poses(reference, "reference")
    if (estimate_stamps is None) != (reference_stamps is None):
        raise ValueError("give both estimate_stamps and reference_stamps, or neither")
    if estimate_stamps is None:
        if est.shape != ref.shape:
            raise ValueError(
                f"without stamps the trajectories are paired by index and must have the same "
                f"length, got {est.shape[0]} and {ref.shape[0]}"
            )
        pairs = np.column_stack([np.arange(est.shape[0]), np.arange(est.shape[0])])
    else:
        assert reference_stamps is not None
        es = _check_stamps(estimate_stamps, est.shape[0], "estimate_stamps")
        rs = _check_stamps(reference_stamps, ref.shape[0], "reference_stamps")
        pairs = associate(es, rs, max_difference=max_time_difference)
        if pairs.shape[0] == 0:
            raise ValueError(
                f"no estimate stamp is within {max_time_difference} s of a reference stamp"
            )
    return est[pairs[:, 0]], ref[pairs[:, 1]], pairs


def absolute_trajectory_error(
    estimate: ArrayLike,
    reference: ArrayLike,
    *,
    estimate_stamps: ArrayLike | None = None,
    reference_stamps: ArrayLike | None = None,
    max_time_difference: float = 0.01,
    align: bool = False,
) -> TrajectoryError:
    """ATE of ``estimate`` against ``reference`` (see module docs).

    Args:
        estimate, reference: poses (n, 3) and (m, 3).
        estimate_stamps, reference_stamps: seconds; when given, poses are paired with
            :func:`associate` (``max_time_difference`` s); when omitted, by index (n == m).
        align: first move the estimate by the least-squares SE(2) alignment.
    """
    est, ref, pairs = _paired(
        estimate, reference, estimate_stamps, reference_stamps, max_time_difference
    )
    alignment = None
    if align:
        alignment = align_se2(est, ref)
        est = compose(np.array(alignment), est)
    position = np.hypot(est[:, 0] - ref[:, 0], est[:, 1] - ref[:, 1])
    heading = np.abs(wrap_angle(est[:, 2] - ref[:, 2]))
    return TrajectoryError(
        translational=ErrorStats.from_values(position),
        rotational=ErrorStats.from_values(heading),
        pairs=pairs,
        alignment=alignment,
    )


def relative_pose_error(
    estimate: ArrayLike,
    reference: ArrayLike,
    *,
    delta: float = 1,
    unit: Literal["frames", "metres"] = "frames",
    estimate_stamps: ArrayLike | None = None,
    reference_stamps: ArrayLike | None = None,
    max_time_difference: float = 0.01,
) -> TrajectoryError:
    """RPE of ``estimate`` against ``reference`` over segments of length ``delta``.

    Args:
        estimate, reference, estimate_stamps, reference_stamps, max_time_difference: as for
            :func:`absolute_trajectory_error`; segments are taken over the associated pairs.
        delta: segment length: a whole number of frames (``unit="frames"``) or metres along
            the reference path (``unit="metres"``, the segment from ``i`` ends at the first
            ``j`` with path length ≥ ``delta``, to a micrometre; ``delta`` must exceed
            that micrometre).

    Raises:
        ValueError: bad ``delta``/``unit``, or the trajectory is too short for one segment.
    """
    est, ref, pairs = _paired(
        estimate, reference, estimate_stamps, reference_stamps, max_time_difference
    )
    n = est.shape[0]
    if unit == "frames":
        if delta != int(delta) or delta < 1:
            raise ValueError(f"delta in frames must be a whole number >= 1, got {delta}")
        start = np.arange(n - int(delta))
        end = start + int(delta)
    elif unit == "metres":
        if not (math.isfinite(delta) and delta > _PATH_TOLERANCE_M):
            # at or under the tolerance a segment could end at or before its own start
            raise ValueError(
                f"delta in metres must be more than {_PATH_TOLERANCE_M:g} m (the path length "
                f"tolerance), got {delta}"
            )
        path = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(ref[:, :2], axis=0).T))])
        # A segment ends at the first pose at least `delta` along, to a micrometre: at a
        # steady speed an end often lies at exactly `delta`, and a tighter tolerance let the
        # 1e-9 m rounding of a TUM file move it by one pose (1 % of the RPE, measured).
        end = np.searchsorted(path, path + delta - _PATH_TOLERANCE_M, side="left")
        start = np.flatnonzero(end < n)
        end = end[start]
    else:
        raise ValueError(f"unit must be 'frames' or 'metres', got {unit!r}")
    if start.size == 0:
        raise ValueError(f"trajectory of {n} poses is too short for one segment of {delta} {unit}")
    true_motion = relative(ref[start], ref[end])
    est_motion = relative(est[start], est[end])
    error = relative(true_motion, est_motion)
    return TrajectoryError(
        translational=ErrorStats.from_values(np.hypot(error[:, 0], error[:, 1])),
        rotational=ErrorStats.from_values(np.abs(error[:, 2])),
        pairs=pairs[start],
    )
