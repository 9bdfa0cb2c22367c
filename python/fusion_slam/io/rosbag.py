"""ROS 1 (``.bag``) and ROS 2 (directory, sqlite3 or mcap) bags: laser scans with odometry.

Needs the optional ``rosbags`` package (``pip install fusion-slam[bags]``); nothing of ROS
itself. Reads ``sensor_msgs/LaserScan`` and takes odometry either from a ``nav_msgs/Odometry``
topic or from the ``odom → base`` transforms on ``/tf``; the odometry pose is linearly
interpolated (x, y, wrapped yaw) at each scan's stamp. The result is the same
:class:`~fusion_slam.io.records.LaserScanRecord` the CARMEN reader produces.

Choices:

- **Stamps** are the messages' header stamps; a zero header stamp is replaced by the time the
  message was recorded in the bag.
- **Scans outside the odometry's time span** by more than ``max_extrapolation`` seconds are
  dropped (counted in :attr:`BagLog.dropped_scans`); closer ones get the first/last pose.
- **Laser mounting pose** is ``laser_offset`` when given, else the transform from the base
  frame to the scan's ``frame_id`` through the tf tree (from ``/tf_static``, or a ``/tf``
  transform other than the odometry's, taken as constant at its first value), composed in 3-D
  (:mod:`fusion_slam.io._tf_tree`): a laser whose z axis points down (a roll or pitch of 180°)
  is upside down, and its scans get reversed beam angles (a negated ``angle_min`` and
  ``angle_increment``); one tilted more than 5° is refused. With no transform for the laser's
  frame in the bag the offset is zero. A transform that exists but cannot be joined to the
  robot's frame is an error, not a silent zero. Whether the laser is upside down comes from tf
  too, even with ``laser_offset``, unless ``laser_upside_down`` says. The source is reported in
  :attr:`BagLog.laser_offset_source`.
- **tf** is read from ``/tf`` and ``/tf_static`` (``tf_topic``, ``tf_topic + "_static"`` and
  ``/tf_static`` for a namespaced robot), as ``tf2_msgs/TFMessage`` or ROS 1's older
  ``tf/tfMessage``. With no ``odom`` frame on tf and one moving transform only, that one is
  the odometry.
- **Odometry** poses are projected on the plane (x, y, yaw); z, roll and pitch are ignored.
  Messages with a non-finite pose are skipped and counted (:attr:`BagLog.skipped_odometry`).
"""

from __future__ import annotations

import math
import os
import struct
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

import numpy as np

from fusion_slam.geometry import interpolate_poses, yaw_from_quaternion
from fusion_slam.io._tf_tree import PlanarMount, Rigid3, mount_in_base
from fusion_slam.io.records import LaserScanRecord
from fusion_slam.laser import LaserSpec

__all__ = ["BagLog", "read_bag"]

LASER_SCAN = "sensor_msgs/msg/LaserScan"
ODOMETRY = "nav_msgs/msg/Odometry"
TF_MESSAGES = ("tf2_msgs/msg/TFMessage", "tf/msg/tfMessage")
"""tf message types: tf2's, and the older ``tf/tfMessage`` of ROS 1 recordings (same fields)."""


@dataclass
class BagLog:
    """Scans and odometry read from a bag.

    Attributes:
        path: the bag read.
        scans: scans with interpolated odometry, in stamp order.
        odometry: the odometry used, shape (n, 4): stamp s, x m, y m, theta rad, stamp order.
        scan_topic: the LaserScan topic read.
        odometry_source: e.g. ``"/odom (nav_msgs/msg/Odometry)"`` or ``"/tf odom -> base_link"``.
        laser_offset_source: ``"argument"``, ``"tf base_link -> laser"`` (with
            ``" (upside down)"`` for a reversed laser) or ``"none found (zero)"``.
        dropped_scans: scans dropped for lying outside the odometry's time span.
        skipped_odometry: odometry messages (or odometry transforms) skipped for a
            non-finite pose or stamp.
    """

    path: Path
    scans: list[LaserScanRecord]
    odometry: np.ndarray
    scan_topic: str
    odometry_source: str
    laser_offset_source: str
    dropped_scans: int
    skipped_odometry: int = 0


