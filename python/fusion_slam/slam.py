"""`FusionSlam`: the SLAM front end. A scan and an odometry pose in, the best pose out."""

from __future__ import annotations

import copy
import os
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal, NamedTuple, get_args

import numpy as np

from fusion_slam import _core
from fusion_slam._numbers import as_float
from fusion_slam.config import SlamConfig
from fusion_slam.grid import OccupancyGrid
from fusion_slam.laser import LaserSpec

__all__ = [
    "FusionSlam",
    "Pose",
    "Diagnostics",
    "ParticleSet",
    "LoopClosure",
    "TrajectoryMode",
    "TRAJECTORY_MODES",
]

TrajectoryMode = Literal["smoothed", "interpolated", "forward"]
"""How :meth:`FusionSlam.trajectory` fills the steps (see there)."""
TRAJECTORY_MODES: tuple[str, ...] = get_args(TrajectoryMode)


class Pose(NamedTuple):
    """A planar pose: x, y in metres, theta in radians (wrapped to (-π, π])."""

    x: float
    y: float
    theta: float


class ParticleSet(NamedTuple):
    """The particles after the last step."""

    poses: np.ndarray
    """(n, 3) array of x m, y m, theta rad (map frame)."""
    weights: np.ndarray
    """(n,) normalised weights."""


class LoopClosure(NamedTuple):
    """A loop closure the back end accepted (``SlamConfig(loop_closure=True)``)."""

    from_step: int
    """Index of the older step (the number of ``step`` calls before it)."""
    to_step: int
    """Index of the newer step, whose scan closed the loop."""
    from_stamp: float
    """Stamp of the older step, seconds."""
    to_stamp: float
    """Stamp of the newer step, seconds."""
    relative: Pose
    """Where the newer pose lies seen from the older one, as the scans matched."""
    score: float
    """The match's score: mean hit likelihood of the scan's points in the submap (0–1)."""


@dataclass(frozen=True)
class Diagnostics:
    """What the filter did at the last step."""

    processed: bool
    """Whether the scan passed the update gate (else the particles only followed odometry)."""
    n_eff: float
    """Effective sample size 1/Σw² of the weights before resampling (eq. 2)."""
    sample_variance: float
    """SV of eq. 3: of the resampling performed, or of the one the filter's resampler would have
    performed when it did not resample (0 when not processed)."""
    resampled: bool
    """Whether the particles were resampled."""
    match_score: float
    """Scan matcher score of the best particle; for ``rbpf``, which does not match, the same
    score at its motion-model pose."""
    matched_fraction: float
    """Fraction of the best particle's likelihood beams that matched the map."""
    failed_matches: int
    """Particles whose scan match failed (score <= min_score)."""
    proposal_n_eff: float
    """Mean effective number of fused-proposal sample points (fusion only, else 0)."""
    position_spread_m: float
    """Spread of the particles' positions after the step: the weighted standard deviation along
    the widest axis, metres. A cloud narrower than the drift at a revisit cannot close the
    loop."""
    heading_spread_rad: float
    """Weighted standard deviation of the particles' headings after the step, radians."""
    step_time_s: float
    """Compute time of the step, seconds."""
    loop_closures: int
    """Loop closures accepted at this step (0 without ``loop_closure``)."""
    loop_rejections: int
    """Loop-closure candidates rejected at this step: no match above ``loop_min_score``, an
    ambiguous match, or one no second match agreed with."""
    best_particle: int
    """Index of the best particle."""


def core_laser(laser: LaserSpec) -> tuple[float, float, int, float, float, float, float, float]:
    """The laser as the core takes it (``_core.Filter`` and ``_core.Localizer``)."""
    x, y, yaw = laser.offset
    return (
        laser.angle_min,
        laser.angle_increment,
        laser.count,
        laser.range_min,
        laser.range_max,
        x,
        y,
        yaw,
    )


