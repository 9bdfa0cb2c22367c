"""Inputs of the pipeline: a CARMEN log, a ROS bag or a simulated run, as one scan sequence.

``open_source(spec)`` understands:

- ``sim:WORLD`` — a run of :class:`fusion_slam.sim.Simulator` in ``WORLD`` (a built-in world
  name, see ``Simulator.worlds()``), with ground truth: the true pose of every scan, the true
  occupancy grid and the exact distance to the true surface;
- a directory, or a file ending in ``.bag``, ``.db3`` or ``.mcap`` — a ROS 1 / ROS 2 bag
  (needs the ``bags`` extra);
- anything else — a CARMEN log, plain, gzip or bzip2 (detected from the content). When the log
  has ``TRUEPOS`` lines covering every scan (to within 0.1 s at the ends, see
  :func:`fusion_slam.io.read_carmen`), those are the ground truth.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

import numpy as np

from fusion_slam.grid import OccupancyGrid
from fusion_slam.io.records import LaserScanRecord
from fusion_slam.laser import LaserSpec
from fusion_slam.pipeline.errors import InputError
from fusion_slam.pipeline.latency import LatencyEstimate

__all__ = [
    "BagOptions",
    "Source",
    "SourceKind",
    "open_source",
    "is_bag_path",
    "SIM_PREFIX",
    "BAG_SUFFIXES",
]

SourceKind = Literal["carmen", "bag", "sim"]

SIM_PREFIX = "sim:"
"""Prefix of a simulator input, ``sim:WORLD``."""
BAG_SUFFIXES = (".bag", ".db3", ".mcap")
"""File name endings read as ROS bags."""


@dataclass(frozen=True)
class BagOptions:
    """How to read a ROS bag (see :func:`fusion_slam.io.read_bag`); ``None`` is the default.

    Attributes:
        scan_topic, odom_topic: the LaserScan and Odometry topics (the only one there is).
        odom_frame, base_frame: the odometry and robot frames for odometry from tf.
        tf_topic: the tf topic (``/tf``); static transforms are read from
            ``tf_topic + "_static"`` and ``/tf_static``.
        laser_offset: the laser's pose on the robot (x m, y m, yaw rad), overriding tf.
        laser_upside_down: whether the laser is upside down, overriding tf.
    """

    scan_topic: str | None = None
    odom_topic: str | None = None
    odom_frame: str | None = None
    base_frame: str | None = None
    tf_topic: str | None = None
    laser_offset: tuple[float, float, float] | None = None
    laser_upside_down: bool | None = None

    def given(self) -> dict[str, bool]:
        """Which options were given, by name (for the warning on a non-bag input)."""
        return {name: getattr(self, name) is not None for name in self.__dataclass_fields__}


@dataclass
class Source:
    """A scan sequence with whatever ground truth came with it.

    Attributes:
        name: the input as given (a path or ``sim:WORLD``).
        kind: ``"carmen"``, ``"bag"`` or ``"sim"``.
        scans: the scans in the order they were recorded; stamps as recorded (seconds, possibly
            jittering backwards in CARMEN logs).
        laser: the first scan's laser geometry; each scan carries its own, which differs
            from the scan before it at ``laser_changes`` scans (a driver whose beam count
            changes), and the filter takes each scan with its own.
        odometry: (m, 4) stamp s, x m, y m, theta rad: the odometry used to move a pose by the
            odometry increment (relations metric); the scans' own stamps and odometry.
        truth: (n, 3) true pose of every scan (x m, y m, theta rad), or ``None``.
        true_grid_at: the true occupancy grid at a resolution in metres (simulator only),
            else ``None``.
        surface_distance: exact distance (m) from world points (k, 2) to the true surface
            (simulator only), else ``None``.
        description: one line saying what was read.
        scan_latency: the scans' latency when the source knows it (seconds; the simulator
            stamps each scan when it is taken: 0), else ``None`` (estimate it).
    """

    name: str
    kind: SourceKind
    scans: list[LaserScanRecord]
    laser: LaserSpec
    odometry: np.ndarray
    truth: np.ndarray | None = None
    laser_changes: int = 0
    true_grid_at: Callable[[float], OccupancyGrid] | None = None
    surface_distance: Callable[[np.ndarray], np.ndarray] | None = None
    description: str = ""
    scan_latency: float | None = None
    latency_estimates: dict[tuple[Any, ...], LatencyEstimate] = field(
        default_factory=dict, repr=False, compare=False
    )
    """Estimates already made for this source, by the scan-matching settings used."""

    @property
    def stamps(self) -> np.ndarray:
        """The scans' stamps as recorded, seconds, shape (n,)."""
        return np.array([s.stamp for s in self.scans], dtype=np.float64)

    @property
    def scan_odometry(self) -> np.ndarray:
        """The scans' odometry poses, (n, 3): x m, y m, theta rad."""
        return np.array([s.odom for s in self.scans], dtype=np.float64).reshape(-1, 3)


