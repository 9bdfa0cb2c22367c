"""Map figures: an occupancy grid with trajectories drawn on it (matplotlib, Agg, no pyplot).

Colours: occupied black, free white, unknown grey (as map_server's PGM). Trajectories are
drawn in the map frame in metres; the true one in green, raw odometry dashed grey, estimates
in the default colour cycle.
"""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from fusion_slam.grid import OccupancyGrid

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

__all__ = ["MapPanel", "draw_map", "save_map_figure", "save_comparison_figure"]

_STYLES: dict[str, dict[str, object]] = {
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
    """

    title: str
    grid: OccupancyGrid
    trajectories: Mapping[str, np.ndarray] = field(default_factory=dict)


def _grid_image(grid: OccupancyGrid) -> np.ndarray:
    image = np.full(grid.data.shape, 0.8, dtype=np.float32)
    image[(grid.data >= 0) & (grid.data < 50)] = 1.0
    image[grid.data >= 50] = 0.0
    return image


def draw_map(ax: Axes, panel: MapPanel) -> None:
    """Draws ``panel`` into the matplotlib axes ``ax``."""
    grid = panel.grid
    x0, y0 = grid.origin[0], grid.origin[1]
    extent = (x0, x0 + grid.width * grid.resolution, y0, y0 + grid.height * grid.resolution)
    ax.imshow(
        _grid_image(grid),
        cmap="gray",
        vmin=0.0,
        vmax=1.0,
        origin="lower",
        extent=extent,
        interpolation="nearest",
    )
    estimates = iter(_ESTIMATE_COLOURS)
    for label, poses in panel.trajectories.items():
        xy = np.asarray(poses, dtype=np.float64)
        if xy.ndim != 2 or xy.shape[0] == 0:
            continue
        style = _STYLES.get(label) or {"color": next(estimates, "tab:red"), "linewidth": 1.2}
        ax.plot(xy[:, 0], xy[:, 1], label=label, **style)
    # Raw odometry may wander far off the map: the map's extent sets the view.
    ax.set_xlim(extent[0], extent[1])
    ax.set_ylim(extent[2], extent[3])
    if panel.trajectories:
        ax.legend(loc="best", fontsize="small", framealpha=0.8)
    ax.set_title(panel.title, fontsize="medium")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_aspect("equal")


def _figure(columns: int, rows: int, panel_inches: float) -> Figure:
    from matplotlib.figure import Figure

    return Figure(figsize=(panel_inches * columns, panel_inches * rows), layout="constrained")


def save_map_figure(
    path: str | os.PathLike[str], panel: MapPanel, *, dpi: int = 150, inches: float = 8.0
) -> Path:
    """Writes one map as a PNG (``dpi`` dots per inch, ``inches`` wide). Returns the path."""
    from matplotlib.figure import Figure

    aspect = panel.grid.height / max(panel.grid.width, 1)
    height = inches * min(max(aspect, 0.45), 1.4) + 0.8  # room for the title and labels
    fig = Figure(figsize=(inches, height), layout="constrained")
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
    """Writes maps side by side (up to 3 per row) as a PNG. Returns the path."""
    if not panels:
        raise ValueError("save_comparison_figure needs at least one panel")
    columns = min(3, len(panels))
    rows = -(-len(panels) // columns)
    fig = _figure(columns, rows, inches)
    for i, panel in enumerate(panels):
        draw_map(fig.add_subplot(rows, columns, i + 1), panel)
    fig.savefig(path, dpi=dpi)
    return Path(path)
