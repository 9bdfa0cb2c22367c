"""The relations metric of Kümmerle et al. 2009, "On measuring the accuracy of SLAM algorithms".

A relation ``(t1, t2, x, y, yaw)`` is the true pose at ``t2`` expressed in the frame of the true
pose at ``t1`` (``P(t1)⁻¹ · P(t2)``), with ``t1``, ``t2`` ipc timestamps of laser scans. To
score an estimated trajectory (one pose per scan):

1. For ``t1`` and for ``t2`` take the scan whose stamp is nearest (ties go to the earlier stamp;
   the scan stamps need not be sorted). If that scan is more than ``max_time_offset`` (0.1 s)
   away, move its estimated pose by the odometry increment from the scan's stamp to the
   relation's time: ``P̂(t) = P̂(scan) ⊕ (O(scan)⁻¹ ⊕ O(t))`` with ``O`` the odometry linearly
   interpolated (so an odometry source is needed then).
2. The estimated relation ``P̂(t1)⁻¹ ⊕ P̂(t2)`` minus the true one, component by component
   (angle wrapped): ``Δx, Δy, Δyaw``.
3. Translational error ``sqrt(Δx² + Δy²)`` (m), rotational error ``|Δyaw|`` (rad), summarised
   by mean, sample std (N−1), min, max and count, for the errors and for their squares.

Relation files for the Intel Research Lab and ACES logs are from the Freiburg SLAM evaluation
pages (CC-BY 3.0).
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from fusion_slam._text import numeric_rows
from fusion_slam.eval.statistics import ErrorStats
from fusion_slam.geometry import compose, interpolate_poses, relative, wrap_angle

__all__ = [
    "LOCAL_GAP_S",
    "REVISIT_GAP_S",
    "Relations",
    "RelationsResult",
    "read_relations",
    "evaluate_relations",
    "nearest_index",
]

LOCAL_GAP_S = 5.0
"""Relations whose times are less than this apart (seconds) measure local accuracy: the
motion over a few scans."""
REVISIT_GAP_S = 60.0
"""Relations at least this far apart (seconds) join a place to a later visit of it: they
measure whether the loops were closed."""


@dataclass(frozen=True)
class Relations:
    """Ground-truth relations.

    Attributes:
        t1: first timestamps, seconds, shape (n,).
        t2: second timestamps, seconds, shape (n,).
        poses: the true pose at ``t2`` in the frame of the pose at ``t1``, shape (n, 3):
            x m, y m, yaw rad.
    """

    t1: np.ndarray
    t2: np.ndarray
    poses: np.ndarray

    def __len__(self) -> int:
        return int(self.t1.size)


def read_relations(path: str | os.PathLike[str]) -> Relations:
    """Read a relations file: lines ``t1 t2 x y z roll pitch yaw``; ``#`` comments and blank
    lines ignored. z, roll and pitch must be 0 (a 2D relation); otherwise ``ValueError``."""
    t1: list[float] = []
    t2: list[float] = []
    poses: list[tuple[float, float, float]] = []
    for lineno, values in numeric_rows(path, 8, "a relation (t1 t2 x y z roll pitch yaw)"):
        if any(abs(v) > 1e-9 for v in values[4:7]):
            raise ValueError(f"{path}:{lineno}: z, roll and pitch must be 0 for a 2D relation")
        t1.append(values[0])
        t2.append(values[1])
        poses.append((values[2], values[3], values[7]))
    if not t1:
        raise ValueError(f"{path}: no relations found")
    return Relations(
        t1=np.array(t1), t2=np.array(t2), poses=np.array(poses, dtype=np.float64).reshape(-1, 3)
    )


@dataclass(frozen=True)
class RelationsResult:
    """Errors of an estimated trajectory on a set of relations.

    Attributes:
        translational: absolute translational error, metres.
        translational_squared: squared translational error, m².
        rotational: absolute rotational error, radians.
        rotational_squared: squared rotational error, rad².
        errors: per relation ``Δx`` m, ``Δy`` m, ``Δyaw`` rad (wrapped), shape (n, 3).
        time_offsets: per relation, seconds from ``t1`` and ``t2`` to the scans used, (n, 2).
        time_gaps: per relation, ``|t2 − t1|``, seconds, (n,).
    """

    translational: ErrorStats
    translational_squared: ErrorStats
    rotational: ErrorStats
    rotational_squared: ErrorStats
    errors: np.ndarray
    time_offsets: np.ndarray
    time_gaps: np.ndarray

    @property
    def rotational_deg(self) -> ErrorStats:
        """Absolute rotational error in degrees."""
        return self.rotational.scaled(180.0 / math.pi)

    @property
    def rotational_squared_deg(self) -> ErrorStats:
        """Squared rotational error in deg² (the squares of the errors in degrees)."""
        return self.rotational_squared.scaled((180.0 / math.pi) ** 2)

    def translational_within(
        self, min_gap: float = 0.0, max_gap: float = math.inf
    ) -> ErrorStats | None:
        """Translational error (m) of the relations whose times are ``min_gap`` to
        ``max_gap`` seconds apart (``min_gap <= |t2 − t1| < max_gap``); ``None`` if there are
        none.

        On a log, relations under :data:`LOCAL_GAP_S` measure the local accuracy and those
        from :data:`REVISIT_GAP_S` on the loop closures; the mean over all relations mixes
        the two in the proportion the relations file has them.
        """
        if not min_gap < max_gap:
            raise ValueError(f"min_gap must be below max_gap, got {min_gap} and {max_gap}")
        chosen = (self.time_gaps >= min_gap) & (self.time_gaps < max_gap)
        if not np.any(chosen):
            return None
        return ErrorStats.from_values(np.hypot(self.errors[chosen, 0], self.errors[chosen, 1]))

    def summary(self) -> str:
        """One line: translational mean ± std (m), rotational mean ± std (deg), count."""
        t, r = self.translational, self.rotational_deg
        return (
            f"trans {t.mean:.6f} ± {t.std:.6f} m (max {t.max:.6f}), "
            f"rot {r.mean:.6f} ± {r.std:.6f} deg (max {r.max:.6f}), N = {t.count}"
        )


def nearest_index(sorted_stamps: np.ndarray, query: np.ndarray) -> np.ndarray:
    """Index into ``sorted_stamps`` of the nearest stamp to each query (ties: the earlier)."""
    right = np.clip(np.searchsorted(sorted_stamps, query, side="left"), 1, sorted_stamps.size - 1)
    left = right - 1
    take_left = np.abs(query - sorted_stamps[left]) <= np.abs(sorted_stamps[right] - query)
    return np.where(take_left, left, right)


def evaluate_relations(
    relations: Relations,
    stamps: ArrayLike,
    poses: ArrayLike,
    *,
    odometry: ArrayLike | None = None,
    max_time_offset: float = 0.1,
) -> RelationsResult:
    """Score estimated poses against ground-truth relations (see the module docs).

    Args:
        relations: from :func:`read_relations`.
        stamps: the estimate's timestamps (the scans' ipc stamps), seconds, shape (n,); any
            order.
        poses: estimated robot poses at ``stamps``, shape (n, 3): x m, y m, theta rad.
        odometry: shape (m, 4), stamp s, x m, y m, theta rad (e.g. ``CarmenLog.odometry`` or
            the scans' own stamps and odometry); only needed when a relation's time is more
            than ``max_time_offset`` from every stamp. Sorted by stamp (stably) before use.
            For CARMEN logs prefer the scans' own odometry,
            ``np.column_stack([log.scan_stamps(), log.scan_odometry()])``: intel's ODOM lines
            carry the same timestamp jitter as its scans.
        max_time_offset: seconds; beyond it the odometry increment is applied.

    Raises:
        ValueError: shapes disagree, no stamps, or odometry is needed but missing.
    """
    stamps = np.asarray(stamps, dtype=np.float64)
    poses = np.asarray(poses, dtype=np.float64)
    if stamps.ndim != 1 or stamps.size == 0:
        raise ValueError(f"stamps must have shape (n,) with n >= 1, got {stamps.shape}")
    if poses.shape != (stamps.size, 3):
        raise ValueError(f"poses must have shape ({stamps.size}, 3), got {poses.shape}")
    if not (np.all(np.isfinite(stamps)) and np.all(np.isfinite(poses))):
        raise ValueError("stamps and poses must be finite")
    if not max_time_offset >= 0:
        raise ValueError(f"max_time_offset must be >= 0 seconds, got {max_time_offset}")

    order = np.argsort(stamps, kind="stable")
    sorted_stamps = stamps[order]
    if sorted_stamps.size == 1:
        sorted_stamps = np.repeat(sorted_stamps, 2)
        order = np.repeat(order, 2)

    estimated = []
    offsets = []
    for times in (relations.t1, relations.t2):
        index = order[nearest_index(sorted_stamps, times)]
        pose = poses[index]
        offset = times - stamps[index]
        far = np.abs(offset) > max_time_offset
        if np.any(far):
            if odometry is None:
                raise ValueError(
                    f"{int(far.sum())} relation time(s) are more than {max_time_offset} s from "
                    "every stamp (first at t = "
                    f"{times[far][0]:.6f}); pass odometry= to move them by the odometry increment"
                )
            pose = pose.copy()
            pose[far] = _moved_by_odometry(odometry, stamps[index[far]], times[far], pose[far])
        estimated.append(pose)
        offsets.append(offset)

    estimated_relation = relative(estimated[0], estimated[1])
    errors = estimated_relation - relations.poses
    errors[:, 2] = wrap_angle(errors[:, 2])
    translational = np.hypot(errors[:, 0], errors[:, 1])
    rotational = np.abs(errors[:, 2])
    return RelationsResult(
        translational=ErrorStats.from_values(translational),
        translational_squared=ErrorStats.from_values(translational**2),
        rotational=ErrorStats.from_values(rotational),
        rotational_squared=ErrorStats.from_values(rotational**2),
        errors=errors,
        time_offsets=np.stack(offsets, axis=1),
        time_gaps=np.abs(relations.t2 - relations.t1),
    )


def _moved_by_odometry(
    odometry: ArrayLike, scan_times: np.ndarray, times: np.ndarray, poses: np.ndarray
) -> np.ndarray:
    odo = np.asarray(odometry, dtype=np.float64)
    if odo.ndim != 2 or odo.shape[1] != 4 or odo.shape[0] == 0:
        raise ValueError(f"odometry must have shape (m, 4) (stamp, x, y, theta), got {odo.shape}")
    odo = odo[np.argsort(odo[:, 0], kind="stable")]
    at_scan = interpolate_poses(odo[:, 0], odo[:, 1:4], scan_times)
    at_time = interpolate_poses(odo[:, 0], odo[:, 1:4], times)
    return compose(poses, relative(at_scan, at_time))