@contextmanager
def _as_value_errors(bag_path: Path) -> Iterator[None]:
    """Turns what a damaged or non-bag file makes the reader raise (rosbags' own exception
    types, undecodable text in a metadata file, YAML and binary-layout errors) into
    ``ValueError`` naming the bag."""
    try:
        yield
    except Exception as exc:
        module = type(exc).__module__
        if module.startswith(("rosbags", "yaml", "ruamel")) or isinstance(
            exc, (UnicodeError, struct.error, EOFError)
        ):
            raise ValueError(
                f"{bag_path}: cannot read the bag ({type(exc).__name__}: {exc}); is it a ROS 1 "
                ".bag file or a ROS 2 bag directory, and whole?"
            ) from exc
        raise


def _require_rosbags() -> tuple[Any, Any, Any]:
    try:
        from rosbags.highlevel import AnyReader
        from rosbags.typesys import Stores, get_typestore
    except ImportError as exc:
        raise ImportError(
            "reading ROS bags needs the optional 'rosbags' package: "
            "pip install fusion-slam[bags]  (or: pip install rosbags)"
        ) from exc
    return AnyReader, Stores, get_typestore


def _stamp(header: Any, recorded_ns: int) -> float:
    sec, nanosec = int(header.stamp.sec), int(header.stamp.nanosec)
    if sec == 0 and nanosec == 0:
        return recorded_ns * 1e-9
    return sec + nanosec * 1e-9


def _frame(name: str) -> str:
    return name.lstrip("/")


def _planar(translation: Any, rotation: Any) -> tuple[float, float, float]:
    yaw = yaw_from_quaternion(rotation.x, rotation.y, rotation.z, rotation.w)
    return (float(translation.x), float(translation.y), float(yaw))


def _pick(kind: str, candidates: list[str], requested: str | None) -> str | None:
    if requested is not None:
        if requested not in candidates:
            article = "an" if kind[0] in "AEIOU" else "a"
            raise ValueError(
                f"topic {requested!r} is not {article} {kind} topic; {kind} topics: {candidates}"
            )
        return requested
    if len(candidates) > 1:
        option = {
            "LaserScan": "scan_topic= (--scan-topic)",
            "Odometry": "odom_topic= (--odom-topic)",
        }
        raise ValueError(
            f"several {kind} topics, choose one with {option.get(kind, 'its topic')}: "
            f"{sorted(candidates)}"
        )
    return candidates[0] if candidates else None


