"""Scores of a run against whatever ground truth there is: relations, ATE/RPE, map accuracy.

- **Relations** (Kümmerle et al. 2009): only the relations whose two times lie within the
  trajectory's time span (± ``RELATIONS_MARGIN_S``) are scored, so an excerpt of a log can be
  scored against the full log's relations; the others are counted as dropped.
- **ATE** against the true pose of every scan, without alignment unless asked: the filter starts
  at the true initial pose, so the frames agree. RMSE is the headline number.
- **RPE** over segments of ``RPE_DELTA_M`` metres of true path (``None`` if the run is shorter).
- **Map accuracy** (simulator): precision/recall/F1 within ``MAP_TOLERANCE_M`` and the mean
  distance of the estimated occupied cells to the true surface.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from fusion_slam.eval import (
    MapAccuracy,
    Relations,
    RelationsResult,
    TrajectoryError,
    absolute_trajectory_error,
    evaluate_relations,
    map_accuracy,
    relative_pose_error,
)
from fusion_slam.geometry import compose, relative
from fusion_slam.grid import OccupancyGrid
from fusion_slam.pipeline.errors import InputError

__all__ = [
    "TrajectoryMetrics",
    "RELATIONS_MARGIN_S",
    "RPE_DELTA_M",
    "MAP_TOLERANCE_M",
    "relations_within",
    "overlapping_relations",
    "evaluate_trajectory",
    "evaluate_map",
    "odometry_from",
]

RELATIONS_MARGIN_S = 0.1
"""Seconds a relation's time may lie outside the trajectory's time span and still be scored."""
RPE_DELTA_M = 1.0
"""RPE segment length, metres of true path."""
MAP_TOLERANCE_M = 0.1
"""Map accuracy tolerance, metres."""


@dataclass(frozen=True)
class TrajectoryMetrics:
    """Trajectory scores; a field is ``None`` when its ground truth was not given.

    Attributes:
        relations: the relations metric on the relations in the trajectory's time span.
        relations_used: how many relations were scored.
        relations_total: how many the relations file holds.
        ate: absolute trajectory error against the true poses (metres / radians).
        rpe: relative pose error over ``RPE_DELTA_M`` m segments (``None`` if too short).
        aligned: whether the ATE was computed after an SE(2) alignment.
    """

    relations: RelationsResult | None = None
    relations_used: int = 0
    relations_total: int = 0
    ate: TrajectoryError | None = None
    rpe: TrajectoryError | None = None
    aligned: bool = False

    @property
    def empty(self) -> bool:
        """True when nothing was scored."""
        return self.relations is None and self.ate is None


def relations_within(
    relations: Relations, stamps: ArrayLike, margin: float = RELATIONS_MARGIN_S
) -> Relations:
    """The relations whose ``t1`` and ``t2`` both lie in ``[min(stamps) − margin,
    max(stamps) + margin]`` (seconds)."""
    s = np.asarray(stamps, dtype=np.float64)
    lo, hi = float(s.min()) - margin, float(s.max()) + margin
    keep = (relations.t1 >= lo) & (relations.t1 <= hi) & (relations.t2 >= lo) & (relations.t2 <= hi)
    return Relations(t1=relations.t1[keep], t2=relations.t2[keep], poses=relations.poses[keep])


def overlapping_relations(relations: Relations, stamps: ArrayLike) -> Relations:
    """:func:`relations_within`, raising :class:`InputError` when no relation is left (the
    relations belong to another log)."""
    inside = relations_within(relations, stamps)
    if len(inside) == 0:
        s = np.asarray(stamps, dtype=np.float64)
        raise InputError(
            f"none of the {len(relations)} relations lies within the trajectory's time span "
            f"({s.min():.3f} … {s.max():.3f} s): relations of another log?"
        )
    return inside


def odometry_from(start: ArrayLike, odometry: ArrayLike) -> np.ndarray:
    """Odometry poses (n, 3) re-expressed so that the first one is ``start`` (x m, y m,
    theta rad): the raw-odometry trajectory in the map frame, for comparison."""
    odo = np.asarray(odometry, dtype=np.float64).reshape(-1, 3)
    return compose(np.asarray(start, dtype=np.float64), relative(odo[0], odo))


def evaluate_trajectory(
    stamps: ArrayLike,
    poses: ArrayLike,
    *,
    relations: Relations | None = None,
    odometry: ArrayLike | None = None,
    truth: ArrayLike | None = None,
    truth_stamps: ArrayLike | None = None,
    align: bool = False,
) -> TrajectoryMetrics:
    """Score an estimated trajectory.

    Args:
        stamps: the poses' stamps (seconds, as recorded: the relations refer to them), (n,).
        poses: estimated poses, (n, 3): x m, y m, theta rad.
        relations: ground-truth relations, or ``None``.
        odometry: (m, 4) stamp, x, y, theta used to move a pose by the odometry increment when
            a relation's time is more than 0.1 s from every stamp; ``None`` to forbid that.
        truth: true poses, (n, 3) paired by index, or (k, 3) paired by stamp with
            ``truth_stamps``.
        truth_stamps: seconds, (k,), or ``None`` to pair by index.
        align: align the estimate to the truth (SE(2), least squares) before the ATE.

    Raises:
        InputError: the ground truth does not fit the trajectory.
    """
    stamps_arr = np.asarray(stamps, dtype=np.float64)
    poses_arr = np.asarray(poses, dtype=np.float64)
    used = total = 0
    relations_result = None
    if relations is not None:
        total = len(relations)
        inside = overlapping_relations(relations, stamps_arr)
        used = len(inside)
        try:
            relations_result = evaluate_relations(inside, stamps_arr, poses_arr, odometry=odometry)
        except ValueError as exc:
            raise InputError(f"relations metric: {exc}") from None
    ate = rpe = None
    if truth is not None:
        est_stamps = stamps_arr if truth_stamps is not None else None
        try:
            ate = absolute_trajectory_error(
                poses_arr,
                truth,
                align=align,
                estimate_stamps=est_stamps,
                reference_stamps=truth_stamps,
            )
        except ValueError as exc:
            raise InputError(f"trajectory error: {exc}") from None
        try:
            rpe = relative_pose_error(
                poses_arr,
                truth,
                delta=RPE_DELTA_M,
                unit="metres",
                estimate_stamps=est_stamps,
                reference_stamps=truth_stamps,
            )
        except ValueError:
            rpe = None  # shorter than one segment
    return TrajectoryMetrics(
        relations=relations_result,
        relations_used=used,
        relations_total=total,
        ate=ate,
        rpe=rpe,
        aligned=align and ate is not None,
    )


def evaluate_map(
    grid: OccupancyGrid,
    *,
    true_grid: OccupancyGrid | None = None,
    surface_distance: Callable[[np.ndarray], np.ndarray] | None = None,
    occupied_threshold: float = 0.25,
) -> MapAccuracy | None:
    """Map accuracy within ``MAP_TOLERANCE_M`` (see :func:`fusion_slam.eval.map_accuracy`), or
    ``None`` without any true geometry."""
    if true_grid is None and surface_distance is None:
        return None
    return map_accuracy(
        grid,
        true_grid,
        surface_distance=surface_distance,
        tolerance=MAP_TOLERANCE_M,
        occupied_threshold=occupied_threshold,
    )
