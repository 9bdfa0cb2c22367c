"""Monte Carlo localization on a frozen map: :class:`Localizer` and :class:`LocalizerConfig`.

A robot localizes in a map built before (by :class:`~fusion_slam.FusionSlam`, from a state
file, or any map_server map): particles moved by the odometry motion model, weighted by the
SLAM filter's beam-endpoint likelihood over the map's distance field, resampled with
KLD-sampling (the particle count adapts, as AMCL's does), and topped up with random particles
over the free space when the scans fit worse than they used to, which finds a robot that was
carried elsewhere. Without an initial pose the particles start spread over the free space
(global localization). docs/LOCALIZATION.md has the method and its figures.
"""

from __future__ import annotations

import math
import os
from collections.abc import Sequence
from dataclasses import asdict, dataclass, fields, replace
from pathlib import Path
from typing import Any

import numpy as np

from fusion_slam import _core
from fusion_slam._numbers import as_float
from fusion_slam.grid import OccupancyGrid
from fusion_slam.laser import LaserSpec
from fusion_slam.slam import ParticleSet, Pose, core_laser

__all__ = ["Localizer", "LocalizerConfig", "LocalizerDiagnostics"]


@dataclass(frozen=True)
class LocalizerConfig:
    """The localizer's settings (the core checks every bound and names the field)."""

    min_particles: int = 200
    """Fewest particles after a resampling (AMCL's ``min_particles`` is 100)."""
    max_particles: int = 30_000
    """Most particles, and the count spread over the free space for global localization."""
    kld_epsilon: float = 0.05
    """KLD-sampling's bound on the Kullback-Leibler error (Fox 2003)."""
    kld_z: float = 2.326
    """KLD-sampling's upper normal quantile (2.326: with probability 0.99)."""
    bin_xy: float = 0.25
    """KLD histogram bin, metres."""
    bin_theta: float = math.radians(10.0)
    """KLD histogram bin, radians."""
    likelihood_sigma: float = 0.075
    """Beam likelihood width σ_l, m² (the SLAM filter's ``likelihood_sigma``)."""
    unmatched_distance: float = 0.7071
    """Distance (metres) beyond which a beam's penalty stops growing (the SLAM filter's)."""
    beams: int = 60
    """Most beams used per scan, evenly spread (AMCL's ``laser_max_beams`` is 30)."""
    gain: float = 30.0
    """Log-likelihoods are divided by this before they weigh the particles while the cloud is
    spread over 1 m (global localization, recovery): flat weights keep the hypotheses until
    the scans tell them apart."""
    tracking_gain: float = 2.0
    """... and by this once the cloud is concentrated (tracking), for a sharper estimate; in
    between the divisor goes linearly with the cloud's position spread."""
    resample_threshold: float = 0.5
    """Resample when the effective sample size falls below this fraction of the particles (1:
    at every update, as AMCL); in between the weights accumulate, which keeps the hypotheses
    of a global localization until the scans tell them apart."""
    update_min_d: float = 0.1
    """Odometry travel between updates, metres (AMCL's ``update_min_d`` is 0.2)."""
    update_min_a: float = 0.2
    """Odometry rotation between updates, radians."""
    alpha_slow: float = 0.01
    """Rate of the slow average of the beam likelihood (AMCL's ``recovery_alpha_slow``, whose
    suggested 0.001 takes about 1000 updates to learn how well the scans fit)."""
    alpha_fast: float = 0.2
    """Rate of the fast average (AMCL's ``recovery_alpha_fast``, suggested 0.1); when it
    falls below the slow one, ``(1 - w_fast / w_slow) × max_particles`` random free poses
    join the particles."""
    alpha1: float = 0.04
    """Motion noise: rotation from rotation, rad²/rad² (as SlamConfig)."""
    alpha2: float = 0.01
    """Motion noise: rotation from translation, rad²/m²."""
    alpha3: float = 0.01
    """Motion noise: translation from translation, m²/m²."""
    alpha4: float = 0.04
    """Motion noise: translation from rotation, m²/rad²."""
    motion_min_std_xy: float = 0.01
    """Motion noise floor, metres."""
    motion_min_std_theta: float = 0.01
    """Motion noise floor, radians."""
    initial_std_xy: float = 0.25
    """Spread of the particles around a given initial pose, metres."""
    initial_std_theta: float = 0.2
    """Spread of the particles around a given initial pose, radians."""
    seed: int = 0
    """Seed of every random draw: the same seed gives the same run on any thread count."""
    threads: int = 0
    """Worker threads (0: one per core)."""

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            if isinstance(value, (bool, np.bool_)):
                raise TypeError(f"LocalizerConfig.{f.name} must be a number, got {value!r}")
            if f.type == "int":
                if not isinstance(value, (int, np.integer)):
                    raise TypeError(f"LocalizerConfig.{f.name} must be an int, got {value!r}")
                object.__setattr__(self, f.name, int(value))
            else:
                if not isinstance(value, (int, float, np.integer, np.floating)):
                    raise TypeError(f"LocalizerConfig.{f.name} must be a number, got {value!r}")
                object.__setattr__(self, f.name, as_float(value))

    def replace(self, **changes: Any) -> LocalizerConfig:
        """A copy with some fields changed."""
        return replace(self, **changes)

    def to_dict(self) -> dict[str, Any]:
        """All fields as a plain dict (what the core receives)."""
        return asdict(self)