def _as_pose(value: object, name: str) -> tuple[float, float, float]:
    if isinstance(value, (str, bytes)) or not isinstance(value, (Sequence, np.ndarray)):
        raise TypeError(f"{name} must be a sequence (x, y, theta), got {type(value).__name__}")
    if len(value) != 3:
        raise ValueError(f"{name} must have 3 values (x m, y m, theta rad), got {len(value)}")
    out = []
    for i, v in enumerate(value):
        if isinstance(v, bool) or not isinstance(v, (int, float, np.integer, np.floating)):
            raise TypeError(f"{name}[{i}] must be a number, got {v!r}")
        out.append(as_float(v))  # the core refuses a pose that is not finite
    return out[0], out[1], out[2]


class FusionSlam:
    """Rao-Blackwellized particle filter SLAM (``rbpf``, ``gmapping`` or ``fusion``).

    Args:
        config: the filter's parameters (``SlamConfig()`` by default).
        laser: the scanner's geometry.
        initial_pose: map-frame pose (x m, y m, theta rad) of the first step. By default the
            map frame is the odometry frame: the first pose is the first odometry pose, as
            slam_gmapping does.

    Example:
        >>> slam = FusionSlam(SlamConfig(method="fusion", particles=30), laser)
        >>> for ranges, odom in frames:
        ...     pose = slam.step(ranges, odom)
        >>> slam.map().save("map")
    """

    def __init__(
        self,
        config: SlamConfig | None = None,
        laser: LaserSpec | None = None,
        *,
        initial_pose: Sequence[float] | None = None,
    ) -> None:
        if config is None:
            config = SlamConfig()
        if not isinstance(config, SlamConfig):
            raise TypeError(f"config must be a SlamConfig, got {type(config).__name__}")
        if not isinstance(laser, LaserSpec):
            raise TypeError(
                "laser must be a LaserSpec(angle_min, angle_increment, count, range_min, "
                f"range_max), got {type(laser).__name__}"
            )
        init = None if initial_pose is None else _as_pose(initial_pose, "initial_pose")
        self._config = config
        self._laser = laser
        self._core = _core.Filter(config.to_dict(), core_laser(laser), init)
        self._initial_pose = Pose(*init) if init is not None else Pose(0.0, 0.0, 0.0)

    def __copy__(self) -> FusionSlam:
        """An independent filter in the same state: stepping one leaves the other as it was.
        The maps share their unchanged tiles, so a copy costs little memory. Given the same
        scans, the copy and the original give the same poses (the seed keys every draw by
        step and particle). ``copy.copy`` and ``copy.deepcopy`` both make this copy; sharing
        the core between two objects would let one silently advance the other."""
        twin = object.__new__(type(self))
        twin.__dict__.update(self.__dict__)
        twin._core = copy.copy(self._core)
        return twin

    def __deepcopy__(self, memo: dict[int, Any]) -> FusionSlam:
        return self.__copy__()

    def save(self, path: str | os.PathLike[str]) -> None:
        """Writes the filter's whole state to ``path`` (a state file, ``.fslam`` by
        convention): the configuration, the laser, the particles with their maps, weights and
        paths, the trajectory so far and the loop closer's graph. :meth:`load` gives back a
        filter that goes on exactly as this one would, bit for bit, on any number of threads.

        Saving does not change the filter. The file is written beside ``path`` and then renamed
        over it, so an interrupted save leaves the previous file whole. The format is
        versioned and checksummed (docs/PERSISTENCE.md).
        """
        target = Path(path)
        if not target.parent.is_dir():
            raise FileNotFoundError(
                f"cannot save the state to {target}: there is no folder {target.parent}"
            )
        if target.is_dir():
            raise IsADirectoryError(f"cannot save the state to {target}: it is a folder")
        data = self._core.save_state()
        partial = target.with_name(f".{target.name}.partial-{os.getpid()}")
        try:
            partial.write_bytes(data)
            os.replace(partial, target)
        finally:
            partial.unlink(missing_ok=True)

    @classmethod
    def load(cls, path: str | os.PathLike[str], *, threads: int | None = None) -> FusionSlam:
        """The filter a state file holds (written by :meth:`save` or ``fusion-slam run
        --save``).

        Args:
            path: the state file.
            threads: worker threads from now on (0 = all cores), instead of the saved
                ``config.threads``; the results do not depend on it.

        Raises:
            FileNotFoundError: there is no such file.
            ValueError: the file is not a state file, is truncated or corrupted, or was
                written by another format version; the message says which.
        """
        p = Path(path)
        data = p.read_bytes()
        try:
            return cls._from_state(data, threads)
        except ValueError as e:
            raise ValueError(f"{p}: {e}") from None

    @classmethod
    def _from_state(cls, data: bytes, threads: int | None = None) -> FusionSlam:
        if threads is not None:
            SlamConfig(threads=threads)  # the thread count's own checks and message
        core = _core.Filter.load_state(data, threads)
        slam = object.__new__(cls)
        angle_min, increment, count, range_min, range_max, x, y, yaw = core.laser()
        slam._config = SlamConfig.from_dict(core.config())
        slam._laser = LaserSpec(angle_min, increment, count, range_min, range_max, (x, y, yaw))
        slam._core = core
        init = core.initial_pose()
        slam._initial_pose = Pose(*init) if init is not None else Pose(0.0, 0.0, 0.0)
        return slam

    def __reduce__(self) -> tuple[Any, tuple[bytes]]:
        """Pickling goes through the state file's format: ``pickle.loads`` gives the filter
        :meth:`load` would."""
        return (_unpickle, (self._core.save_state(),))

    @property
    def config(self) -> SlamConfig:
        """The configuration."""
        return self._config

    @property
    def laser(self) -> LaserSpec:
        """The laser geometry: the one given to the constructor, or the last step's
        ``laser``."""
        return self._laser

    @property
    def steps(self) -> int:
        """Number of accepted ``step`` calls."""
        return self._core.step_count

    @property
    def processed_scans(self) -> int:
        """Number of scans the filter processed (passed the update gate)."""
        return self._core.processed_count

    def step(
        self,
        ranges: np.ndarray | Sequence[float],
        odom: Sequence[float],
        stamp: float | None = None,
        *,
        laser: LaserSpec | None = None,
    ) -> Pose:
        """Feeds one scan and the odometry pose at which it was taken.

        Args:
            ranges: 1-D array of ``laser.count`` ranges in metres (float32 or float64; ints
                are accepted). NaN, ±inf and values <= range_min or >= range_max are "no return".
            odom: the robot's odometry pose (x m, y m, theta rad) in the odometry frame.
            stamp: time in seconds, non-decreasing; ``None`` uses the step's index.
            laser: this scan's laser geometry, when it is not :attr:`laser` (a driver whose
                beam count or angles change from scan to scan); it becomes :attr:`laser` for
                the steps after it. ``None``: :attr:`laser`.

        Returns:
            The best particle's pose in the map frame.

        Raises:
            TypeError, ValueError: on bad input; the filter is then unchanged.
        """
        if laser is not None and not isinstance(laser, LaserSpec):
            raise TypeError(f"laser must be a LaserSpec or None, got {type(laser).__name__}")
        new_laser = laser if laser is not None and laser != self._laser else None
        beams = (new_laser or self._laser).count
        arr = np.asarray(ranges)
        if arr.dtype.kind not in "fiu":
            raise TypeError(
                f"ranges must be a numeric array (float32/float64), got dtype {arr.dtype}"
            )
        if arr.ndim != 1:
            raise ValueError(f"ranges must be 1-D with {beams} values, got shape {arr.shape}")
        o = _as_pose(odom, "odom")
        if stamp is None:
            t = float(self.steps)
        else:
            if isinstance(stamp, bool) or not isinstance(
                stamp, (int, float, np.integer, np.floating)
            ):
                raise TypeError(f"stamp must be a number of seconds, got {stamp!r}")
            t = as_float(stamp)
        # The core checks the rest (the beam count, finite odometry and stamp, stamps that do
        # not decrease, a map within bounds) before it changes anything.
        geometry = None if new_laser is None else core_laser(new_laser)
        x, y, th = self._core.step(np.ascontiguousarray(arr, dtype=np.float64), o, t, geometry)
        if new_laser is not None:
            self._laser = new_laser
        return Pose(x, y, th)

    @property
    def last_reading(self) -> tuple[float, Pose] | None:
        """The stamp (seconds) and odometry pose of the last accepted :meth:`step`, as given;
        ``None`` before the first. A run resumed from a state file starts from here: a later
        stamp is required, and the odometry goes on from this pose."""
        last = self._core.last_reading()
        if last is None:
            return None
        return last[0], Pose(*last[1])

    @property
    def pose(self) -> Pose:
        """The best particle's current pose (map frame): what the last :meth:`step` returned;
        before any step the initial pose (the origin when none was given)."""
        now = self._core.current_pose()
        if now is None:
            return self._initial_pose
        return Pose(*now)

    def map(self) -> OccupancyGrid:
        """The best particle's occupancy grid, cropped to the observed area."""
        data, prob, res, ox, oy = self._core.map()
        return OccupancyGrid(data, res, (ox, oy, 0.0), probabilities=prob)

    def trajectory(
        self, particle: int | None = None, *, between: TrajectoryMode = "smoothed"
    ) -> np.ndarray:
        """(n, 4) array of stamp s, x m, y m, theta rad for every step so far, along the current
        best particle's path (or particle ``particle``'s).

        ``between`` says what the steps get, in particular those the filter did not process
        (the update gate held them back):

        - ``"forward"``: odometry from the lineage's last processed pose; processed steps keep
          the filter's pose. (:meth:`step` returned this for the particle that was best at
          the time; the lineage is today's best particle's, so with several particles the
          two can differ.)
        - ``"interpolated"``: odometry from the processed steps around it, with the correction
          the next processed scan made (its map pose against its odometry) spread over the
          motion in between, in proportion to path length plus rotation (rotation counted at
          ``linear_update / angular_update`` metres per radian). Steps after the last processed
          one follow odometry.
        - ``"smoothed"`` (the default): the interpolated trajectory, then the least-squares
          fit of every step to odometry and to the processed poses (which move too, by about
          their own error), with the noise given by the ``smoother_*`` fields of
          :class:`SlamConfig`. Odometry is precise over short stretches and the processed
          poses over long ones; the fit keeps both.
        """
        if between not in TRAJECTORY_MODES:
            raise ValueError(f"between must be one of {TRAJECTORY_MODES}, got {between!r}")
        if particle is not None:
            if isinstance(particle, bool) or not isinstance(particle, (int, np.integer)):
                raise TypeError(f"particle must be an int index, got {particle!r}")
            if not 0 <= particle < self._config.particles:
                raise ValueError(
                    f"particle index {particle} out of range (the filter has "
                    f"{self._config.particles} particles)"
                )
            particle = int(particle)
        return self._core.trajectory(particle, between)

    def particles(self) -> ParticleSet:
        """The particles' current poses and normalised weights."""
        poses, weights = self._core.particles()
        return ParticleSet(poses, weights)

    def diagnostics(self) -> Diagnostics:
        """What the filter did at the last step."""
        return Diagnostics(**self._core.diagnostics())

    def loop_closures(self) -> list[LoopClosure]:
        """The loop closures accepted so far, oldest first (none without ``loop_closure``)."""
        return [
            LoopClosure(a, b, sa, sb, Pose(*rel), score)
            for a, b, sa, sb, rel, score in self._core.loop_closures()
        ]

    def loop_rejections(self) -> int:
        """Loop-closure candidates rejected so far."""
        return self._core.loop_rejections()

    def map_memory_bytes(self) -> int:
        """Bytes of map memory held by all particles (tiles shared by particles counted once)."""
        return self._core.map_memory_bytes()

    def __repr__(self) -> str:
        return (
            f"FusionSlam(method={self._config.method!r}, particles={self._config.particles}, "
            f"steps={self.steps}, processed={self.processed_scans})"
        )


def _unpickle(data: bytes) -> FusionSlam:
    """The filter of a pickled :class:`FusionSlam` (see :meth:`FusionSlam.__reduce__`)."""
    return FusionSlam._from_state(data)
