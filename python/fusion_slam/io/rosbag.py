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
- **Laser mounting pose** is ``laser_offset`` when given, else the chain of transforms from the
  base frame to the scan's ``frame_id`` (from ``/tf_static``, or a ``/tf`` transform other than
  the odometry's, taken as constant at its first value), else zero; the source is reported in
  :attr:`BagLog.laser_offset_source`.
- Poses are projected on the plane (x, y, yaw); z, roll and pitch are ignored.
"""

from __future__ import annotations

import os
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

import numpy as np

from fusion_slam.eval._geometry import compose, interpolate_poses, yaw_from_quaternion
from fusion_slam.io.records import LaserScanRecord
from fusion_slam.laser import LaserSpec

__all__ = ["BagLog", "read_bag"]

LASER_SCAN = "sensor_msgs/msg/LaserScan"
ODOMETRY = "nav_msgs/msg/Odometry"
TF_MESSAGE = "tf2_msgs/msg/TFMessage"


@dataclass
class BagLog:
    """Scans and odometry read from a bag.

    Attributes:
        path: the bag read.
        scans: scans with interpolated odometry, in stamp order.
        odometry: the odometry used, shape (n, 4): stamp s, x m, y m, theta rad, stamp order.
        scan_topic: the LaserScan topic read.
        odometry_source: e.g. ``"/odom (nav_msgs/msg/Odometry)"`` or ``"/tf odom -> base_link"``.
        laser_offset_source: ``"argument"``, ``"tf base_link -> laser"`` or
            ``"none found (zero)"``.
        dropped_scans: scans dropped for lying outside the odometry's time span.
    """

    path: Path
    scans: list[LaserScanRecord]
    odometry: np.ndarray
    scan_topic: str
    odometry_source: str
    laser_offset_source: str
    dropped_scans: int


@contextmanager
def _as_value_errors(bag_path: Path) -> Iterator[None]:
    """Turns rosbags' own exception types (a damaged or non-bag file) into ``ValueError``."""
    try:
        yield
    except Exception as exc:
        if type(exc).__module__.startswith("rosbags"):
            raise ValueError(f"{bag_path}: cannot read the bag: {exc}") from exc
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
        raise ValueError(f"several {kind} topics, choose one: {sorted(candidates)}")
    return candidates[0] if candidates else None