def read_bag(
    path: str | os.PathLike[str],
    *,
    scan_topic: str | None = None,
    odom_topic: str | None = None,
    odometry: Literal["auto", "topic", "tf"] = "auto",
    odom_frame: str | None = None,
    base_frame: str | None = None,
    tf_topic: str = "/tf",
    laser_offset: tuple[float, float, float] | None = None,
    laser_upside_down: bool | None = None,
    max_extrapolation: float = 0.1,
) -> BagLog:
    """Read laser scans and odometry from a ROS 1 or ROS 2 bag.

    Args:
        path: a ROS 1 ``.bag`` file or a ROS 2 bag directory.
        scan_topic: the LaserScan topic; auto-detected when the bag has exactly one.
        odom_topic: the Odometry topic; auto-detected when the bag has exactly one.
        odometry: ``"topic"`` (nav_msgs/Odometry), ``"tf"`` (``odom_frame → base_frame`` on
            ``tf_topic``) or ``"auto"`` (an Odometry topic if there is one, else tf).
        odom_frame: the odometry frame's name for ``"tf"`` (``None``: the parent of
            ``base_frame`` on tf when it has one, else ``odom``).
        base_frame: the robot's frame for ``"tf"``; auto-detected when ``odom_frame`` has a
            single child on tf. With an Odometry topic, its ``child_frame_id`` by default.
        tf_topic: the tf topic; its static transforms are on ``tf_topic + "_static"`` or
            ``/tf_static`` (``"/robot1/tf"`` reads ``/robot1/tf_static`` and ``/tf_static``).
        laser_offset: the laser's pose on the robot (x m, y m, yaw rad), overriding tf's.
        laser_upside_down: whether the laser is mounted upside down (its beams sweep
            clockwise in the robot's frame); ``None``: as tf says, upright without tf.
        max_extrapolation: seconds a scan may lie outside the odometry's span (else dropped).

    Raises:
        ImportError: ``rosbags`` is not installed.
        ValueError: no or ambiguous LaserScan/odometry source, no usable messages, a laser
            transform that cannot be joined to the robot's frame or is tilted.
    """
    any_reader, stores, get_typestore = _require_rosbags()
    laser_offset = _checked_arguments(odometry, max_extrapolation, laser_offset, laser_upside_down)
    bag_path = Path(path)
    if not bag_path.exists():
        raise FileNotFoundError(f"no bag at {bag_path}")
    if bag_path.is_dir() and not (bag_path / "metadata.yaml").is_file():
        raise ValueError(
            f"{bag_path}: a directory without metadata.yaml is not a ROS 2 bag; give a ROS 1 "
            ".bag file or a ROS 2 bag directory (the one holding metadata.yaml)"
        )
    if not tf_topic.startswith("/"):
        tf_topic = "/" + tf_topic  # bags store topics with their leading slash
    # A namespaced robot's static transforms may be on its own tf_static or on the global one.
    tf_static_topics = {tf_topic + "_static", "/tf_static"}

    typestore = get_typestore(stores.LATEST)
    with _as_value_errors(bag_path), any_reader([bag_path], default_typestore=typestore) as reader:
        topics = _choose_topics(
            reader, bag_path, scan_topic, odom_topic, odometry, tf_topic, tf_static_topics
        )
        messages = _read_messages(reader, topics, tf_static_topics, bag_path)

    if not messages.scans:
        raise ValueError(f"{bag_path}: topic {topics.scan} has no messages")
    odom, source, base, skipped_odometry = _odometry(
        messages, topics, odom_frame, base_frame, tf_topic, bag_path
    )
    messages.scans.sort(key=lambda item: item[0])
    stamps = np.array([s for s, _ in messages.scans])
    lo, hi = odom[0, 0] - max_extrapolation, odom[-1, 0] + max_extrapolation
    inside = (stamps >= lo) & (stamps <= hi)
    poses = interpolate_poses(odom[:, 0], odom[:, 1:4], stamps)
    odometry_described = source if topics.odom is not None else f"{source} on {tf_topic}"
    laser = _LaserMounting(
        _mount_parents(messages, base),
        base,
        odometry_described,
        laser_offset,
        laser_upside_down,
        bag_path,
    )
    scans: list[LaserScanRecord] = []
    specs: dict[tuple[Any, ...], LaserSpec] = {}
    for i, (stamp, msg) in enumerate(messages.scans):
        if not inside[i]:
            continue
        upside_down, offset = laser.mounting(_frame(msg.header.frame_id))
        ranges = np.asarray(msg.ranges, dtype=np.float32)
        spec = _laser_spec(msg, ranges.size, upside_down, offset, specs, topics.scan, bag_path)
        scans.append(
            LaserScanRecord(stamp=stamp, ranges=ranges, odom=tuple(poses[i].tolist()), laser=spec)
        )
    return BagLog(
        path=bag_path,
        scans=scans,
        odometry=odom,
        scan_topic=topics.scan,
        odometry_source=source,
        laser_offset_source=laser.offset_source or "none found (zero)",
        dropped_scans=int(np.count_nonzero(~inside)),
        skipped_odometry=skipped_odometry,
    )


def _checked_arguments(
    odometry: str,
    max_extrapolation: float,
    laser_offset: tuple[float, float, float] | None,
    laser_upside_down: bool | None,
) -> tuple[float, float, float] | None:
    """Refuses a bad argument of :func:`read_bag`; returns ``laser_offset`` as floats."""
    if odometry not in ("auto", "topic", "tf"):
        raise ValueError(f"odometry must be 'auto', 'topic' or 'tf', got {odometry!r}")
    if not max_extrapolation >= 0:
        raise ValueError(f"max_extrapolation must be >= 0 seconds, got {max_extrapolation}")
    if laser_offset is not None:
        laser_offset = _checked_offset(laser_offset)
    if laser_upside_down not in (None, True, False):
        raise ValueError(
            f"laser_upside_down must be True, False or None, got {laser_upside_down!r}"
        )
    return laser_offset


@dataclass(frozen=True)
class _Topics:
    """The topics read: the scans, the Odometry topic (``None``: odometry from tf), and the tf
    topics (the dynamic one and the static ones the bag has)."""

    scan: str
    odom: str | None
    tf: list[str]


