"""Accuracy of an estimated occupancy grid against the true geometry of the world.

Grids follow the ROS ``OccupancyGrid`` conventions used by :mod:`fusion_slam.grid`: ``data`` is
int (height, width) with row 0 at the lowest y, values −1 (unknown) or 0…100 (occupancy
percent); ``resolution`` is the cell side in metres; ``origin`` ``(x, y, yaw)`` is the pose of
cell (0, 0)'s outer corner (``(x, y)`` means yaw 0). Any object with those three attributes
works, e.g. the simulator's true grid. A cell is *occupied* when its value exceeds
``100 · occupied_threshold`` (default 0.25, the filter's ``occ_threshold``) and *known* when
its value is ≥ 0. Cells are represented by their centres.

Definitions (tolerance ``tol``, default 0.1 m):

- **precision**: fraction of estimated occupied cells within ``tol`` of the true surface.
- **recall**: fraction of the *observable* true occupied cells that have an estimated occupied
  cell within ``tol``. A true occupied cell is observable when the estimated map has a known
  cell (free or occupied) within ``tol`` of it: walls the robot never saw are not counted as
  missed. Needs the true grid.
- **F1**: harmonic mean of precision and recall.
- **distance**: statistics (:class:`ErrorStats`, metres) of the distance from each estimated
  occupied cell to the nearest true surface; ``mean`` is the headline number.

"Distance to the true surface" comes from ``surface_distance`` when given (a callable mapping
world points (n, 2) to distances (n,) in metres, called once with all points; wrap a per-point
function as ``lambda pts: np.array([f(p) for p in pts])``), else from the true grid: the
distance between cell centres, the query point snapped to the true grid's cell containing it
(exact when both grids share resolution and cell alignment, otherwise off by at most half a
cell diagonal). Recall always uses cell centres of the two grids.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Protocol

import numpy as np

from fusion_slam.eval._distance import distance_transform
from fusion_slam.eval.statistics import ErrorStats

__all__ = ["GridLike", "MapAccuracy", "map_accuracy", "cell_centres", "world_to_cell"]

SurfaceDistance = Callable[[np.ndarray], np.ndarray]

_MAX_PADDED_CELLS = 60_000_000


class GridLike(Protocol):
    """Anything with ROS occupancy-grid attributes (see module docs)."""

    @property
    def data(self) -> np.ndarray: ...

    @property
    def resolution(self) -> float: ...

    @property
    def origin(self) -> tuple[float, ...]: ...


@dataclass(frozen=True)
class MapAccuracy:
    """Result of :func:`map_accuracy`.

    Attributes:
        precision: in [0, 1]; NaN when the estimate has no occupied cell.
        recall: in [0, 1]; ``None`` without a true grid, NaN when nothing was observable.
        f1: harmonic mean of precision and recall; ``None`` when recall is ``None``.
        distance: distance of estimated occupied cells to the true surface, metres
            (``None`` when the estimate has no occupied cell).
        tolerance: the tolerance used, metres.
        estimated_occupied: number of estimated occupied cells.
        true_occupied: number of true occupied cells (``None`` without a true grid).
        true_observable: number of those that were observable (``None`` without a true grid).
    """

    precision: float
    recall: float | None
    f1: float | None
    distance: ErrorStats | None
    tolerance: float
    estimated_occupied: int
    true_occupied: int | None
    true_observable: int | None


@dataclass(frozen=True)
class _Grid:
    data: np.ndarray
    resolution: float
    origin: tuple[float, float, float]


def _as_grid(grid: GridLike, name: str, *, allow_empty: bool = False) -> _Grid:
    try:
        data = np.asarray(grid.data)
        resolution = float(grid.resolution)
        origin = tuple(float(v) for v in grid.origin)
    except AttributeError as exc:
        raise TypeError(f"{name} needs .data, .resolution and .origin attributes: {exc}") from None
    if len(origin) == 2:
        origin = (*origin, 0.0)
    if data.ndim != 2 or (data.size == 0 and not allow_empty):
        raise ValueError(f"{name}.data must be a non-empty 2-D array, got shape {data.shape}")
    if not np.issubdtype(data.dtype, np.integer):
        raise ValueError(f"{name}.data must hold integers (-1, 0..100), got {data.dtype}")
    if not (math.isfinite(resolution) and resolution > 0):
        raise ValueError(f"{name}.resolution must be a positive number of metres, got {resolution}")
    if len(origin) != 3 or not all(math.isfinite(v) for v in origin):
        raise ValueError(f"{name}.origin must be finite (x, y[, yaw]), got {origin}")
    return _Grid(data=data, resolution=resolution, origin=origin)  # type: ignore[arg-type]


def cell_centres(grid: GridLike, rows: np.ndarray, cols: np.ndarray) -> np.ndarray:
    """World coordinates (n, 2), metres, of the centres of cells ``(rows, cols)``."""
    g = _as_grid(grid, "grid")
    local_x = (np.asarray(cols, dtype=np.float64) + 0.5) * g.resolution
    local_y = (np.asarray(rows, dtype=np.float64) + 0.5) * g.resolution
    x0, y0, yaw = g.origin
    c, s = math.cos(yaw), math.sin(yaw)
    return np.column_stack([x0 + c * local_x - s * local_y, y0 + s * local_x + c * local_y])


def world_to_cell(grid: GridLike, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Integer ``(rows, cols)`` of the cells containing world points (n, 2); may lie outside."""
    g = _as_grid(grid, "grid")
    pts = np.asarray(points, dtype=np.float64).reshape(-1, 2)
    x0, y0, yaw = g.origin
    c, s = math.cos(yaw), math.sin(yaw)
    dx, dy = pts[:, 0] - x0, pts[:, 1] - y0
    local_x = c * dx + s * dy
    local_y = -s * dx + c * dy
    cols = np.floor(local_x / g.resolution).astype(np.int64)
    rows = np.floor(local_y / g.resolution).astype(np.int64)
    return rows, cols