@dataclass(frozen=True)
class LocalizerDiagnostics:
    """What the localizer did at the last step."""

    updated: bool
    """Whether the step updated the particles (else they only followed the odometry)."""
    particles: int
    """Particles now (KLD-sampling adapts the count)."""
    n_eff: float
    """Effective sample size of the weights before the last resampling."""
    position_spread_m: float
    """Spread of the particles' positions along the widest axis, metres: small once the
    robot is found."""
    heading_spread_rad: float
    """Spread of the particles' headings, radians."""
    injected: int
    """Random particles injected at the last resampling (recovery)."""
    beam_likelihood: float
    """Mean beam likelihood of the last update, 0-1: how well the scan fits the map."""
    w_slow: float
    """The slow average of ``beam_likelihood``."""
    w_fast: float
    """The fast average of ``beam_likelihood``."""


def _pose_of(value: object, name: str) -> tuple[float, float, float]:
    if isinstance(value, (str, bytes)) or not isinstance(value, (Sequence, np.ndarray)):
        raise TypeError(f"{name} must be a sequence (x, y, theta), got {type(value).__name__}")
    if len(value) != 3:
        raise ValueError(f"{name} must have 3 values (x m, y m, theta rad), got {len(value)}")
    x, y, t = (as_float(v) for v in value)
    return x, y, t