def _choose_topics(
    reader: Any,
    bag_path: Path,
    scan_topic: str | None,
    odom_topic: str | None,
    odometry: str,
    tf_topic: str,
    tf_static_topics: set[str],
) -> _Topics:
    """The LaserScan topic, the odometry's source and the tf topics, as asked for or as the
    bag's only candidates; an error names the candidates when the choice is not clear."""
    by_type: dict[str, list[str]] = {}
    for conn in reader.connections:
        topics = by_type.setdefault(conn.msgtype, [])
        if conn.topic not in topics:
            topics.append(conn.topic)
    scan_name = _pick("LaserScan", by_type.get(LASER_SCAN, []), scan_topic)
    if scan_name is None:
        raise ValueError(f"{bag_path}: no sensor_msgs/LaserScan topic in the bag")
    odom_name: str | None = None
    if odometry in ("auto", "topic"):
        odom_name = _pick("Odometry", by_type.get(ODOMETRY, []), odom_topic)
        if odom_name is None and odometry == "topic":
            raise ValueError(f"{bag_path}: no nav_msgs/Odometry topic in the bag")
    all_tf = sorted({t for kind in TF_MESSAGES for t in by_type.get(kind, [])})
    tf_topics = [t for t in all_tf if t == tf_topic or t in tf_static_topics]
    if odom_name is None and tf_topic not in tf_topics:
        what = (
            f"no {tf_topic} topic"
            if odometry == "tf"
            else f"neither a nav_msgs/Odometry topic nor {tf_topic}"
        )
        others = f"; tf topics in the bag: {all_tf} (choose with tf_topic=, --tf-topic)"
        raise ValueError(f"{bag_path}: no odometry: {what} in the bag" + (others if all_tf else ""))
    return _Topics(scan_name, odom_name, tf_topics)


@dataclass
class _Messages:
    """What the chosen topics hold.

    Attributes:
        scans: (stamp s, LaserScan message), in bag order.
        odometry: the Odometry topic's planar poses (stamp s, x m, y m, theta rad).
        odometry_child: the Odometry messages' last non-empty ``child_frame_id``.
        dynamic: every planar pose of each (parent, child) transform on the tf topic.
        first_dynamic: the first usable 3-D transform of each (parent, child) on the tf topic.
        static: child → (parent, transform) of the static tf topics (the last one wins).
    """

    scans: list[tuple[float, Any]] = field(default_factory=list)
    odometry: list[tuple[float, float, float, float]] = field(default_factory=list)
    odometry_child: str | None = None
    dynamic: dict[tuple[str, str], list[tuple[float, float, float, float]]] = field(
        default_factory=dict
    )
    first_dynamic: dict[tuple[str, str], Rigid3] = field(default_factory=dict)
    static: dict[str, tuple[str, Rigid3]] = field(default_factory=dict)


def _read_messages(
    reader: Any, topics: _Topics, tf_static_topics: set[str], bag_path: Path
) -> _Messages:
    """Reads and sorts out the messages of the chosen topics."""
    wanted = {topics.scan, *topics.tf} | ({topics.odom} if topics.odom else set())
    connections = [c for c in reader.connections if c.topic in wanted]
    out = _Messages()
    for conn, recorded, rawdata in reader.messages(connections=connections):
        msg = reader.deserialize(rawdata, conn.msgtype)
        if conn.topic == topics.scan:
            out.scans.append((_stamp(msg.header, recorded), msg))
        elif conn.topic == topics.odom:
            pose = msg.pose.pose
            out.odometry.append(
                (_stamp(msg.header, recorded), *_planar(pose.position, pose.orientation))
            )
            out.odometry_child = _frame(msg.child_frame_id) or out.odometry_child
        else:
            for tf in msg.transforms:
                parent, child = _frame(tf.header.frame_id), _frame(tf.child_frame_id)
                if conn.topic in tf_static_topics:
                    out.static[child] = (parent, _rigid(tf, bag_path))
                    continue
                pair = (parent, child)
                out.dynamic.setdefault(pair, []).append(
                    (
                        _stamp(tf.header, recorded),
                        *_planar(tf.transform.translation, tf.transform.rotation),
                    )
                )
                if pair not in out.first_dynamic:
                    try:  # a broken one (e.g. odometry with a NaN pose) waits for the next
                        out.first_dynamic[pair] = _rigid(tf, bag_path)
                    except ValueError:
                        pass
    return out