def read_bag(
    path: str | os.PathLike[str],
    *,
    scan_topic: str | None = None,
    odom_topic: str | None = None,
    odometry: Literal["auto", "topic", "tf"] = "auto",
    odom_frame: str = "odom",
    base_frame: str | None = None,
    laser_offset: tuple[float, float, float] | None = None,
    max_extrapolation: float = 0.1,
) -> BagLog:
    """Read laser scans and odometry from a ROS 1 or ROS 2 bag.

    Args:
        path: a ROS 1 ``.bag`` file or a ROS 2 bag directory.
        scan_topic: the LaserScan topic; auto-detected when the bag has exactly one.
        odom_topic: the Odometry topic; auto-detected when the bag has exactly one.
        odometry: ``"topic"`` (nav_msgs/Odometry), ``"tf"`` (``odom_frame → base_frame`` on
            ``/tf``) or ``"auto"`` (an Odometry topic if there is one, else tf).
        odom_frame: the odometry frame's name for ``"tf"``.
        base_frame: the robot's frame for ``"tf"``; auto-detected when ``odom_frame`` has a
            single child on ``/tf``. With an Odometry topic, its ``child_frame_id``.
        laser_offset: the laser's pose on the robot (x m, y m, yaw rad), overriding tf.
        max_extrapolation: seconds a scan may lie outside the odometry's span (else dropped).

    Raises:
        ImportError: ``rosbags`` is not installed.
        ValueError: no or ambiguous LaserScan/odometry source, no usable messages.
    """
    any_reader, stores, get_typestore = _require_rosbags()
    if odometry not in ("auto", "topic", "tf"):
        raise ValueError(f"odometry must be 'auto', 'topic' or 'tf', got {odometry!r}")
    if not max_extrapolation >= 0:
        raise ValueError(f"max_extrapolation must be >= 0 seconds, got {max_extrapolation}")
    bag_path = Path(path)
    if not bag_path.exists():
        raise FileNotFoundError(f"no bag at {bag_path}")

    typestore = get_typestore(stores.LATEST)
    with _as_value_errors(bag_path), any_reader([bag_path], default_typestore=typestore) as reader:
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
        tf_topics = [t for t in by_type.get(TF_MESSAGE, []) if t in ("/tf", "/tf_static")]
        if odom_name is None and "/tf" not in tf_topics:
            what = (
                "no /tf topic" if odometry == "tf" else "neither a nav_msgs/Odometry topic nor /tf"
            )
            raise ValueError(f"{bag_path}: no odometry: {what} in the bag")
        wanted = {scan_name, *tf_topics} | ({odom_name} if odom_name else set())
        connections = [c for c in reader.connections if c.topic in wanted]
        raw_scans: list[tuple[float, Any]] = []
        odom_rows: list[tuple[float, float, float, float]] = []
        odom_child: str | None = None
        dynamic: dict[tuple[str, str], list[tuple[float, float, float, float]]] = {}
        static: dict[str, tuple[str, tuple[float, float, float]]] = {}
        for conn, recorded, rawdata in reader.messages(connections=connections):
            msg = reader.deserialize(rawdata, conn.msgtype)
            if conn.topic == scan_name:
                raw_scans.append((_stamp(msg.header, recorded), msg))
            elif conn.topic == odom_name:
                pose = msg.pose.pose
                odom_rows.append(
                    (_stamp(msg.header, recorded), *_planar(pose.position, pose.orientation))
                )
                odom_child = _frame(msg.child_frame_id) or odom_child
            else:
                for tf in msg.transforms:
                    parent, child = _frame(tf.header.frame_id), _frame(tf.child_frame_id)
                    planar = _planar(tf.transform.translation, tf.transform.rotation)
                    if conn.topic == "/tf_static":
                        static[child] = (parent, planar)
                    else:
                        dynamic.setdefault((parent, child), []).append(
                            (_stamp(tf.header, recorded), *planar)
                        )

    if not raw_scans:
        raise ValueError(f"{bag_path}: topic {scan_name} has no messages")
    if odom_name is not None:
        source = f"{odom_name} ({ODOMETRY})"
        base = base_frame or odom_child
    else:
        odom_frame = _frame(odom_frame)
        children = sorted(child for parent, child in dynamic if parent == odom_frame)
        if base_frame is not None:
            base = _frame(base_frame)
            if base not in children:
                raise ValueError(
                    f"{bag_path}: no /tf transform {odom_frame} -> {base}; "
                    f"children of {odom_frame}: {children}"
                )
        elif len(children) == 1:
            base = children[0]
        else:
            raise ValueError(
                f"{bag_path}: cannot tell the robot frame among the children of {odom_frame!r} "
                f"on /tf: {children}; pass base_frame= (--base-frame on the command line)"
            )
        odom_rows = dynamic[(odom_frame, base)]
        source = f"/tf {odom_frame} -> {base}"
    if not odom_rows:
        raise ValueError(f"{bag_path}: the odometry source {source} has no messages")

    odom = np.array(odom_rows, dtype=np.float64).reshape(-1, 4)
    odom = odom[np.argsort(odom[:, 0], kind="stable")]
    raw_scans.sort(key=lambda item: item[0])
    stamps = np.array([s for s, _ in raw_scans])
    lo, hi = odom[0, 0] - max_extrapolation, odom[-1, 0] + max_extrapolation
    inside = (stamps >= lo) & (stamps <= hi)
    poses = interpolate_poses(odom[:, 0], odom[:, 1:4], stamps)

    # Mounting transforms: /tf_static, else a /tf transform (other than the odometry itself)
    # taken as constant at its first value.
    mounts = {
        child: (parent, (rows[0][1], rows[0][2], rows[0][3]))
        for (parent, child), rows in dynamic.items()
        if child != base
    }
    mounts.update(static)

    specs: dict[tuple[Any, ...], LaserSpec] = {}
    offsets: dict[str, tuple[tuple[float, float, float], str]] = {}
    scans: list[LaserScanRecord] = []
    offset_source = "argument" if laser_offset is not None else ""
    for i, (stamp, msg) in enumerate(raw_scans):
        if not inside[i]:
            continue
        frame = _frame(msg.header.frame_id)
        if laser_offset is not None:
            offset = tuple(float(v) for v in laser_offset)
        else:
            if frame not in offsets:
                offsets[frame] = _mount_offset(mounts, base, frame)
            offset, offset_source = offsets[frame]
        ranges = np.asarray(msg.ranges, dtype=np.float32)
        key = (
            float(msg.angle_min),
            float(msg.angle_increment),
            ranges.size,
            float(msg.range_min),
            float(msg.range_max),
            offset,
        )
        spec = specs.get(key)
        if spec is None:
            try:
                spec = LaserSpec(*key)  # type: ignore[arg-type]
            except (ValueError, TypeError) as exc:
                raise ValueError(
                    f"{bag_path}: bad LaserScan geometry on {scan_name}: {exc}"
                ) from None
            specs[key] = spec
        scans.append(
            LaserScanRecord(stamp=stamp, ranges=ranges, odom=tuple(poses[i].tolist()), laser=spec)
        )
    return BagLog(
        path=bag_path,
        scans=scans,
        odometry=odom,
        scan_topic=scan_name,
        odometry_source=source,
        laser_offset_source=offset_source or "none found (zero)",
        dropped_scans=int(np.count_nonzero(~inside)),
    )


def _mount_offset(
    mounts: dict[str, tuple[str, tuple[float, float, float]]], base: str | None, frame: str
) -> tuple[tuple[float, float, float], str]:
    """The pose of ``frame`` in ``base`` through the mounting transforms, with a description."""
    zero = (0.0, 0.0, 0.0)
    if base is None or not frame:
        return zero, "none found (zero)"
    if frame == base:
        return zero, f"laser frame is the base frame {base}"
    chain: list[tuple[float, float, float]] = []
    current = frame
    seen: set[str] = set()
    while current != base:
        if current in seen or current not in mounts:
            return zero, "none found (zero)"
        seen.add(current)
        parent, planar = mounts[current]
        chain.append(planar)
        current = parent
    pose = np.zeros(3)
    for planar in reversed(chain):
        pose = compose(pose, np.array(planar))
    return (float(pose[0]), float(pose[1]), float(pose[2])), f"tf {base} -> {frame}"
