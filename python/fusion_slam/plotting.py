"""Map figures: an occupancy grid with trajectories drawn on it (matplotlib, Agg, no pyplot).

Colours: occupied black, free white, unknown grey (as map_server's PGM). Trajectories are
drawn in the map frame in metres; the true one in green, raw odometry dashed grey, estimates
in the default colour cycle.
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from fusion_slam.grid import OccupancyGrid

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

__all__ = ["MapPanel", "draw_map", "save_map_figure", "save_comparison_figure"]

_STYLES: dict[str, dict[str, Any]] = {
    "true": {"color": "tab:green", "linewidth": 1.4},
    "odometry": {"color": "0.45", "linestyle": "--", "linewidth": 0.9},
}
_ESTIMATE_COLOURS = ("tab:red", "tab:blue", "tab:orange", "tab:purple", "tab:cyan")


@dataclass
class MapPanel:
    """One map with its trajectories.

    Attributes:
        title: the panel's title.
        grid: the occupancy grid (yaw of its origin is ignored: the filter's maps have none).
        trajectories: label → poses (n, 2 or 3), metres; labels ``"true"`` and ``"odometry"``
            get their own style.
        loop_closures: pairs of map points ((x, y), (x, y)) metres, drawn as links: the two
            poses of each loop closure.
        walls: a true map whose occupied cells are drawn over the map (cyan dots), to see
            where the estimated walls are off.
    """

    title: str
    grid: OccupancyGrid
    trajectories: Mapping[str, np.ndarray] = field(default_factory=dict)
    loop_closures: Sequence[tuple[tuple[float, float], tuple[float, float]]] = ()
    walls: OccupancyGrid | None = None


_UNKNOWN_GREY = 0.8


def _grid_image(grid: OccupancyGrid) -> np.ndarray:
    image = np.full(grid.data.shape, _UNKNOWN_GREY, dtype=np.float32)
    image[(grid.data >= 0) & (grid.data < 50)] = 1.0
    image[grid.data >= 50] = 0.0
    return image


def _extent(grid: OccupancyGrid) -> tuple[float, float, float, float]:
    x0, y0 = grid.origin[0], grid.origin[1]
    return (x0, x0 + grid.width * grid.resolution, y0, y0 + grid.height * grid.resolution)


def draw_map(
    ax: Axes, panel: MapPanel, limits: tuple[float, float, float, float] | None = None
) -> None:
    """Draws ``panel`` into the matplotlib axes ``ax``; the view is ``limits`` (x0, x1, y0, y1
    metres) or the map's extent."""
    grid = panel.grid
    extent = _extent(grid)
    view = limits or extent
    ax.set_facecolor(str(_UNKNOWN_GREY))  # beyond the map: unknown
    ax.imshow(
        _grid_image(grid),
        cmap="gray",
        vmin=0.0,
        vmax=1.0,
        origin="lower",
        extent=extent,
        interpolation="nearest",
    )
    if panel.walls is not None:
        rows, cols = np.nonzero(panel.walls.data >= 50)
        w = panel.walls
        ax.scatter(
            w.origin[0] + (cols + 0.5) * w.resolution,
            w.origin[1] + (rows + 0.5) * w.resolution,
            s=1.5,
            marker="s",
            c="tab:cyan",
            linewidths=0,
            alpha=0.7,
            label="true walls",
        )
    estimates = iter(_ESTIMATE_COLOURS)
    for label, poses in panel.trajectories.items():
        xy = np.asarray(poses, dtype=np.float64)
        if xy.ndim != 2 or xy.shape[0] == 0:
            continue
        style = _STYLES.get(label) or {"color": next(estimates, "tab:red"), "linewidth": 1.2}
        ax.plot(xy[:, 0], xy[:, 1], label=label, **style)
    for i, (a, b) in enumerate(panel.loop_closures):
        link = f"loop closures ({len(panel.loop_closures)})" if i == 0 else "_nolegend_"
        ax.plot([a[0], b[0]], [a[1], b[1]], color="magenta", linewidth=0.8, label=link)
        ax.plot([a[0], b[0]], [a[1], b[1]], "o", color="magenta", markersize=2.5)
    # Raw odometry may wander far off the map: the map's extent sets the view.
    ax.set_xlim(view[0], view[1])
    ax.set_ylim(view[2], view[3])
    if panel.trajectories or panel.loop_closures or panel.walls is not None:
        ax.legend(loc="best", fontsize="small", framealpha=0.8)
    ax.set_title(panel.title, fontsize="medium")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_aspect("equal")


def _figure(panels: Sequence[MapPanel], columns: int, panel_inches: float) -> Figure:
    """A figure for ``panels`` in ``columns`` columns, each panel ``panel_inches`` wide and as
    high as the widest-aspect map needs (plus room for the title and labels)."""
    from matplotlib.figure import Figure

    aspect = max(p.grid.height / max(p.grid.width, 1) for p in panels)
    rows = -(-len(panels) // columns)
    height = panel_inches * min(max(aspect, 0.45), 1.4) + 0.8
    return Figure(figsize=(panel_inches * columns, height * rows), layout="constrained")


def save_map_figure(
    path: str | os.PathLike[str], panel: MapPanel, *, dpi: int = 150, inches: float = 8.0
) -> Path:
    """Writes one map as a PNG (``dpi`` dots per inch, ``inches`` wide). Returns the path."""
    fig = _figure([panel], 1, inches)
    draw_map(fig.add_subplot(1, 1, 1), panel)
    fig.savefig(path, dpi=dpi)
    return Path(path)


def save_comparison_figure(
    path: str | os.PathLike[str],
    panels: Sequence[MapPanel],
    *,
    dpi: int = 120,
    inches: float = 6.0,
) -> Path:
    """Writes maps side by side as a PNG (one row up to 3 maps, then 2 or 3 per row), all in
    the same view (the union of the maps' extents). Returns the path."""
    if not panels:
        raise ValueError("save_comparison_figure needs at least one panel")
    n = len(panels)
    columns = n if n <= 3 else min(3, math.ceil(math.sqrt(n)))
    rows = -(-n // columns)
    fig = _figure(panels, columns, inches)
    extents = np.array([_extent(p.grid) for p in panels])
    common = (
        float(extents[:, 0].min()),
        float(extents[:, 1].max()),
        float(extents[:, 2].min()),
        float(extents[:, 3].max()),
    )
    for i, panel in enumerate(panels):
        draw_map(fig.add_subplot(rows, columns, i + 1), panel, common)
    fig.savefig(path, dpi=dpi)
    return Path(path)