def _odometry(
    messages: _Messages,
    topics: _Topics,
    odom_frame: str | None,
    base_frame: str | None,
    tf_topic: str,
    bag_path: Path,
) -> tuple[np.ndarray, str, str | None, int]:
    """The odometry in stamp order with its non-finite poses left out: ``(rows (n, 4), source
    description, the robot's frame (``None`` when unknown), poses left out)``."""
    if topics.odom is not None:
        source = f"{topics.odom} ({ODOMETRY})"
        base = _frame(base_frame) if base_frame else messages.odometry_child
        rows = messages.odometry
    else:
        odom_frame, base = _tf_odometry_frames(
            messages.dynamic, odom_frame, base_frame, tf_topic, bag_path
        )
        rows = messages.dynamic[(odom_frame, base)]
        source = f"{tf_topic} {odom_frame} -> {base}"
    odom = np.array(rows, dtype=np.float64).reshape(-1, 4)
    finite = np.isfinite(odom).all(axis=1)
    skipped = int(np.count_nonzero(~finite))
    odom = odom[finite]
    if not odom.size:
        detail = f" with a finite pose ({skipped} without)" if skipped else ""
        raise ValueError(f"{bag_path}: the odometry source {source} has no messages{detail}")
    return odom[np.argsort(odom[:, 0], kind="stable")], source, base, skipped


def _mount_parents(messages: _Messages, base: str | None) -> dict[str, tuple[str, Rigid3]]:
    """Mounting transforms, child → (parent, transform): /tf_static, else a /tf transform
    (other than the odometry itself) taken as constant at its first value."""
    parents = {
        child: (parent, transform)
        for (parent, child), transform in messages.first_dynamic.items()
        if child != base
    }
    parents.update(messages.static)
    return parents


class _LaserMounting:
    """How the scans of each laser frame sit on the robot: tf's mounting, or the
    ``laser_offset`` and ``laser_upside_down`` arguments where given. :attr:`offset_source`
    describes the last scan's (empty before the first)."""

    def __init__(
        self,
        parents: dict[str, tuple[str, Rigid3]],
        base: str | None,
        odometry_described: str,
        laser_offset: tuple[float, float, float] | None,
        laser_upside_down: bool | None,
        bag_path: Path,
    ) -> None:
        self.parents = parents
        self.base = base
        self.odometry_described = odometry_described
        self.laser_offset = laser_offset
        self.laser_upside_down = laser_upside_down
        self.bag_path = bag_path
        self.offset_source = ""
        self._mounts: dict[str, PlanarMount | None] = {}

    def mounting(self, frame: str) -> tuple[bool, tuple[float, float, float]]:
        """Whether a scan in ``frame`` is upside down, and its offset (x m, y m, yaw rad)."""
        if frame not in self._mounts:
            try:
                self._mounts[frame] = _laser_mount(
                    self.parents, self.base, frame, self.odometry_described
                )
            except ValueError as exc:
                if self.laser_offset is None:
                    raise ValueError(f"{self.bag_path}: {exc}") from None
                self._mounts[frame] = None  # the argument stands in for what tf cannot give
        mount = self._mounts[frame]
        tf_upside_down = mount is not None and mount.upside_down
        given = self.laser_upside_down
        upside_down = tf_upside_down if given is None else given
        if self.laser_offset is not None:
            offset = self.laser_offset
            self.offset_source = "argument"
        elif mount is None:
            offset, self.offset_source = (0.0, 0.0, 0.0), "none found (zero)"
        else:
            offset, self.offset_source = mount.offset, mount.description
        if given is not None:
            self.offset_source += (
                " (upside down, as given)" if upside_down else " (upright, as given)"
            )
        elif upside_down:
            self.offset_source += " (upside down)"
        return upside_down, offset


def _laser_spec(
    msg: Any,
    count: int,
    upside_down: bool,
    offset: tuple[float, float, float],
    specs: dict[tuple[Any, ...], LaserSpec],
    scan_topic: str,
    bag_path: Path,
) -> LaserSpec:
    """The beam geometry of a LaserScan message with ``count`` beams (reversed when upside
    down), one :class:`LaserSpec` per distinct geometry (kept in ``specs``)."""
    angle_min, increment = float(msg.angle_min), float(msg.angle_increment)
    if upside_down:
        angle_min, increment = -angle_min, -increment
    key = (
        angle_min,
        increment,
        count,
        float(msg.range_min),
        float(msg.range_max),
        offset,
    )
    spec = specs.get(key)
    if spec is None:
        try:
            spec = LaserSpec(*key)  # type: ignore[arg-type]
        except (ValueError, TypeError) as exc:
            raise ValueError(f"{bag_path}: bad LaserScan geometry on {scan_topic}: {exc}") from None
        specs[key] = spec
    return spec


