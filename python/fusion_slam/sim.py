"""A 2D TurtleBot lidar simulator with ground truth (Rust core: ``crates/sim2d``).

>>> from fusion_slam.sim import Simulator
>>> sim = Simulator("turtlebot3_world", seed=1)
>>> frames = list(sim.run(duration=2.0))
>>> len(frames), frames[0].ranges.shape
(11, (360,))

Every :meth:`Simulator.run` starts from the world's spawn pose at time 0 with fresh noise, so
the same simulator, route and seed always give the same frames. Units: metres, radians,
seconds. The models (odometry noise, lidar, collisions, route follower, true grid) are
documented in the Rust crate ``sim2d`` (``cargo doc -p sim2d``).
"""

from __future__ import annotations

import math
import os
from collections.abc import Iterable, Iterator, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

import numpy as np
from numpy.typing import ArrayLike

from fusion_slam import _core
from fusion_slam.grid import OccupancyGrid
from fusion_slam.io.carmen.flaser import FLASER_RANGE_MAX, is_flaser_fan
from fusion_slam.io.carmen.writer import (
    FLASER_FIELDS,
    ODOM_FIELDS,
    ROBOTLASER1_FIELDS,
    TRUEPOS_FIELDS,
    flaser_line,
    odom_line,
    robotlaser1_line,
    truepos_line,
    write_carmen_lines,
)
from fusion_slam.laser import LaserSpec

__all__ = ["Frame", "Simulator"]

Pose = tuple[float, float, float]

_HOSTNAME = "sim2d"
"""The hostname of the CARMEN logs :meth:`Simulator.write_carmen` writes."""
_POSE_DECIMALS = 9
_RANGE_DECIMALS = 4
"""Their decimals of poses and ranges: a simulated log keeps more than CARMEN's ``%f``."""


@dataclass(frozen=True, eq=False)
class Frame:
    """One lidar frame of a simulated run.

    Attributes:
        index: frame number since the start of the run (0 at time 0).
        stamp: simulated time, seconds.
        ranges: float32 ranges, metres, one per beam (read-only); ``+inf`` = no return.
        odom: the robot's wheel odometry (x m, y m, theta rad), drifting with the noise model.
        truth: the robot's true pose (x m, y m, theta rad).
        command: velocity command at the frame (linear m/s, angular rad/s).
    """

    index: int
    stamp: float
    ranges: np.ndarray
    odom: Pose
    truth: Pose
    command: tuple[float, float]


def _pose(row: np.ndarray) -> Pose:
    return (float(row[0]), float(row[1]), float(row[2]))