def _first_laser(scans: list[LaserScanRecord], name: str) -> tuple[LaserSpec, int]:
    """The first scan's laser and the number of scans whose laser differs from the one
    before (with a warning when there are any)."""
    if not scans:
        raise InputError(f"{name}: no laser scans found (is it a CARMEN log or a ROS bag?)")
    changes = sum(1 for a, b in zip(scans, scans[1:], strict=False) if a.laser != b.laser)
    if changes:
        counts = sorted({s.laser.count for s in scans})
        beams = f"{counts[0]}" if len(counts) == 1 else f"{counts[0]}–{counts[-1]}"
        warnings.warn(
            f"{name}: the laser geometry changes at {changes} of {len(scans)} scans "
            f"({beams} beams); each scan is used with its own",
            UserWarning,
            stacklevel=3,
        )
    return scans[0].laser, changes


def _odometry_table(scans: list[LaserScanRecord]) -> np.ndarray:
    return np.array([(s.stamp, *s.odom) for s in scans], dtype=np.float64).reshape(-1, 4)


def _truth_of(scans: list[LaserScanRecord]) -> np.ndarray | None:
    """The true pose of every scan, or ``None`` (with a warning when only some have one:
    ATE, RPE and the run's initial pose need all of them)."""
    from fusion_slam.io.carmen import TRUEPOS_EXTRAPOLATION_S

    covered = [i for i, s in enumerate(scans) if s.truth is not None]
    if scans and len(covered) == len(scans):
        return np.array([s.truth for s in scans], dtype=np.float64).reshape(-1, 3)
    if covered:
        first, last = scans[covered[0]].stamp, scans[covered[-1]].stamp
        warnings.warn(
            f"ground truth (TRUEPOS) covers {len(covered)} of {len(scans)} scans, those from "
            f"{first:.3f} to {last:.3f} s; it needs to cover every scan, so none is used "
            f"(a scan more than {TRUEPOS_EXTRAPOLATION_S:g} s outside the TRUEPOS stamps has "
            "no true pose to compare with)",
            UserWarning,
            stacklevel=3,
        )
    return None


def _open_carmen(path: Path, name: str, odometry: str = "auto", on_error: str = "raise") -> Source:
    from fusion_slam._compressed import compression_of
    from fusion_slam.io.carmen import ODOMETRY_MODES, read_carmen

    if odometry not in ODOMETRY_MODES:
        # Checked here: read_carmen's ValueError would read as a malformed log below.
        raise InputError(
            f"CARMEN odometry must be one of {', '.join(ODOMETRY_MODES)}, got {odometry!r}"
        )
    if on_error not in ("raise", "skip"):
        raise InputError(f"CARMEN on_error must be 'raise' or 'skip', got {on_error!r}")
    named_as = {".gz": "gzip", ".bz2": "bzip2"}.get(path.suffix.lower())
    mislabelled = (
        f", and despite its name the file is not {named_as}-compressed"
        if named_as and compression_of(path) != named_as
        else ""
    )
    try:
        log = read_carmen(path, odometry=odometry, on_error=on_error)  # type: ignore[arg-type]
    except UnicodeDecodeError:
        raise InputError(f"{name}: not a CARMEN log (binary content){mislabelled}") from None
    except (EOFError, OSError, ValueError) as exc:
        # OSError also covers corrupt gzip/bzip2 streams. The reader's messages name the file.
        text = str(exc)
        where = "" if text.startswith(str(path)) else f"{name}: cannot read as a CARMEN log: "
        raise InputError(f"{where}{text}{mislabelled}") from None
    if not log.scans and mislabelled:
        raise InputError(f"{name}: no laser scans found{mislabelled}")
    laser, changes = _first_laser(log.scans, name)
    extra = f" (the laser changing at {changes} scans)" if changes else ""
    extra += f", {log.out_of_order_scans} out-of-order stamps" if log.out_of_order_scans else ""
    if log.interpolated_odometry:
        extra += f", odometry interpolated at {log.interpolated_odometry} scan stamps"
    if log.skipped.get("malformed"):
        extra += f", {log.skipped['malformed']} malformed line(s) skipped"
    if log.skipped.get("truncated"):
        extra += ", its cut-short last line skipped"
    return Source(
        name=name,
        kind="carmen",
        scans=log.scans,
        laser=laser,
        odometry=_odometry_table(log.scans),
        truth=_truth_of(log.scans),
        laser_changes=changes,
        description=f"CARMEN log: {len(log.scans)} scans x {laser.count} beams{extra}",
    )