def _distance_to_cells(grid: _Grid, mask: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Metres from each world point (snapped to ``grid``'s cell centre) to the nearest True
    cell of ``mask`` (same shape as ``grid.data``); the grid is padded to cover the points."""
    if points.shape[0] == 0:
        return np.empty(0)
    rows, cols = world_to_cell(grid, points)
    height, width = mask.shape
    r0, r1 = min(0, int(rows.min())), max(height, int(rows.max()) + 1)
    c0, c1 = min(0, int(cols.min())), max(width, int(cols.max()) + 1)
    if (r1 - r0) * (c1 - c0) > _MAX_PADDED_CELLS:
        raise ValueError(
            "the two maps are too far apart to compare on one grid "
            f"({r1 - r0} x {c1 - c0} cells of {grid.resolution} m)"
        )
    padded = np.zeros((r1 - r0, c1 - c0), dtype=bool)
    padded[-r0 : -r0 + height, -c0 : -c0 + width] = mask
    cells = distance_transform(padded)
    return cells[rows - r0, cols - c0] * grid.resolution


def map_accuracy(
    estimate: GridLike,
    truth: GridLike | None = None,
    *,
    surface_distance: SurfaceDistance | None = None,
    tolerance: float = 0.1,
    occupied_threshold: float = 0.25,
) -> MapAccuracy:
    """Precision, recall, F1 and surface distance of an estimated map (see module docs).

    Args:
        estimate: the estimated occupancy grid.
        truth: the true occupancy grid of the world (needed for recall).
        surface_distance: exact distance to the true surface, ``(n, 2) m -> (n,) m``; used for
            precision and distance instead of the true grid when given.
        tolerance: metres (>= 0).
        occupied_threshold: occupancy probability above which a cell is occupied, in [0, 1).

    Raises:
        ValueError: neither ``truth`` nor ``surface_distance`` given, or bad inputs.
    """
    if truth is None and surface_distance is None:
        raise ValueError("map_accuracy needs the true grid, a surface_distance callable, or both")
    if not (math.isfinite(tolerance) and tolerance >= 0):
        raise ValueError(f"tolerance must be >= 0 metres, got {tolerance}")
    if not 0.0 <= occupied_threshold < 1.0:
        raise ValueError(f"occupied_threshold must be in [0, 1), got {occupied_threshold}")
    # An empty estimate (no scan had a return) is scored, as mapping nothing: no precision
    # or recall to speak of (NaN), zero occupied cells.
    est = _as_grid(estimate, "estimate", allow_empty=True)
    limit = 100.0 * occupied_threshold
    est_occupied = est.data > limit
    est_rows, est_cols = np.nonzero(est_occupied)
    est_points = cell_centres(est, est_rows, est_cols) if est.data.size else np.empty((0, 2))

    true_grid = _as_grid(truth, "truth") if truth is not None else None
    if surface_distance is not None:
        distances = np.asarray(surface_distance(est_points), dtype=np.float64)
        if distances.shape != (est_points.shape[0],):
            raise ValueError(
                f"surface_distance returned shape {distances.shape}, "
                f"expected ({est_points.shape[0]},)"
            )
        if np.any(np.isnan(distances)) or np.any(distances < 0):
            raise ValueError("surface_distance must return non-negative distances")
    else:
        assert true_grid is not None
        distances = _distance_to_cells(true_grid, true_grid.data > limit, est_points)

    slack = 1e-9 * max(est.resolution, 1.0)
    if distances.size:
        precision = float(np.mean(distances <= tolerance + slack))
        distance = ErrorStats.from_values(distances) if np.all(np.isfinite(distances)) else None
    else:
        precision, distance = math.nan, None

    recall: float | None = None
    f1: float | None = None
    true_count: int | None = None
    observable_count: int | None = None
    if true_grid is not None:
        true_rows, true_cols = np.nonzero(true_grid.data > limit)
        true_points = cell_centres(true_grid, true_rows, true_cols)
        true_count = int(true_points.shape[0])
        if est.data.size:
            to_known = _distance_to_cells(est, est.data >= 0, true_points)
            observable = to_known <= tolerance + slack
        else:
            observable = np.zeros(true_count, dtype=bool)
        observable_count = int(observable.sum())
        if observable_count:
            to_estimate = _distance_to_cells(est, est_occupied, true_points[observable])
            recall = float(np.mean(to_estimate <= tolerance + slack))
        else:
            recall = math.nan
        if precision + recall > 0:
            f1 = 2.0 * precision * recall / (precision + recall)
        else:
            f1 = math.nan if math.isnan(precision) or math.isnan(recall) else 0.0
    return MapAccuracy(
        precision=precision,
        recall=recall,
        f1=f1,
        distance=distance,
        tolerance=float(tolerance),
        estimated_occupied=int(est_points.shape[0]),
        true_occupied=true_count,
        true_observable=observable_count,
    )