class Simulator:
    """A simulated differential-drive robot with a 2D lidar in a static world.

    Args:
        world: a built-in world name (see :meth:`worlds`) or a path to a JSON world file.
        robot: robot preset (``"burger"``: TurtleBot3 Burger).
        lidar: lidar preset, ``"lds01"`` (TurtleBot3 LDS-01, 360° at 1°, 0.12–3.5 m, 5 Hz) or
            ``"utm30lx"`` (Hokuyo UTM-30LX, 270° at 0.25°, 0.1–30 m, 40 Hz).
        seed: seed of all noise (non-negative int).
        range_noise: lidar range noise standard deviation, metres; ``None`` keeps the preset's
            (0.01 m), ``0.0`` gives exact ranges.
        odom_noise: odometry error; ``None`` keeps the preset's model, a number scales every
            term of it (``0.0`` = odometry equals the truth, ``2.0`` = twice the errors), a
            mapping sets terms: ``slip_std`` (√m), ``left_radius_error``,
            ``right_radius_error``, ``separation_error`` (relative).
        laser_offset: the laser's pose on the robot (x m, y m, yaw rad); default the centre.
        controller: route follower tuning: ``cruise_speed`` (m/s, default 0.2),
            ``max_turn_rate`` (rad/s, 0.8), ``heading_gain``, ``turn_in_place_above`` (rad),
            ``approach_gain``, ``goal_tolerance`` (m), ``stall_timeout`` (s).

    Raises:
        ValueError: unknown world or preset, a world file that does not parse, out-of-range
            parameters.
        TypeError: arguments of the wrong type.
    """

    def __init__(
        self,
        world: str | os.PathLike[str] = "turtlebot3_house",
        robot: str = "burger",
        lidar: str = "lds01",
        seed: int = 0,
        range_noise: float | None = None,
        odom_noise: float | Mapping[str, float] | None = None,
        laser_offset: tuple[float, float, float] | None = None,
        controller: Mapping[str, float] | None = None,
    ) -> None:
        if isinstance(world, str) and world in _core.Simulator.builtin_worlds():
            world_arg = world
        elif isinstance(world, (str, os.PathLike)):
            path = Path(world)
            if not path.is_file():
                raise ValueError(
                    f"unknown world {str(world)!r}: not a built-in world "
                    f"({', '.join(self.worlds())}) nor a JSON file"
                )
            try:
                world_arg = path.read_text(encoding="utf-8-sig")  # a BOM is not JSON
            except (OSError, UnicodeDecodeError) as exc:
                raise ValueError(f"cannot read world file {path}: {exc}") from None
            if not world_arg.lstrip().startswith("{"):
                raise ValueError(f"world file {path} is not a JSON object")
        else:
            raise TypeError(f"world must be a name or a path, got {type(world).__name__}")
        for name, value in (("robot", robot), ("lidar", lidar)):
            if not isinstance(value, str):
                raise TypeError(f"{name} must be a preset name, got {type(value).__name__}")
        if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)):
            raise TypeError(f"seed must be an int, got {type(seed).__name__}")
        if not 0 <= seed < 2**64:
            raise ValueError(f"seed must be in [0, 2**64), got {seed}")
        if range_noise is not None:
            range_noise = _number("range_noise", range_noise)
        if odom_noise is not None and not isinstance(odom_noise, Mapping):
            odom_noise = _number("odom_noise", odom_noise)
        if laser_offset is not None:
            if len(laser_offset) != 3:
                raise ValueError("laser_offset must be (x, y, yaw)")
            laser_offset = tuple(_number("laser_offset", v) for v in laser_offset)  # type: ignore[assignment]
        self._args: dict[str, Any] = dict(
            world=world_arg,
            robot=robot,
            lidar=lidar,
            seed=int(seed),
            range_noise=range_noise,
            odom_noise=dict(odom_noise) if isinstance(odom_noise, Mapping) else odom_noise,
            laser_offset=laser_offset,
            controller=dict(controller) if controller is not None else None,
        )
        self._core = _core.Simulator(**self._args)
        self._last_run: _core.Simulator | None = None
        self._last_waypoints: list[tuple[float, float]] = []

    @staticmethod
    def worlds() -> list[str]:
        """Names of the built-in worlds."""
        return list(_core.Simulator.builtin_worlds())

    @staticmethod
    def world_json(name: str) -> str:
        """The JSON text of the built-in world ``name`` (see :meth:`worlds`; the format is
        ``crates/sim2d/src/world_file.rs``). The files live in ``crates/sim2d/worlds/`` and are
        built into the compiled module. Raises ``ValueError`` for an unknown name."""
        return _core.Simulator.builtin_world_json(name)

    @property
    def world(self) -> str:
        """The world's name."""
        return self._core.world_name

    @property
    def spawn(self) -> Pose:
        """Spawn pose (x m, y m, yaw rad)."""
        return self._core.spawn

    @property
    def bounds(self) -> tuple[tuple[float, float], tuple[float, float]]:
        """((min_x, min_y), (max_x, max_y)) of the world's surfaces, metres."""
        return self._core.bounds

    @property
    def explore_route(self) -> list[tuple[float, float]] | None:
        """The world's exploration route (waypoints, metres), ``None`` if it has none."""
        return self._core.explore_route

    @property
    def skipped_waypoints(self) -> list[tuple[float, float]]:
        """The waypoints (x m, y m) the last :meth:`run` gave up on so far: the robot made no
        progress towards them for ``stall_timeout`` seconds (the follower does not plan around
        obstacles). Empty before any run."""
        if self._last_run is None:
            return []
        return [self._last_waypoints[i] for i in self._last_run.skipped_waypoints]

    @property
    def seed(self) -> int:
        """The seed."""
        return self._core.seed

    @property
    def rate(self) -> float:
        """Frame (lidar) rate, Hz."""
        return float(self._core.lidar["rate_hz"])

    @property
    def robot(self) -> dict[str, float | str]:
        """Robot parameters (metres, m/s, rad/s)."""
        return dict(self._core.robot)

    @property
    def odom_noise(self) -> dict[str, float]:
        """The odometry error model in use (see the class docs)."""
        return dict(self._core.odom_noise)

    @property
    def range_noise(self) -> float:
        """Lidar range noise standard deviation in use, metres."""
        return float(self._core.lidar["range_noise_std"])

    @property
    def laser(self) -> LaserSpec:
        """The lidar's beam geometry, range limits and mounting pose."""
        d = self._core.lidar
        return LaserSpec(
            angle_min=d["angle_min"],
            angle_increment=d["angle_increment"],
            count=d["count"],
            range_min=d["range_min"],
            range_max=d["range_max"],
            offset=tuple(d["offset"]),
        )

    def run(
        self,
        route: Literal["explore"] | Sequence[tuple[float, float]] = "explore",
        duration: float | None = None,
        batch: int = 64,
    ) -> Iterator[Frame]:
        """Drives a route from the spawn pose and yields a frame at every lidar period.

        Args:
            route: ``"explore"`` (the world's exploration route, which covers it and closes at
                least one loop) or a list of (x, y) waypoints in metres. A waypoint the robot
                cannot get closer to for ``stall_timeout`` seconds (behind a wall) is skipped.
            duration: at most this many simulated seconds (the frame at ``duration`` is
                included); ``None`` runs until the route is done.
            batch: frames simulated per call into the core (their scans are ray cast in
                parallel, without the GIL).

        Yields:
            :class:`Frame` objects, the first at time 0.
        """
        waypoints = _waypoints(route)
        if duration is not None:
            duration = _number("duration", duration)
            if duration < 0:
                raise ValueError(f"duration must be >= 0 seconds, got {duration}")
        if isinstance(batch, bool) or not isinstance(batch, (int, np.integer)) or batch < 1:
            raise ValueError(f"batch must be an int >= 1, got {batch!r}")
        core = _core.Simulator(**self._args)
        core.start(waypoints, duration)
        self._last_run = core
        self._last_waypoints = [
            (float(x), float(y)) for x, y in (waypoints or self.explore_route or [])
        ]
        return self._frames(core, int(batch))

    @staticmethod
    def _frames(core: _core.Simulator, batch: int) -> Iterator[Frame]:
        while not core.finished:
            index, stamp, ranges, odom, truth, command = core.next_frames(batch)
            ranges.flags.writeable = False
            for i in range(len(stamp)):
                yield Frame(
                    index=int(index[i]),
                    stamp=float(stamp[i]),
                    ranges=ranges[i],
                    odom=_pose(odom[i]),
                    truth=_pose(truth[i]),
                    command=(float(command[i, 0]), float(command[i, 1])),
                )

    def scan_at(self, pose: tuple[float, float, float], index: int = 0) -> np.ndarray:
        """One scan (float32 ranges, metres) with the robot at ``pose`` (x m, y m, theta rad),
        with the range noise of frame ``index``."""
        x, y, theta = (_number("pose", v) for v in pose)
        if isinstance(index, bool) or not isinstance(index, (int, np.integer)):
            raise TypeError(f"index must be an int frame number, got {index!r}")
        if not 0 <= index < 2**63:
            raise ValueError(f"index must be a frame number >= 0, got {index}")
        return self._core.scan_at((x, y, theta), int(index))

    def true_grid(self, resolution: float = 0.05, margin: float = 0.5) -> OccupancyGrid:
        """The world rasterised into an occupancy grid.

        A cell is occupied (100) when its square touches a surface (wall face, obstacle
        outline); free (0) when it is not occupied and connected to the spawn cell through
        unoccupied cells (the open space around the spawn); unknown (-1) otherwise (inside
        solid obstacles, space sealed off from the spawn). The grid covers the world's
        bounds plus ``margin`` metres; row 0 is the lowest y.
        """
        resolution = _number("resolution", resolution)
        margin = _number("margin", margin)
        data, res, ox, oy = self._core.true_grid(resolution, margin)
        return OccupancyGrid(data, res, (ox, oy, 0.0))

    def distance_to_surface(self, points: ArrayLike) -> np.ndarray:
        """Distance (metres) from each point of an (n, 2) array to the nearest true surface."""
        return self._core.distance_to_surface(_points(points))

    def inside_obstacle(self, points: ArrayLike) -> np.ndarray:
        """Whether each point of an (n, 2) array lies inside a solid obstacle."""
        return self._core.inside_obstacle(_points(points))

    def write_carmen(
        self,
        path: str | os.PathLike[str],
        frames: Iterable[Frame],
        laser_message: Literal["auto", "flaser", "robotlaser1"] = "auto",
    ) -> Path:
        """Writes frames as a CARMEN log: per frame an ``ODOM``, a ``TRUEPOS`` and a laser line.

        The laser line is ``FLASER`` when the beam geometry is one FLASER readers assume
        (180 or 360 beams from −90° over 180°, or 181 / 361 including +90°), else
        ``ROBOTLASER1``, which carries its own geometry (``"auto"``, the default; the LDS-01
        and UTM-30LX presets give ``ROBOTLASER1``). ``"flaser"`` forces FLASER anyway (a
        reader will then assume the 180° geometry). As in raw logs, both pose triples of the
        laser line hold the odometry pose (ROBOTLASER1's laser pose: odometry ⊕ laser offset).
        ``TRUEPOS`` holds the true pose and the odometry pose.

        No-return beams (``+inf``) are written as ``range_max`` in ROBOTLASER1 (whose
        ``max_range`` field is ``range_max``: readers treat readings >= it as no return) and
        as ``max(range_max, 50.0)`` in FLASER (which has no range field; 50 m is the
        no-return threshold of :mod:`fusion_slam.io.carmen`). Timestamps are the simulated
        time in seconds; the hostname is ``sim2d``.
        """
        if laser_message not in ("auto", "flaser", "robotlaser1"):
            raise ValueError(
                f"laser_message must be 'auto', 'flaser' or 'robotlaser1', got {laser_message!r}"
            )
        laser = self.laser
        use_flaser = laser_message == "flaser" or (
            laser_message == "auto" and _is_flaser_geometry(laser)
        )
        lines = [
            f"# CARMEN log written by fusion_slam.sim: world {self.world}, seed {self.seed}",
            "# units: metres, radians, seconds (simulated time)",
            f"# {ODOM_FIELDS}",
            f"# {TRUEPOS_FIELDS}",
        ]
        if use_flaser:
            no_return = max(laser.range_max, FLASER_RANGE_MAX)
            lines.append(f"# {FLASER_FIELDS}; no return = {no_return:g} m")
        else:
            lines.append(f"# {ROBOTLASER1_FIELDS}; no return = max_range = {laser.range_max:g} m")
        for frame in frames:
            if frame.ranges.shape != (laser.count,):
                raise ValueError(
                    f"frame {frame.index} has {frame.ranges.shape} ranges, the laser {laser.count}"
                )
            tv, rv = frame.command
            lines.append(
                odom_line(frame.odom, tv, rv, frame.stamp, _HOSTNAME, pose_decimals=_POSE_DECIMALS)
            )
            lines.append(
                truepos_line(
                    frame.truth, frame.odom, frame.stamp, _HOSTNAME, pose_decimals=_POSE_DECIMALS
                )
            )
            if use_flaser:
                line = flaser_line(
                    frame.ranges,
                    frame.odom,
                    frame.odom,
                    frame.stamp,
                    _HOSTNAME,
                    range_decimals=_RANGE_DECIMALS,
                    no_return=no_return,
                    cap=no_return,
                    pose_decimals=_POSE_DECIMALS,
                )
            else:
                line = robotlaser1_line(
                    laser,
                    frame.ranges,
                    frame.odom,
                    tv,
                    rv,
                    frame.stamp,
                    _HOSTNAME,
                    accuracy=self.range_noise,
                    range_decimals=_RANGE_DECIMALS,
                    pose_decimals=_POSE_DECIMALS,
                )
            lines.append(line)
        return write_carmen_lines(path, lines)


