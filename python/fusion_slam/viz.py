"""A live view of a run in Rerun (https://rerun.io): the ``viz`` extra.

:class:`RerunLogger` logs what a :class:`~fusion_slam.FusionSlam` does, processed scan by
processed scan, to a Rerun viewer it starts (``spawn=True``), to an ``.rrd`` recording
(``save="run.rrd"``, to open later with ``rerun run.rrd``), or to both::

    from fusion_slam.viz import RerunLogger

    viz = RerunLogger(save="run.rrd")          # or RerunLogger(spawn=True)
    for scan in scans:
        slam.step(scan.ranges, scan.odom, scan.stamp)
        viz.log_step(slam, scan.ranges, scan.odom, scan.stamp)
    viz.close()

``fusion-slam run INPUT --rerun`` (a viewer) and ``--rerun-save FILE`` do this for a run.

What is logged, in the map frame (metres; a 3D view with z up, looking down on the plane):

- ``world/map``: the best particle's map, a textured square coloured as ``map.pgm``, every
  ``map_every`` processed scans and at :meth:`close`;
- ``world/particles``: the particles, their size and colour by weight (yellow the heaviest);
- ``world/scan``: the scan's endpoints from the best pose; ``world/robot``: the best pose;
- ``world/trajectory/estimate``, ``world/trajectory/odometry`` (the raw odometry from the
  same start pose) and ``world/trajectory/truth`` (where known), with the map;
- ``world/loop_closures``: a segment between the two poses of each accepted closure;
- ``plots/n_eff``, ``plots/sample_variance``, ``plots/match_score``: time series.

The timelines are ``stamp`` (the scan's stamp, seconds) and ``step`` (the step's index).
Only processed scans are logged (the update gate's others change nothing but the pose).
"""

from __future__ import annotations

import math
import os
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from fusion_slam.grid import OccupancyGrid
    from fusion_slam.slam import FusionSlam

__all__ = ["MAP_EVERY", "MAX_MAP_PIXELS", "RerunLogger", "map_texture"]

MAP_EVERY = 10
"""Processed scans between two map (and estimated trajectory) updates: the map is the
largest thing logged, and the view needs it no more often to look live."""


MAX_MAP_PIXELS = 500_000
"""A larger map is logged every n-th cell (n the smallest that fits): the live view's map
is for looking at, and a full intel map every few scans would make a recording of
gigabytes. ``map.pgm`` keeps every cell."""


def _rerun() -> Any:
    try:
        import rerun
    except ImportError:
        raise ImportError(
            "the live view needs rerun-sdk, which is not installed; install it with: "
            "python -m pip install 'fusion-slam[viz]' (or: python -m pip install rerun-sdk)"
        ) from None
    return rerun


def map_texture(grid: OccupancyGrid) -> np.ndarray:
    """The map as an (h, w, 3) uint8 texture, coloured as map.pgm is
    (:meth:`~fusion_slam.grid.OccupancyGrid.pixels`); row 0 is the lowest y."""
    return np.repeat(grid.pixels()[:, :, None], 3, axis=2)


