"""ROS 1 and ROS 2 bag reading, on bags written here with ``rosbags``."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest

pytest.importorskip("rosbags", reason="rosbags not installed: pip install fusion-slam[bags]")

from rosbags.rosbag1 import Writer as Writer1  # noqa: E402
from rosbags.rosbag2 import Writer as Writer2  # noqa: E402
from rosbags.typesys import Stores, get_types_from_msg, get_typestore  # noqa: E402

from fusion_slam.io.rosbag import read_bag  # noqa: E402

SCAN = "sensor_msgs/msg/LaserScan"
ODOM = "nav_msgs/msg/Odometry"
TF = "tf2_msgs/msg/TFMessage"


class Messages:
    """Builds the messages for one typestore (ROS 1 headers have ``seq``)."""

    def __init__(self, ros1: bool) -> None:
        self.ros1 = ros1
        self.ts = get_typestore(Stores.ROS1_NOETIC if ros1 else Stores.ROS2_HUMBLE)
        if TF not in self.ts.types:
            self.ts.register(get_types_from_msg("geometry_msgs/TransformStamped[] transforms", TF))
        self.t = self.ts.types

    def header(self, stamp: float, frame: str) -> Any:
        sec = int(math.floor(stamp))
        time = self.t["builtin_interfaces/msg/Time"](sec=sec, nanosec=round((stamp - sec) * 1e9))
        if self.ros1:
            return self.t["std_msgs/msg/Header"](seq=0, stamp=time, frame_id=frame)
        return self.t["std_msgs/msg/Header"](stamp=time, frame_id=frame)

    def quaternion(self, yaw: float) -> Any:
        return self.t["geometry_msgs/msg/Quaternion"](
            x=0.0, y=0.0, z=math.sin(yaw / 2), w=math.cos(yaw / 2)
        )

    def scan(self, stamp: float, ranges: np.ndarray, frame: str = "laser") -> Any:
        return self.t[SCAN](
            header=self.header(stamp, frame),
            angle_min=-math.pi / 2,
            angle_max=math.pi / 2,
            angle_increment=math.pi / (ranges.size - 1),
            time_increment=0.0,
            scan_time=0.1,
            range_min=0.1,
            range_max=12.0,
            ranges=ranges.astype(np.float32),
            intensities=np.zeros(0, dtype=np.float32),
        )

    def odometry(self, stamp: float, x: float, y: float, yaw: float) -> Any:
        t = self.t
        pose = t["geometry_msgs/msg/Pose"](
            position=t["geometry_msgs/msg/Point"](x=x, y=y, z=0.0), orientation=self.quaternion(yaw)
        )
        zero = t["geometry_msgs/msg/Vector3"](x=0.0, y=0.0, z=0.0)
        return t[ODOM](
            header=self.header(stamp, "odom"),
            child_frame_id="base_link",
            pose=t["geometry_msgs/msg/PoseWithCovariance"](pose=pose, covariance=np.zeros(36)),
            twist=t["geometry_msgs/msg/TwistWithCovariance"](
                twist=t["geometry_msgs/msg/Twist"](linear=zero, angular=zero),
                covariance=np.zeros(36),
            ),
        )

    def tf(self, stamp: float, parent: str, child: str, x: float, y: float, yaw: float) -> Any:
        t = self.t
        transform = t["geometry_msgs/msg/TransformStamped"](
            header=self.header(stamp, parent),
            child_frame_id=child,
            transform=t["geometry_msgs/msg/Transform"](
                translation=t["geometry_msgs/msg/Vector3"](x=x, y=y, z=0.0),
                rotation=self.quaternion(yaw),
            ),
        )
        return t[TF](transforms=[transform])

    def serialize(self, msg: Any, msgtype: str) -> bytes | memoryview:
        if self.ros1:
            return self.ts.serialize_ros1(msg, msgtype)
        return self.ts.serialize_cdr(msg, msgtype)


def odom_pose(stamp: float) -> tuple[float, float, float]:
    """Ground-truth odometry: 0.5 m/s along x and 0.2 rad/s, from t = 100 s."""
    return (0.5 * (stamp - 100.0), 0.0, 0.2 * (stamp - 100.0))


def write_bag(
    path: Path,
    *,
    ros1: bool,
    use_tf: bool,
    extra_scan_topic: bool = False,
    mount_on_tf: bool = False,
    second_child: bool = False,
    mcap: bool = False,
    scan_shift: float = 0.0,
) -> None:
    m = Messages(ros1)
    writer: Any = Writer1(path) if ros1 else _writer2(path, mcap=mcap)
    with writer:
        scan_conn = writer.add_connection("/scan", SCAN, typestore=m.ts)
        extra = writer.add_connection("/scan2", SCAN, typestore=m.ts) if extra_scan_topic else None
        if use_tf:
            odom_conn = writer.add_connection("/tf", TF, typestore=m.ts)
            static_conn = writer.add_connection("/tf_static", TF, typestore=m.ts)
            static = m.tf(100.0, "base_link", "laser", 0.2, 0.05, math.pi)
            writer.write(static_conn, int(100.0 * 1e9), m.serialize(static, TF))
        else:
            odom_conn = writer.add_connection("/odom", ODOM, typestore=m.ts)
        if mount_on_tf:
            tf_conn = writer.add_connection("/tf", TF, typestore=m.ts)
            mount = m.tf(100.0, "base_link", "laser", -0.1, 0.0, 0.5)
            writer.write(tf_conn, int(100.0 * 1e9), m.serialize(mount, TF))
        events: list[tuple[float, str]] = [(100.0 + 0.1 * k, "odom") for k in range(21)]
        events += [(100.05 + scan_shift + 0.2 * k, "scan") for k in range(10)]
        events += [(110.0 + scan_shift, "scan")]  # far beyond the odometry: dropped
        for stamp, kind in sorted(events):
            ns = int(round(stamp * 1e9))
            if kind == "odom":
                if use_tf:
                    msg = m.tf(stamp, "odom", "base_link", *odom_pose(stamp))
                    writer.write(odom_conn, ns, m.serialize(msg, TF))
                    if second_child:  # a second frame under odom, e.g. a tracked marker
                        marker = m.tf(stamp, "odom", "marker", 1.0, 2.0, 0.0)
                        writer.write(odom_conn, ns, m.serialize(marker, TF))
                else:
                    writer.write(
                        odom_conn, ns, m.serialize(m.odometry(stamp, *odom_pose(stamp)), ODOM)
                    )
            else:
                ranges = np.linspace(1.0, 2.0, 5) + stamp - 100.0
                writer.write(scan_conn, ns, m.serialize(m.scan(stamp, ranges), SCAN))
                if extra is not None:
                    writer.write(extra, ns, m.serialize(m.scan(stamp, ranges), SCAN))


def _writer2(path: Path, *, mcap: bool = False) -> Any:
    if mcap:  # the default storage of ROS 2 since Iron
        from rosbags.rosbag2 import StoragePlugin

        return Writer2(path, version=9, storage_plugin=StoragePlugin.MCAP)
    try:
        return Writer2(path, version=9)
    except TypeError:  # rosbags < 0.11 has no version argument
        return Writer2(path)  # type: ignore[call-arg]


@pytest.mark.parametrize("ros1", [True, False], ids=["ros1", "ros2"])
@pytest.mark.parametrize("use_tf", [False, True], ids=["odometry", "tf"])
def test_scans_with_interpolated_odometry(tmp_path: Path, ros1: bool, use_tf: bool) -> None:
    path = tmp_path / ("run.bag" if ros1 else "run")
    write_bag(path, ros1=ros1, use_tf=use_tf)
    log = read_bag(path)
    assert log.scan_topic == "/scan"
    assert log.dropped_scans == 1
    assert len(log.scans) == 10
    assert log.odometry.shape == (21, 4)
    assert ("/tf odom -> base_link" if use_tf else "/odom") in log.odometry_source
    for k, scan in enumerate(log.scans):
        stamp = 100.05 + 0.2 * k
        assert scan.stamp == pytest.approx(stamp, abs=1e-6)
        # Linear motion, so interpolation between odometry messages is exact.
        assert scan.odom == pytest.approx(odom_pose(stamp), abs=1e-6)
        np.testing.assert_allclose(scan.ranges, np.linspace(1, 2, 5) + stamp - 100.0, atol=1e-5)
    laser = log.scans[0].laser
    assert laser.count == 5 and laser.range_min == pytest.approx(0.1)
    assert laser.range_max == pytest.approx(12.0)
    assert laser.angle_increment == pytest.approx(math.pi / 4)
    if use_tf:
        x, y, yaw = laser.offset
        assert (x, y) == pytest.approx((0.2, 0.05), abs=1e-6)
        assert abs(math.remainder(yaw - math.pi, 2 * math.pi)) < 1e-6
        assert log.laser_offset_source == "tf base_link -> laser"
    else:
        assert laser.offset == (0.0, 0.0, 0.0)


def test_ros2_mcap_storage(tmp_path: Path) -> None:
    path = tmp_path / "run_mcap"
    write_bag(path, ros1=False, use_tf=True, mcap=True)
    assert list(path.glob("*.mcap")), "the bag should be stored as mcap"
    log = read_bag(path)
    assert len(log.scans) == 10 and log.dropped_scans == 1
    for k, scan in enumerate(log.scans):
        assert scan.odom == pytest.approx(odom_pose(100.05 + 0.2 * k), abs=1e-6)
    assert log.scans[0].laser.offset[:2] == pytest.approx((0.2, 0.05), abs=1e-6)


def test_scans_all_outside_the_odometry_say_so(tmp_path: Path) -> None:
    from fusion_slam.pipeline import InputError, open_source

    path = tmp_path / "late"
    write_bag(path, ros1=False, use_tf=False, scan_shift=1e5)
    with pytest.raises(InputError, match=r"all 11 scans on /scan lie outside the odometry's"):
        open_source(str(path))


def test_topic_selection(tmp_path: Path) -> None:
    path = tmp_path / "two"
    write_bag(path, ros1=False, use_tf=False, extra_scan_topic=True)
    with pytest.raises(
        ValueError, match=r"several LaserScan topics, choose one with scan_topic= \(--scan-topic\)"
    ):
        read_bag(path)
    log = read_bag(path, scan_topic="/scan2", laser_offset=(0.1, 0.0, 0.0))
    assert log.scan_topic == "/scan2" and log.scans[0].laser.offset == (0.1, 0.0, 0.0)
    with pytest.raises(ValueError, match="not a LaserScan topic"):
        read_bag(path, scan_topic="/odom")
    with pytest.raises(ValueError, match="not an Odometry topic"):
        read_bag(path, scan_topic="/scan", odom_topic="/scan2")
    with pytest.raises(ValueError, match="no odometry"):
        read_bag(path, scan_topic="/scan", odometry="tf")


def test_eval_with_a_bags_odometry_warns_of_no_option_the_user_did_not_give(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    from fusion_slam.cli import main
    from fusion_slam.io.tum import write_tum

    bag = tmp_path / "run"
    write_bag(bag, ros1=False, use_tf=False)
    stamps = np.array([100.05 + 0.2 * k for k in range(10)])
    write_tum(tmp_path / "t.tum", stamps, np.array([odom_pose(t) for t in stamps]))
    (tmp_path / "r.relations").write_text("100.05 100.45 0.2 0 0 0 0 0.08\n")
    argv = ["eval", str(tmp_path / "t.tum"), "--relations", str(tmp_path / "r.relations")]
    assert main([*argv, "--odometry", str(bag)]) == 0
    err = capsys.readouterr().err
    assert "carmen_odometry" not in err, err


def test_cli_base_frame_picks_the_robot_among_two_children_of_odom(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    from fusion_slam.cli import main

    path = tmp_path / "two_children"
    write_bag(path, ros1=False, use_tf=True, second_child=True)
    args = ["run", str(path), "--scan-latency", "0", "--particles", "2"]
    assert main([*args, "--out", str(tmp_path / "a")]) == 1
    err = capsys.readouterr().err
    assert "['base_link', 'marker']" in err and "--base-frame" in err
    assert main([*args, "--out", str(tmp_path / "b"), "--base-frame", "base_link"]) == 0
    captured = capsys.readouterr()
    assert "/tf odom -> base_link" in captured.out
    # The bag's last scan lies beyond the odometry: the run says it was dropped.
    assert "1 scan(s) on /scan lie outside the odometry's time span" in captured.err


def test_cli_says_when_the_laser_offset_is_assumed_zero(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    from fusion_slam.cli import main

    path = tmp_path / "no_mount"
    write_bag(path, ros1=False, use_tf=False)  # /odom only: no base -> laser transform
    args = ["run", str(path), "--scan-latency", "0", "--particles", "2", "--out", str(tmp_path)]
    assert main(args) == 0
    assert "the laser is taken to sit upright at the robot's origin" in capsys.readouterr().err


def test_damaged_bag_is_a_value_error(tmp_path: Path) -> None:
    # rosbags raises its own exception types; read_bag promises ValueError.
    junk = tmp_path / "junk.bag"
    junk.write_bytes(b"#ROSBAG V2.0\n" + bytes(50))
    with pytest.raises(ValueError, match="junk.bag: cannot read the bag"):
        read_bag(junk)


def test_missing_bag(tmp_path: Path) -> None:
    with pytest.raises(FileNotFoundError):
        read_bag(tmp_path / "nothing.bag")


def test_clear_error_without_rosbags(monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> None:
    import sys

    monkeypatch.setitem(sys.modules, "rosbags.highlevel", None)
    with pytest.raises(ImportError, match=r"pip install fusion-slam\[bags\]"):
        read_bag(tmp_path / "x.bag")


def test_mount_from_tf_with_odometry_topic(tmp_path: Path) -> None:
    path = tmp_path / "mount.bag"
    write_bag(path, ros1=True, use_tf=False, mount_on_tf=True)
    log = read_bag(path)
    assert "/odom" in log.odometry_source
    assert log.scans[0].laser.offset == pytest.approx((-0.1, 0.0, 0.5), abs=1e-6)