def _open_bag(path: Path, name: str, options: BagOptions) -> Source:
    from fusion_slam.io.rosbag import read_bag

    try:
        bag = read_bag(
            path,
            scan_topic=options.scan_topic,
            odom_topic=options.odom_topic,
            odom_frame=options.odom_frame,
            base_frame=options.base_frame,
            tf_topic=options.tf_topic or "/tf",
            laser_offset=options.laser_offset,
            laser_upside_down=options.laser_upside_down,
        )
    except ImportError as exc:
        raise InputError(str(exc).splitlines()[0]) from None
    except (OSError, ValueError, KeyError) as exc:  # read_bag turns rosbags' errors to these
        raise InputError(f"{name}: cannot read as a ROS bag: {exc}") from None
    if not bag.scans and bag.dropped_scans:
        span = bag.odometry[:, 0] if bag.odometry.size else None
        within = f" ({span[0]:.3f} to {span[-1]:.3f} s)" if span is not None else ""
        raise InputError(
            f"{name}: all {bag.dropped_scans} scans on {bag.scan_topic} lie outside the "
            f"odometry's time span{within}; check that the scans and the odometry share a clock"
        )
    laser, changes = _first_laser(bag.scans, name)
    if bag.dropped_scans:
        warnings.warn(
            f"{name}: {bag.dropped_scans} scan(s) on {bag.scan_topic} lie outside the "
            "odometry's time span and were dropped",
            UserWarning,
            stacklevel=3,
        )
    if bag.skipped_odometry:
        warnings.warn(
            f"{name}: {bag.skipped_odometry} odometry message(s) from {bag.odometry_source} "
            "have a non-finite pose or stamp and were skipped",
            UserWarning,
            stacklevel=3,
        )
    if bag.laser_offset_source.startswith("none"):
        tf = options.tf_topic or "/tf"
        topics = ", ".join(dict.fromkeys([tf, f"{tf}_static", "/tf_static"]))
        warnings.warn(
            f"{name}: no transform of the laser's frame found on {topics}; the laser is taken "
            "to sit upright at the robot's origin (--laser-offset X,Y,YAW and "
            "--laser-upside-down yes|no set it)",
            UserWarning,
            stacklevel=3,
        )
    return Source(
        name=name,
        kind="bag",
        scans=bag.scans,
        laser=laser,
        laser_changes=changes,
        odometry=_odometry_table(bag.scans),
        description=(
            f"ROS bag: {len(bag.scans)} scans on {bag.scan_topic}, odometry from "
            f"{bag.odometry_source}, "
            + (
                "laser offset zero (no transform of the laser's frame found)"
                if bag.laser_offset_source.startswith("none")
                else f"laser offset from {bag.laser_offset_source}"
            )
        ),
    )


def _open_sim(
    world: str,
    name: str,
    *,
    seed: int,
    duration: float | None,
    route: str | Sequence[tuple[float, float]],
) -> Source:
    try:
        from fusion_slam.sim import Simulator
    except ImportError as exc:
        raise InputError(f"the simulator is not available in this build: {exc}") from None
    if not world:
        raise InputError(f"{name}: give a world, e.g. sim:turtlebot3_house")
    worlds = list(Simulator.worlds())
    if world not in worlds and not Path(world).is_file():
        raise InputError(f"unknown simulator world {world!r}; known worlds: {', '.join(worlds)}")
    if duration is not None and not (math.isfinite(duration) and duration > 0):
        raise InputError(f"duration must be a positive number of seconds, got {duration}")
    try:
        sim: Any = Simulator(world=world, seed=seed)
        laser = sim.laser
        scans = [
            LaserScanRecord(
                stamp=float(frame.stamp),
                ranges=np.asarray(frame.ranges, dtype=np.float32),
                odom=tuple(frame.odom),
                laser=laser,
                truth=tuple(frame.truth),
            )
            for frame in sim.run(route=route, duration=duration)
        ]
    except (ValueError, TypeError, KeyError) as exc:
        raise InputError(f"{name}: {exc}") from None
    if not scans:
        raise InputError(f"{name}: the simulation produced no scans")
    skipped = sim.skipped_waypoints
    if skipped:
        points = ", ".join(f"({x:g}, {y:g})" for x, y in skipped)
        warnings.warn(
            f"{name}: the robot gave up on {len(skipped)} waypoint(s), {points}: no progress "
            "towards them for the stall timeout (the route follower drives straight at each "
            "waypoint and does not plan around obstacles)",
            UserWarning,
            stacklevel=3,
        )
    return Source(
        name=name,
        kind="sim",
        scans=scans,
        laser=laser,
        odometry=_odometry_table(scans),
        truth=_truth_of(scans),
        true_grid_at=lambda resolution: sim.true_grid(resolution=resolution),
        surface_distance=sim.distance_to_surface,
        description=(
            f"simulated {world}, route {route!r}, seed {seed}: {len(scans)} scans over "
            f"{scans[-1].stamp - scans[0].stamp:.1f} s"
        ),
        scan_latency=0.0,
    )