class Localizer:
    """Monte Carlo localization of a laser robot in a frozen map.

    Args:
        map: the map (``OccupancyGrid``; ``FusionSlam.map()``, ``OccupancyGrid.load`` of a
            map_server YAML), with a zero origin yaw.
        laser: the scanner's geometry.
        config: the settings (``LocalizerConfig()`` by default).
        initial_pose: map-frame pose (x m, y m, theta rad) to start around; ``None`` spreads
            the particles over the free space (global localization).

    Example:
        >>> loc = Localizer(OccupancyGrid.load("map.yaml"), laser)
        >>> for ranges, odom, stamp in frames:
        ...     pose = loc.step(ranges, odom, stamp)
    """

    def __init__(
        self,
        map: OccupancyGrid,
        laser: LaserSpec,
        config: LocalizerConfig | None = None,
        *,
        initial_pose: Sequence[float] | None = None,
    ) -> None:
        if not isinstance(map, OccupancyGrid):
            raise TypeError(f"map must be an OccupancyGrid, got {type(map).__name__}")
        if not isinstance(laser, LaserSpec):
            raise TypeError(f"laser must be a LaserSpec, got {type(laser).__name__}")
        config = LocalizerConfig() if config is None else config
        if not isinstance(config, LocalizerConfig):
            raise TypeError(f"config must be a LocalizerConfig, got {type(config).__name__}")
        ox, oy, yaw = map.origin
        if yaw != 0.0:
            raise ValueError(
                f"the map's origin yaw must be 0, got {yaw} rad: rotate the map, or give its "
                "poses in a frame aligned with its cells"
            )
        init = None if initial_pose is None else _pose_of(initial_pose, "initial_pose")
        data = np.ascontiguousarray(map.data, dtype=np.int8)
        self._core = _core.Localizer(
            data, map.resolution, (ox, oy), core_laser(laser), config.to_dict(), init
        )
        self._config = config
        self._laser = laser
        self._map = map
        self._steps = 0

    @classmethod
    def from_state(
        cls,
        path: str | os.PathLike[str],
        config: LocalizerConfig | None = None,
        *,
        initial_pose: Sequence[float] | None = None,
    ) -> Localizer:
        """A localizer in the best map of a saved SLAM filter (``FusionSlam.save``), with
        its laser."""
        from fusion_slam.slam import FusionSlam

        slam = FusionSlam.load(Path(path))
        return cls(slam.map(), slam.laser, config, initial_pose=initial_pose)

    @property
    def config(self) -> LocalizerConfig:
        """The settings."""
        return self._config

    @property
    def laser(self) -> LaserSpec:
        """The laser geometry."""
        return self._laser

    @property
    def map(self) -> OccupancyGrid:
        """The frozen map."""
        return self._map

    @property
    def steps(self) -> int:
        """Accepted :meth:`step` calls."""
        return self._steps

    def step(
        self,
        ranges: np.ndarray | Sequence[float],
        odom: Sequence[float],
        stamp: float | None = None,
    ) -> Pose:
        """One scan (``laser.count`` ranges, metres) at odometry pose ``odom`` (x m, y m, theta
        rad) and ``stamp`` (seconds, non-decreasing; ``None``: the step's index); returns the
        estimated map-frame pose. Bad input raises ``TypeError`` / ``ValueError`` and changes
        nothing."""
        arr = np.asarray(ranges)
        if arr.dtype.kind not in "fiu" or arr.ndim != 1:
            raise TypeError(f"ranges must be a 1-D numeric array, got {arr.dtype} {arr.shape}")
        o = _pose_of(odom, "odom")
        t = float(self._steps) if stamp is None else as_float(stamp)
        pose = self._core.step(np.ascontiguousarray(arr, dtype=np.float64), o, t)
        self._steps += 1
        return Pose(*pose)

    @property
    def pose(self) -> Pose | None:
        """The estimate now; ``None`` before the first step."""
        p = self._core.pose()
        return None if p is None else Pose(*p)

    def particles(self) -> ParticleSet:
        """The particles' current poses and normalised weights."""
        poses, weights = self._core.particles()
        return ParticleSet(poses, weights)

    def trajectory(self) -> np.ndarray:
        """(n, 4) array of stamp s, x m, y m, theta rad: the estimate at every step."""
        return self._core.trajectory()

    def diagnostics(self) -> LocalizerDiagnostics:
        """What the last step did."""
        return LocalizerDiagnostics(**self._core.diagnostics())

    def start_global(self) -> None:
        """Spreads the particles over the free space again (the robot is lost)."""
        self._core.start_global()

    def start_at(self, pose: Sequence[float]) -> None:
        """Puts the particles around ``pose`` (map frame), as ``initial_pose`` does."""
        self._core.start_at(_pose_of(pose, "pose"))

    def __repr__(self) -> str:
        return f"Localizer(steps={self._steps}, particles={self.diagnostics().particles})"