def _is_flaser_geometry(laser: LaserSpec) -> bool:
    """Whether a FLASER reader's assumed beam angles (180° from −90°) are this laser's."""
    return (
        laser.count >= 2
        and not any(laser.offset)
        and is_flaser_fan(laser, start_tol=1e-9, increment_tol=1e-12)
    )


def _number(name: str, value: object) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise TypeError(f"{name} must be a number, got {type(value).__name__}")
    v = float(value)
    if not math.isfinite(v):
        raise ValueError(f"{name} must be finite, got {v}")
    return v


def _points(points: ArrayLike) -> np.ndarray:
    arr = np.asarray(points, dtype=np.float64)
    if arr.ndim != 2 or arr.shape[1] != 2:
        raise ValueError(f"points must have shape (n, 2), got {arr.shape}")
    return np.ascontiguousarray(arr)


def _waypoints(route: object) -> list[tuple[float, float]] | None:
    if isinstance(route, str):
        if route != "explore":
            raise ValueError(
                f"route must be 'explore' or a list of (x, y) waypoints, got {route!r}"
            )
        return None
    try:
        arr = np.asarray(route, dtype=np.float64)
    except (TypeError, ValueError):
        raise TypeError("route must be 'explore' or a list of (x, y) waypoints") from None
    if arr.ndim != 2 or arr.shape[1] != 2 or len(arr) == 0:
        raise ValueError(f"route waypoints must have shape (n, 2), n >= 1, got {arr.shape}")
    if not np.isfinite(arr).all():
        raise ValueError("route waypoints must be finite (metres)")
    return [(float(x), float(y)) for x, y in arr]