def _checked_offset(offset: tuple[float, float, float]) -> tuple[float, float, float]:
    try:
        values = tuple(float(v) for v in offset)
    except (TypeError, ValueError):
        raise ValueError(f"laser_offset must be (x m, y m, yaw rad), got {offset!r}") from None
    if len(values) != 3 or not all(math.isfinite(v) for v in values):
        raise ValueError(
            f"laser_offset must be three finite numbers (x m, y m, yaw rad), got {offset!r}"
        )
    return (values[0], values[1], values[2])


def _rigid(tf: Any, bag_path: Path) -> Rigid3:
    try:
        return Rigid3.from_ros(tf.transform.translation, tf.transform.rotation)
    except ValueError as exc:
        raise ValueError(
            f"{bag_path}: tf {tf.header.frame_id} -> {tf.child_frame_id}: {exc}"
        ) from None


def _tf_odometry_frames(
    dynamic: dict[tuple[str, str], list[tuple[float, float, float, float]]],
    odom_frame: str | None,
    base_frame: str | None,
    tf_topic: str,
    bag_path: Path,
) -> tuple[str, str]:
    """The (odometry frame, robot frame) pair whose ``tf_topic`` transforms are the odometry."""
    pairs = ", ".join(f"{p} -> {c}" for p, c in sorted(dynamic)) or "none"
    base = _frame(base_frame) if base_frame else None
    if odom_frame is not None:
        odom = _frame(odom_frame)
    elif base is not None and len({p for p, c in dynamic if c == base}) == 1:
        odom = next(p for p, c in dynamic if c == base)
    elif base is None and not any(p == "odom" for p, _ in dynamic) and len(dynamic) == 1:
        odom = next(iter(dynamic))[0]  # the one moving transform there is
    else:
        odom = "odom"
    children = sorted(c for p, c in dynamic if p == odom)
    hint = "pass odom_frame= or base_frame= (--odom-frame or --base-frame)"
    if not children:
        raise ValueError(
            f"{bag_path}: no {tf_topic} transform from the odometry frame {odom!r}; the "
            f"{tf_topic} transforms are: {pairs}; {hint}"
        )
    if base is not None:
        if base not in children:
            raise ValueError(
                f"{bag_path}: no {tf_topic} transform {odom} -> {base}; the {tf_topic} "
                f"transforms are: {pairs}; {hint}"
            )
        return odom, base
    if len(children) == 1:
        return odom, children[0]
    raise ValueError(
        f"{bag_path}: cannot tell the robot frame among the children of {odom!r} on "
        f"{tf_topic}: {children}; pass base_frame= (--base-frame on the command line)"
    )


def _laser_mount(
    parents: dict[str, tuple[str, Rigid3]], base: str | None, frame: str, odometry: str
) -> PlanarMount | None:
    """The laser frame's mounting pose on the robot; ``None`` when the bag has no transform
    for it at all (the offset is then zero, with a warning from the caller).

    Raises:
        ValueError: the laser frame has a transform that cannot be joined to the robot's
            frame, the robot's frame is unknown, or the laser is tilted.
    """
    if not frame or (frame not in parents and frame != base):
        return None
    if base is None:
        raise ValueError(
            f"the laser frame {frame!r} has a mounting transform, but the robot's frame is "
            f"unknown ({odometry} gives no child_frame_id): pass base_frame= (--base-frame) "
            "or laser_offset= (--laser-offset X,Y,YAW)"
        )
    if frame == base:
        return PlanarMount((0.0, 0.0, 0.0), False, f"laser frame is the base frame {base}")
    mount = mount_in_base(frame, base, parents)
    if mount is None:
        raise ValueError(
            f"the laser frame {frame!r} has a mounting transform, but the tf tree does not "
            f"join it to the robot frame {base!r} (from {odometry}): pass base_frame= "
            "(--base-frame) or laser_offset= (--laser-offset X,Y,YAW)"
        )
    return mount