def open_source(
    spec: str,
    *,
    sim_seed: int = 0,
    duration: float | None = None,
    route: str | Sequence[tuple[float, float]] = "explore",
    scan_topic: str | None = None,
    odom_topic: str | None = None,
    carmen_odometry: str = "auto",
    base_frame: str | None = None,
    carmen_on_error: str = "raise",
    odom_frame: str | None = None,
    tf_topic: str | None = None,
    laser_offset: tuple[float, float, float] | None = None,
    laser_upside_down: bool | None = None,
) -> Source:
    """Read or simulate an input (see the module docs).

    Args:
        spec: a CARMEN log path, a bag path, or ``sim:WORLD``.
        sim_seed: the simulator's seed (noise of ranges and odometry).
        duration: simulated seconds (``None``: until the route is done); simulator only.
        route: the simulator's route: ``explore`` or (x, y) waypoints in metres; simulator
            only.
        scan_topic, odom_topic: the LaserScan and Odometry topics of a bag (``None``: the only
            one there is); bags only.
        base_frame: a bag's robot frame for odometry from ``/tf`` (``None``: the only child
            of ``odom``); bags only.
        odom_frame: a bag's odometry frame on ``/tf`` (``None``: the parent of
            ``base_frame``, else ``odom``); bags only.
        tf_topic: a bag's tf topic (``None``: ``/tf``); bags only.
        laser_offset: a bag's laser pose on the robot (x m, y m, yaw rad) instead of tf's;
            bags only.
        laser_upside_down: whether a bag's laser is upside down, instead of what tf says;
            bags only.
        carmen_odometry: ``auto``, ``interpolate`` or ``as_logged``: the scans' odometry in a
            CARMEN log (see :func:`fusion_slam.io.read_carmen`); CARMEN logs only.
        carmen_on_error: ``raise`` (stop at a malformed line) or ``skip`` (skip and count
            such lines, see :func:`fusion_slam.io.read_carmen`); CARMEN logs only.

    Raises:
        InputError: missing file, unreadable or wrong format, unknown world, no scans.
    """
    bag = BagOptions(
        scan_topic, odom_topic, odom_frame, base_frame, tf_topic, laser_offset, laser_upside_down
    )
    bag_options = bag.given()
    if spec.startswith(SIM_PREFIX):
        _warn_ignored(bag_options, "bag", spec)
        return _open_sim(
            spec[len(SIM_PREFIX) :], spec, seed=sim_seed, duration=duration, route=route
        )
    _warn_ignored({"duration": duration is not None, "route": route != "explore"}, "sim:", spec)
    path = Path(spec)
    if not path.exists():
        raise InputError(f"input not found: {spec}")
    if path.is_dir() and not (path / "metadata.yaml").is_file():
        raise InputError(
            f"{spec}: a directory, but not a ROS 2 bag (it has no metadata.yaml); give a "
            "CARMEN log, a ROS 1 .bag, a ROS 2 bag directory or sim:WORLD"
        )
    if is_bag_path(path):
        carmen_options = {
            "carmen_odometry": carmen_odometry != "auto",
            "carmen_on_error": carmen_on_error != "raise",
        }
        _warn_ignored(carmen_options, "CARMEN", spec)
        return _open_bag(path, spec, bag)
    _warn_ignored(bag_options, "bag", spec)
    return _open_carmen(path, spec, carmen_odometry, carmen_on_error)


def is_bag_path(path: Path) -> bool:
    """Whether :func:`open_source` reads ``path`` as a ROS bag (a directory, or a bag file
    suffix) rather than as a CARMEN log."""
    return path.is_dir() or path.suffix.lower() in BAG_SUFFIXES


def _warn_ignored(given: dict[str, bool], kind: str, spec: str) -> None:
    """Warns about the options that were given but do not apply to this kind of input."""
    names = [name for name, was_given in given.items() if was_given]
    if names:
        verb = "apply" if len(names) > 1 else "applies"
        warnings.warn(
            f"{' and '.join(names)} only {verb} to {kind} inputs; ignored for {spec}",
            stacklevel=3,
        )
