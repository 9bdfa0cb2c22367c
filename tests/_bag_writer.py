"""Writes small ROS 1 / ROS 2 bags for the tests (needs ``rosbags``): five 5-beam scans of
constant 2 m ranges, odometry on a topic or on tf, mounting transforms on tf_static."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from rosbags.rosbag1 import Writer as Writer1
from rosbags.rosbag2 import Writer as Writer2
from rosbags.typesys import Stores, get_types_from_msg, get_typestore

SCAN = "sensor_msgs/msg/LaserScan"
ODOM = "nav_msgs/msg/Odometry"
TF2 = "tf2_msgs/msg/TFMessage"
TF1 = "tf/msg/tfMessage"

Quaternion = tuple[float, float, float, float]  # x, y, z, w


def roll(a: float) -> Quaternion:
    return (math.sin(a / 2), 0.0, 0.0, math.cos(a / 2))


def pitch(a: float) -> Quaternion:
    return (0.0, math.sin(a / 2), 0.0, math.cos(a / 2))


def yaw(a: float) -> Quaternion:
    return (0.0, 0.0, math.sin(a / 2), math.cos(a / 2))


@dataclass
class Mount:
    parent: str
    child: str
    xyz: tuple[float, float, float]
    q: Quaternion


@dataclass
class BagSpec:
    ros1: bool = False
    mounts: list[Mount] = field(default_factory=list)
    odom_topic_child: str | None = None  # odometry on /odom with this child_frame_id
    odom_tf: tuple[str, str] | None = None  # odometry as a tf transform parent -> child
    tf_topic: str = "/tf"
    static_topic: str | None = None  # where the mounts go (default: tf_topic + "_static")
    tf_type: str = TF2
    laser_frame: str = "laser"
    nan_odometry_at: int | None = None  # index of an odometry message with a NaN x


def odom_pose(stamp: float) -> tuple[float, float, float]:
    return (0.5 * (stamp - 100.0), 0.0, 0.0)


def write(path: Path, spec: BagSpec) -> None:
    ts = get_typestore(Stores.ROS1_NOETIC if spec.ros1 else Stores.ROS2_HUMBLE)
    fields = "geometry_msgs/TransformStamped[] transforms"
    if spec.tf_type not in ts.types:
        ts.register(get_types_from_msg(fields, spec.tf_type))
    t = ts.types

    def header(stamp: float, frame: str) -> Any:
        sec = int(stamp)
        time = t["builtin_interfaces/msg/Time"](sec=sec, nanosec=round((stamp - sec) * 1e9))
        if spec.ros1:
            return t["std_msgs/msg/Header"](seq=0, stamp=time, frame_id=frame)
        return t["std_msgs/msg/Header"](stamp=time, frame_id=frame)

    def quat(q: Quaternion) -> Any:
        return t["geometry_msgs/msg/Quaternion"](x=q[0], y=q[1], z=q[2], w=q[3])

    def vec(x: float, y: float, z: float) -> Any:
        return t["geometry_msgs/msg/Vector3"](x=x, y=y, z=z)

    def tf_msg(stamp: float, parent: str, child: str, xyz: Any, q: Quaternion) -> Any:
        transform = t["geometry_msgs/msg/TransformStamped"](
            header=header(stamp, parent),
            child_frame_id=child,
            transform=t["geometry_msgs/msg/Transform"](translation=vec(*xyz), rotation=quat(q)),
        )
        return t[spec.tf_type](transforms=[transform])

    def ser(msg: Any, kind: str) -> Any:
        return ts.serialize_ros1(msg, kind) if spec.ros1 else ts.serialize_cdr(msg, kind)

    writer: Any = Writer1(path) if spec.ros1 else Writer2(path, version=9)
    with writer:
        scan_conn = writer.add_connection("/scan", SCAN, typestore=ts)
        tf_conn = writer.add_connection(spec.tf_topic, spec.tf_type, typestore=ts)
        static_topic = spec.static_topic or spec.tf_topic + "_static"
        static_conn = writer.add_connection(static_topic, spec.tf_type, typestore=ts)
        odom_conn = (
            writer.add_connection("/odom", ODOM, typestore=ts)
            if spec.odom_topic_child is not None
            else None
        )
        for m in spec.mounts:
            msg = tf_msg(100.0, m.parent, m.child, m.xyz, m.q)
            writer.write(static_conn, int(100e9), ser(msg, spec.tf_type))
        events = [(100.0 + 0.1 * k, "odom", k) for k in range(11)]
        events += [(100.05 + 0.2 * k, "scan", k) for k in range(5)]
        for stamp, kind, k in sorted(events):
            ns = int(round(stamp * 1e9))
            if kind == "scan":
                msg = t[SCAN](
                    header=header(stamp, spec.laser_frame),
                    angle_min=-math.pi / 2,
                    angle_max=math.pi / 2,
                    angle_increment=math.pi / 4,
                    time_increment=0.0,
                    scan_time=0.1,
                    range_min=0.1,
                    range_max=12.0,
                    ranges=np.full(5, 2.0, dtype=np.float32),
                    intensities=np.zeros(0, dtype=np.float32),
                )
                writer.write(scan_conn, ns, ser(msg, SCAN))
                continue
            x, y, th = odom_pose(stamp)
            if k == spec.nan_odometry_at:
                x = math.nan
            if odom_conn is not None:
                pose = t["geometry_msgs/msg/Pose"](
                    position=t["geometry_msgs/msg/Point"](x=x, y=y, z=0.0),
                    orientation=quat(yaw(th)),
                )
                zero = vec(0.0, 0.0, 0.0)
                odom = t[ODOM](
                    header=header(stamp, "odom"),
                    child_frame_id=spec.odom_topic_child,
                    pose=t["geometry_msgs/msg/PoseWithCovariance"](
                        pose=pose, covariance=np.zeros(36)
                    ),
                    twist=t["geometry_msgs/msg/TwistWithCovariance"](
                        twist=t["geometry_msgs/msg/Twist"](linear=zero, angular=zero),
                        covariance=np.zeros(36),
                    ),
                )
                writer.write(odom_conn, ns, ser(odom, ODOM))
            if spec.odom_tf is not None:
                msg = tf_msg(stamp, *spec.odom_tf, (x, y, 0.0), yaw(th))
                writer.write(tf_conn, ns, ser(msg, spec.tf_type))
