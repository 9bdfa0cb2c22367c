"""`run_localization`: Monte Carlo localization of an input's scans in a saved map, timed and
scored against whatever ground truth the input has."""

from __future__ import annotations

import math
import os
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from fusion_slam.geometry import wrap_angle
from fusion_slam.grid import OccupancyGrid
from fusion_slam.io.carmen import monotone_stamps
from fusion_slam.laser import LaserSpec
from fusion_slam.localization import Localizer, LocalizerConfig
from fusion_slam.pipeline.errors import InputError
from fusion_slam.pipeline.sources import Source
from fusion_slam.slam import FusionSlam

__all__ = ["LocalizationResult", "run_localization", "load_map", "FOUND_M", "FOUND_RAD"]

FOUND_M = 0.1
"""An estimate within this distance (metres) of the truth, and :data:`FOUND_RAD` of its
heading, has found the robot."""
FOUND_RAD = math.radians(5.0)
"""See :data:`FOUND_M` (radians)."""


@dataclass
class LocalizationResult:
    """One localization run.

    Attributes:
        source: the input.
        map_path: the map it localized in.
        config: the localizer's settings.
        poses: the estimate at every scan, (n, 3): x m, y m, theta rad (map frame).
        wall_time_s: compute time of the localizer over all scans, seconds.
        updates: scans that updated the particles.
        particles: particles at the end (KLD-sampling adapts the count).
        found_after_s: seconds from the first scan until the estimate was first within
            :data:`FOUND_M` and :data:`FOUND_RAD` of the truth (``None`` without ground truth or
            when it never was).
        errors_m: the position error at every scan, metres (``None`` without ground truth).
    """

    source: Source
    map_path: Path
    config: LocalizerConfig
    poses: np.ndarray
    wall_time_s: float
    updates: int
    particles: int
    found_after_s: float | None
    errors_m: np.ndarray | None

    @property
    def rmse_after_found_m(self) -> float | None:
        """Position RMSE from the moment the robot was found, metres."""
        if self.errors_m is None or self.found_after_s is None:
            return None
        t = self.source.stamps - self.source.stamps[0]
        after = self.errors_m[t >= self.found_after_s]
        return float(np.sqrt(np.mean(np.square(after))))

    def summary(self) -> dict[str, Any]:
        """The figures of ``summary.json``."""
        rmse = self.rmse_after_found_m
        return {
            "input": self.source.name,
            "map": str(self.map_path),
            "scans": int(self.poses.shape[0]),
            "updates": self.updates,
            "particles_at_end": self.particles,
            "wall_time_s": self.wall_time_s,
            "ms_per_scan": 1e3 * self.wall_time_s / max(1, self.poses.shape[0]),
            "found_after_s": self.found_after_s,
            "rmse_after_found_m": rmse,
            "config": self.config.to_dict(),
        }


def load_map(path: str | os.PathLike[str]) -> tuple[OccupancyGrid, LaserSpec | None]:
    """The map of a map_server YAML, or the best map (and laser) of a state file."""
    p = Path(path)
    if not p.exists():
        raise InputError(f"map not found: {p}")
    if p.suffix.lower() == ".pgm":
        raise InputError(f"{p}: give the map's .yaml (map_server), which names this image")
    try:
        if p.suffix.lower() in (".yaml", ".yml"):
            return OccupancyGrid.load(p), None
        slam = FusionSlam.load(p)
    except (OSError, ValueError) as exc:
        text = str(exc)
        raise InputError(text if text.startswith(str(p)) else f"{p}: {text}") from None
    return slam.map(), slam.laser


def run_localization(
    source: Source,
    map_path: str | os.PathLike[str],
    *,
    config: LocalizerConfig | None = None,
    initial_pose: tuple[float, float, float] | None = None,
) -> LocalizationResult:
    """Localizes ``source``'s scans in the map at ``map_path`` (a map_server YAML or a state
    file); ``initial_pose`` ``None`` is a global localization."""
    grid, _ = load_map(map_path)
    config = LocalizerConfig() if config is None else config
    if not source.scans:
        raise InputError(f"{source.name}: no scans to localize")
    try:
        loc = Localizer(grid, source.laser, config, initial_pose=initial_pose)
    except ValueError as exc:
        # The map's faults name the map; the settings' and the pose's name themselves.
        where = f"{map_path}: " if "localization map" in str(exc) else ""
        raise InputError(f"{where}{exc}") from None
    stamps = monotone_stamps(source.stamps)
    poses = np.empty((len(source.scans), 3))
    updates = 0
    start = time.perf_counter()
    for i, (scan, stamp) in enumerate(zip(source.scans, stamps, strict=True)):
        if scan.laser != source.laser:
            raise InputError(
                f"{source.name}: scan {i} has another laser geometry than the first; the "
                "localizer takes one"
            )
        try:
            poses[i] = loc.step(scan.ranges, scan.odom, float(stamp))
        except ValueError as exc:
            raise InputError(f"{source.name}: scan {i} (stamp {stamp:.3f} s): {exc}") from None
        updates += loc.diagnostics().updated
    wall = time.perf_counter() - start
    found = errors = None
    if source.truth is not None:
        truth = np.asarray(source.truth, dtype=np.float64)
        errors = np.hypot(poses[:, 0] - truth[:, 0], poses[:, 1] - truth[:, 1])
        turn = np.abs(wrap_angle(poses[:, 2] - truth[:, 2]))
        hit = np.flatnonzero((errors < FOUND_M) & (turn < FOUND_RAD))
        if hit.size:
            found = float(source.stamps[hit[0]] - source.stamps[0])
    return LocalizationResult(
        source=source,
        map_path=Path(map_path),
        config=config,
        poses=poses,
        wall_time_s=wall,
        updates=updates,
        particles=loc.diagnostics().particles,
        found_after_s=found,
        errors_m=errors,
    )