class RerunLogger:
    """Logs a filter's processed scans to Rerun (see the module docs).

    Args:
        spawn: start a Rerun viewer and stream to it.
        save: write the recording to this ``.rrd`` file (with ``spawn`` too, both).
        application_id: the recording's application name in the viewer.
        map_every: processed scans between map updates (:data:`MAP_EVERY`).
        truth: ``(n, 4)`` stamp s, x m, y m, theta rad of the true path, when known; the
            part up to each logged scan is drawn.
    """

    def __init__(
        self,
        *,
        spawn: bool = False,
        save: str | os.PathLike[str] | None = None,
        application_id: str = "fusion_slam",
        map_every: int = MAP_EVERY,
        truth: np.ndarray | None = None,
    ) -> None:
        if not spawn and save is None:
            raise ValueError("RerunLogger needs spawn=True or save=PATH (or both)")
        if isinstance(map_every, bool) or not isinstance(map_every, int) or map_every < 1:
            raise ValueError(f"map_every must be a whole number >= 1, got {map_every!r}")
        rr = _rerun()
        self._rr = rr
        self._rec = rr.RecordingStream(application_id)
        if spawn:
            self._rec.spawn()
        if save is not None:
            if spawn:
                self._rec.set_sinks(rr.GrpcSink(), rr.FileSink(os.fspath(save)))
            else:
                self._rec.save(os.fspath(save))
        self._rec.log("world", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
        self._map_every = map_every
        self._truth = None if truth is None else np.asarray(truth, dtype=np.float64)
        self._processed = 0
        self._odometry: list[tuple[float, float]] = []
        self._odom_to_map: tuple[float, float, float] | None = None
        self._closures = 0
        self._slam: FusionSlam | None = None
        self._closed = False
        self._last_stamp = 0.0

    def _time(self, step: int, stamp: float) -> None:
        self._rec.set_time("step", sequence=step)
        self._rec.set_time("stamp", duration=float(stamp))

    def log_step(
        self,
        slam: FusionSlam,
        ranges: Sequence[float] | np.ndarray,
        odom: Sequence[float],
        stamp: float,
    ) -> None:
        """Logs the step ``slam`` has just made with these ``ranges`` (metres), ``odom``
        (x m, y m, theta rad, odometry frame) and ``stamp`` (seconds). A step the update gate
        did not process adds only its odometry to the odometry track."""
        self._slam = slam
        x, y, theta = (float(v) for v in odom)
        if self._odom_to_map is None:
            # The odometry drawn from the filter's first pose, as map.png draws it.
            p = slam.pose
            dt = p.theta - theta
            c, s = math.cos(dt), math.sin(dt)
            self._odom_to_map = (p.x - (c * x - s * y), p.y - (s * x + c * y), dt)
        ox, oy, dt = self._odom_to_map
        c, s = math.cos(dt), math.sin(dt)
        self._odometry.append((ox + c * x - s * y, oy + s * x + c * y))
        if slam.processed_scans == self._processed:
            return
        self._processed = slam.processed_scans
        self._last_stamp = float(stamp)
        rr = self._rr
        self._time(slam.steps - 1, stamp)
        pose = slam.pose
        particles = slam.particles()
        w = np.asarray(particles.weights, dtype=np.float64)
        share = w / w.max() if w.size and w.max() > 0 else np.ones_like(w)
        positions = np.column_stack([particles.poses[:, :2], np.full(len(w), 0.02)])
        colors = np.column_stack(
            [
                np.full(len(w), 255),
                (80 + 175 * share).astype(np.uint8),
                np.full(len(w), 40),
            ]
        ).astype(np.uint8)
        self._rec.log(
            "world/particles",
            rr.Points3D(positions, radii=0.02 + 0.06 * share, colors=colors),
        )
        self._rec.log(
            "world/scan",
            rr.Points3D(self._scan_points(slam, ranges, pose), radii=0.015, colors=(220, 40, 40)),
        )
        heading = (0.3 * math.cos(pose.theta), 0.3 * math.sin(pose.theta), 0.0)
        self._rec.log(
            "world/robot",
            rr.Arrows3D(origins=[(pose.x, pose.y, 0.03)], vectors=[heading], colors=(30, 90, 230)),
        )
        d = slam.diagnostics()
        for name, value in (
            ("n_eff", d.n_eff),
            ("sample_variance", d.sample_variance),
            ("match_score", d.match_score),
        ):
            if math.isfinite(value):
                self._rec.log(f"plots/{name}", rr.Scalars(float(value)))
        closures = slam.loop_closures()
        if len(closures) != self._closures or self._processed % self._map_every == 0:
            self._log_map_and_paths(slam, stamp)
            self._closures = len(closures)

    @staticmethod
    def _strip(xy: Sequence[tuple[float, float]] | np.ndarray) -> np.ndarray:
        a = np.asarray(xy, dtype=np.float64).reshape(-1, 2)
        return np.column_stack([a, np.zeros(len(a))])

    @staticmethod
    def _scan_points(
        slam: FusionSlam, ranges: Sequence[float] | np.ndarray, pose: Any
    ) -> np.ndarray:
        laser = slam.laser
        r = np.asarray(ranges, dtype=np.float64)
        angles = laser.angle_min + laser.angle_increment * np.arange(r.size)
        ok = np.isfinite(r) & (r > laser.range_min) & (r < laser.range_max)
        lx, ly, lt = laser.offset
        a = angles[ok] + lt
        bx = lx + r[ok] * np.cos(a)
        by = ly + r[ok] * np.sin(a)
        c, s = math.cos(pose.theta), math.sin(pose.theta)
        return np.column_stack(
            [pose.x + c * bx - s * by, pose.y + s * bx + c * by, np.zeros(bx.size)]
        )

    def _log_map_and_paths(self, slam: FusionSlam, stamp: float) -> None:
        rr = self._rr
        grid = slam.map()
        h, w = grid.data.shape
        ox, oy, _ = grid.origin
        x1, y1 = ox + w * grid.resolution, oy + h * grid.resolution
        texture = map_texture(grid)
        stride = math.ceil(math.sqrt(h * w / MAX_MAP_PIXELS))
        if stride > 1:  # a large map is shown coarser (every stride-th cell)
            texture = texture[::stride, ::stride]
        self._rec.log(
            "world/trajectory/odometry",
            rr.LineStrips3D([self._strip(self._odometry)], colors=(120, 120, 120), radii=0.01),
        )
        if self._truth is not None:
            known = self._truth[self._truth[:, 0] <= stamp]
            if len(known):
                self._rec.log(
                    "world/trajectory/truth",
                    rr.LineStrips3D(
                        [self._strip(known[:, 1:3])], colors=(30, 170, 60), radii=0.012
                    ),
                )
        self._rec.log(
            "world/map",
            rr.Mesh3D(
                vertex_positions=[(ox, oy, 0.0), (x1, oy, 0.0), (x1, y1, 0.0), (ox, y1, 0.0)],
                triangle_indices=[(0, 1, 2), (0, 2, 3)],
                vertex_texcoords=[(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0)],
                albedo_texture=texture,
            ),
        )
        traj = slam.trajectory()
        self._rec.log(
            "world/trajectory/estimate",
            rr.LineStrips3D([self._strip(traj[:, 1:3])], colors=(230, 60, 60), radii=0.012),
        )
        links = []
        for c in slam.loop_closures():
            a, b = traj[c.from_step, 1:3], traj[c.to_step, 1:3]
            links.append([(a[0], a[1], 0.05), (b[0], b[1], 0.05)])
        if links:
            self._rec.log(
                "world/loop_closures", rr.LineStrips3D(links, colors=(220, 0, 220), radii=0.02)
            )

    def close(self) -> None:
        """Logs the final map and trajectory and flushes the recording (idempotent)."""
        if self._closed:
            return
        self._closed = True
        if self._slam is not None and self._slam.processed_scans:
            self._log_map_and_paths(self._slam, self._last_stamp)
        self._rec.flush()
        self._rec.disconnect()

    def __enter__(self) -> RerunLogger:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
