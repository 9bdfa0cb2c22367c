"""A bag's tf tree: upside-down and tilted lasers, other frame and topic names, ROS 1's
``tf/tfMessage``, and odometry messages that cannot be used. Bags are written here with
``rosbags``; the expected mounting poses are worked out by hand in each test."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest

pytest.importorskip("rosbags", reason="rosbags not installed: pip install fusion-slam[bags]")

from _bag_writer import TF1, BagSpec, Mount, Quaternion, odom_pose, pitch, roll, write, yaw  # noqa: E402
from fusion_slam.io._tf_tree import Rigid3, mount_in_base  # noqa: E402
from fusion_slam.io.rosbag import read_bag  # noqa: E402


def beam_directions_in_base(path: Path, **kwargs: Any) -> np.ndarray:
    """Each beam's direction (radians) in the robot's frame, as the reader sets the laser up."""
    laser = read_bag(path, **kwargs).scans[0].laser
    k = np.arange(laser.count)
    return np.array(
        [
            math.remainder(a, 2 * math.pi)
            for a in laser.offset[2] + laser.angle_min + k * laser.angle_increment
        ]
    )


def write_laser_on_base_link(path: Path, xyz: tuple[float, float, float], q: Quaternion) -> None:
    """A bag with the laser mounted on base_link at ``xyz`` turned by ``q``, odometry on /tf."""
    write(
        path, BagSpec(mounts=[Mount("base_link", "laser", xyz, q)], odom_tf=("odom", "base_link"))
    )


def assert_same_directions(got: np.ndarray, expected: np.ndarray) -> None:
    """Beam directions (radians) equal up to whole turns, to the float32 angles' precision."""
    np.testing.assert_allclose(np.cos(got), np.cos(expected), atol=1e-6)
    np.testing.assert_allclose(np.sin(got), np.sin(expected), atol=1e-6)


# The scans sweep -90°, -45°, 0°, 45°, 90° in the laser's frame.
SWEEP = np.radians([-90.0, -45.0, 0.0, 45.0, 90.0])


def test_upright_laser_keeps_its_sweep(tmp_path: Path) -> None:
    path = tmp_path / "up"
    write_laser_on_base_link(path, (0.2, 0.0, 0.3), yaw(0.0))
    np.testing.assert_allclose(beam_directions_in_base(path), SWEEP, atol=1e-6)  # float32 angles


def test_laser_rolled_by_pi_sweeps_the_other_way(tmp_path: Path) -> None:
    # Rolled about x: the laser's +y (its left) is the robot's -y, so a beam at φ points at -φ.
    path = tmp_path / "roll"
    write_laser_on_base_link(path, (0.2, 0.05, 0.3), roll(math.pi))
    log = read_bag(path)
    assert log.laser_offset_source == "tf base_link -> laser (upside down)"
    assert log.scans[0].laser.offset[:2] == pytest.approx((0.2, 0.05), abs=1e-12)
    np.testing.assert_allclose(beam_directions_in_base(path), -SWEEP, atol=1e-6)  # float32 angles


def test_laser_pitched_by_pi_faces_backwards_and_sweeps_the_other_way(tmp_path: Path) -> None:
    # Pitched about y: the laser's +x is the robot's -x and its +y stays +y, so φ -> π - φ.
    path = tmp_path / "pitch"
    write_laser_on_base_link(path, (0.0, 0.0, 0.3), pitch(math.pi))
    expected = np.array([math.remainder(math.pi - a, 2 * math.pi) for a in SWEEP])
    got = beam_directions_in_base(path)
    assert_same_directions(got, expected)


def test_upside_down_through_a_chain_of_mounts(tmp_path: Path) -> None:
    # base_link -> plate: yawed 90° and 0.1 m ahead; plate -> laser: rolled by π, 0.2 m along
    # the plate's x (the robot's +y). Laser at (0.1, 0.2) facing +y, sweeping clockwise.
    mounts = [
        Mount("base_link", "plate", (0.1, 0.0, 0.2), yaw(math.pi / 2)),
        Mount("plate", "laser", (0.2, 0.0, 0.0), roll(math.pi)),
    ]
    path = tmp_path / "chain"
    write(path, BagSpec(mounts=mounts, odom_tf=("odom", "base_link")))
    laser = read_bag(path).scans[0].laser
    assert laser.offset[:2] == pytest.approx((0.1, 0.2), abs=1e-12)
    expected = math.pi / 2 - SWEEP
    got = beam_directions_in_base(path)
    assert_same_directions(got, expected)


def test_a_tilted_laser_is_refused_and_an_explicit_offset_overrides(tmp_path: Path) -> None:
    path = tmp_path / "tilt"
    write_laser_on_base_link(path, (0.0, 0.0, 0.3), pitch(math.radians(20)))
    with pytest.raises(ValueError, match=r"tilted 20\.0°"):
        read_bag(path)
    log = read_bag(path, laser_offset=(0.1, 0.0, 0.0))
    assert log.scans[0].laser.offset == (0.1, 0.0, 0.0)
    # A few degrees is a level laser.
    path = tmp_path / "slight"
    write_laser_on_base_link(path, (0.0, 0.0, 0.3), pitch(math.radians(3)))
    np.testing.assert_allclose(beam_directions_in_base(path), SWEEP, atol=1e-6)  # float32 angles


def test_the_laser_mounted_on_the_robot_frames_parent(tmp_path: Path) -> None:
    # The odometry's robot frame is base_link, 0.05 m ahead of base_footprint; the laser hangs
    # off base_footprint at x = 0.25 m. So it is 0.2 m ahead of base_link.
    mounts = [
        Mount("base_footprint", "base_link", (0.05, 0.0, 0.1), yaw(0.0)),
        Mount("base_footprint", "laser", (0.25, 0.0, 0.3), yaw(0.0)),
    ]
    path = tmp_path / "sibling"
    write(path, BagSpec(mounts=mounts, odom_topic_child="base_link"))
    assert read_bag(path).scans[0].laser.offset == pytest.approx((0.2, 0.0, 0.0), abs=1e-12)


def test_old_ros1_tf_messages(tmp_path: Path) -> None:
    path = tmp_path / "old.bag"
    write(
        path,
        BagSpec(
            ros1=True,
            tf_type=TF1,
            mounts=[Mount("base_link", "laser", (0.2, 0.0, 0.0), yaw(0.5))],
            odom_tf=("odom", "base_link"),
        ),
    )
    log = read_bag(path)
    assert log.odometry_source == "/tf odom -> base_link"
    assert log.scans[0].laser.offset == pytest.approx((0.2, 0.0, 0.5), abs=1e-12)
    for k, scan in enumerate(log.scans):
        assert scan.odom == pytest.approx(odom_pose(100.05 + 0.2 * k), abs=1e-6)


def test_odometry_frame_with_another_name(tmp_path: Path) -> None:
    path = tmp_path / "combined"
    mounts = [Mount("base_footprint", "laser", (0.0, 0.0, 0.0), yaw(0.0))]
    write(path, BagSpec(mounts=mounts, odom_tf=("odom_combined", "base_footprint")))
    # The one moving transform is the odometry; a wrong frame named by hand is refused.
    with pytest.raises(
        ValueError, match=r"the /tf transforms are: odom_combined -> base_footprint"
    ):
        read_bag(path, odom_frame="odom")
    for kwargs in ({}, {"odom_frame": "odom_combined"}, {"base_frame": "base_footprint"}):
        log = read_bag(path, **kwargs)
        assert log.odometry_source == "/tf odom_combined -> base_footprint", kwargs
        assert log.scans[2].odom == pytest.approx(odom_pose(100.45), abs=1e-6)


def test_namespaced_tf_topic(tmp_path: Path) -> None:
    path = tmp_path / "ns"
    mounts = [Mount("robot1/base_link", "robot1/laser", (0.3, 0.0, 0.0), yaw(0.0))]
    write(
        path,
        BagSpec(
            mounts=mounts,
            odom_tf=("robot1/odom", "robot1/base_link"),
            tf_topic="/robot1/tf",
            laser_frame="robot1/laser",
        ),
    )
    with pytest.raises(
        ValueError, match=r"tf topics in the bag: \['/robot1/tf', '/robot1/tf_static'\]"
    ):
        read_bag(path)
    log = read_bag(path, tf_topic="/robot1/tf", odom_frame="robot1/odom")
    assert log.odometry_source == "/robot1/tf robot1/odom -> robot1/base_link"
    assert log.scans[0].laser.offset == pytest.approx((0.3, 0.0, 0.0), abs=1e-12)


def test_odometry_without_child_frame_refuses_to_guess_the_mount(tmp_path: Path) -> None:
    path = tmp_path / "nochild"
    write(
        path,
        BagSpec(
            mounts=[Mount("base_link", "laser", (0.2, 0.0, 0.0), yaw(0.0))], odom_topic_child=""
        ),
    )
    with pytest.raises(ValueError, match=r"robot's frame is unknown.*--base-frame"):
        read_bag(path)
    assert read_bag(path, base_frame="base_link").scans[0].laser.offset == pytest.approx(
        (0.2, 0.0, 0.0)
    )


def test_a_mount_that_does_not_reach_the_robot_is_an_error(tmp_path: Path) -> None:
    path = tmp_path / "apart"
    write(
        path,
        BagSpec(
            mounts=[Mount("sensor_mast", "laser", (0.2, 0.0, 0.0), yaw(0.0))],
            odom_tf=("odom", "base_link"),
        ),
    )
    with pytest.raises(ValueError, match=r"does not join it to the robot frame 'base_link'"):
        read_bag(path)


def test_a_non_finite_odometry_message_is_skipped_and_counted(tmp_path: Path) -> None:
    path = tmp_path / "nan"
    write(
        path,
        BagSpec(
            mounts=[Mount("base_link", "laser", (0.0, 0.0, 0.0), yaw(0.0))],
            odom_topic_child="base_link",
            nan_odometry_at=3,
        ),
    )
    log = read_bag(path)
    assert log.skipped_odometry == 1 and log.odometry.shape == (10, 4)
    # Motion is linear, so interpolating across the gap is still exact.
    for k, scan in enumerate(log.scans):
        assert scan.odom == pytest.approx(odom_pose(100.05 + 0.2 * k), abs=1e-6)


def test_cli_frame_topic_and_offset_options(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    from fusion_slam.cli import main

    path = tmp_path / "ns"
    mounts = [Mount("r/base_link", "r/laser", (0.3, 0.0, 0.0), roll(math.pi))]
    write(
        path,
        BagSpec(
            mounts=mounts,
            odom_tf=("r/odom", "r/base_link"),
            tf_topic="/r/tf",
            laser_frame="r/laser",
        ),
    )
    args = ["run", str(path), "--scan-latency", "0", "--particles", "2", "--no-figure"]
    assert (
        main([*args, "--out", str(tmp_path / "a"), "--tf-topic", "/r/tf", "--odom-frame", "r/odom"])
        == 0
    )
    out = capsys.readouterr().out
    assert "/r/tf r/odom -> r/base_link" in out and "(upside down)" in out
    assert main([*args, "--out", str(tmp_path / "b"), "--laser-offset", "0.1,nope,0"]) == 2
    assert "expected three numbers X,Y,ANGLE" in capsys.readouterr().err


def test_rigid_transforms_compose_and_invert() -> None:
    # By hand: a frame yawed 90° at (1, 0, 0); a point (0.5, 0, 0) in it is at (1, 0.5, 0).
    class V:
        def __init__(self, x: float, y: float, z: float, w: float = 0.0) -> None:
            self.x, self.y, self.z, self.w = x, y, z, w

    a = Rigid3.from_ros(V(1.0, 0.0, 0.0), V(*yaw(math.pi / 2)))
    b = Rigid3.from_ros(V(0.5, 0.0, 0.0), V(0.0, 0.0, 0.0, 1.0))
    ab = a.compose(b)
    np.testing.assert_allclose(ab.translation, [1.0, 0.5, 0.0], atol=1e-12)
    back = ab.inverse().compose(ab)
    np.testing.assert_allclose(back.rotation, np.eye(3), atol=1e-12)
    np.testing.assert_allclose(back.translation, np.zeros(3), atol=1e-12)
    mount = mount_in_base("b", "root", {"a": ("root", a), "b": ("a", b)})
    assert mount is not None and not mount.upside_down
    assert mount.offset == pytest.approx((1.0, 0.5, math.pi / 2), abs=1e-12)
    with pytest.raises(ValueError, match="cycle"):
        mount_in_base("a", "root", {"a": ("b", a), "b": ("a", b)})


def test_an_explicit_offset_keeps_tfs_upside_down_unless_told(tmp_path: Path) -> None:
    path = tmp_path / "roll"
    write_laser_on_base_link(path, (0.2, 0.05, 0.3), roll(math.pi))
    log = read_bag(path, laser_offset=(0.1, 0.0, 0.0))
    assert log.laser_offset_source == "argument (upside down)"
    assert log.scans[0].laser.offset == (0.1, 0.0, 0.0)
    np.testing.assert_allclose(
        beam_directions_in_base(path, laser_offset=(0.1, 0.0, 0.0)), -SWEEP, atol=1e-6
    )
    upright = dict(laser_offset=(0.1, 0.0, 0.0), laser_upside_down=False)
    np.testing.assert_allclose(beam_directions_in_base(path, **upright), SWEEP, atol=1e-6)


def test_upside_down_given_for_a_bag_without_tf(tmp_path: Path) -> None:
    path = tmp_path / "bare"
    write(path, BagSpec(odom_topic_child="base_link"))
    log = read_bag(path, laser_upside_down=True)
    assert log.laser_offset_source == "none found (zero) (upside down, as given)"
    np.testing.assert_allclose(
        beam_directions_in_base(path, laser_upside_down=True), -SWEEP, atol=1e-6
    )
    with pytest.raises(ValueError, match="laser_upside_down must be"):
        read_bag(path, laser_upside_down="yes")  # type: ignore[arg-type]


def test_cli_takes_a_negative_offset_and_an_upside_down_flag(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    from fusion_slam.cli import main

    path = tmp_path / "bare"
    write(path, BagSpec(odom_topic_child="base_link"))
    args = [
        "run",
        str(path),
        "--scan-latency",
        "0",
        "--particles",
        "2",
        "--no-figure",
        "--out",
        str(tmp_path / "o"),
    ]
    assert main([*args, "--laser-offset", "-0.1,0,0", "--laser-upside-down", "yes"]) == 0
    assert "laser offset from argument (upside down, as given)" in capsys.readouterr().out


def test_a_non_finite_odometry_transform_on_tf_is_skipped_too(tmp_path: Path) -> None:
    path = tmp_path / "nan_tf"
    mounts = [Mount("base_link", "laser", (0.1, 0.0, 0.0), yaw(0.0))]
    write(path, BagSpec(mounts=mounts, odom_tf=("odom", "base_link"), nan_odometry_at=0))
    log = read_bag(path)
    assert log.skipped_odometry == 1 and log.odometry.shape == (10, 4)
    assert log.scans[0].laser.offset == pytest.approx((0.1, 0.0, 0.0))


def test_a_mount_with_a_non_finite_translation_is_refused(tmp_path: Path) -> None:
    path = tmp_path / "nan_mount"
    write_laser_on_base_link(path, (math.nan, 0.0, 0.0), yaw(0.0))
    with pytest.raises(
        ValueError, match=r"tf base_link -> laser: a transform's translation .* not finite"
    ):
        read_bag(path)


def test_namespaced_tf_with_the_mounts_on_the_global_tf_static(tmp_path: Path) -> None:
    path = tmp_path / "nsg"
    mounts = [Mount("robot1/base_link", "robot1/laser", (-0.1, 0.0, 0.0), roll(math.pi))]
    spec = BagSpec(
        mounts=mounts,
        odom_tf=("robot1/odom", "robot1/base_link"),
        tf_topic="/robot1/tf",
        static_topic="/tf_static",
        laser_frame="robot1/laser",
    )
    write(path, spec)
    # no leading slash, and the odometry frame found as the one moving transform there is
    log = read_bag(path, tf_topic="robot1/tf")
    assert log.odometry_source == "/robot1/tf robot1/odom -> robot1/base_link"
    assert log.laser_offset_source == "tf robot1/base_link -> robot1/laser (upside down)"
    assert log.scans[0].laser.offset == pytest.approx((-0.1, 0.0, 0.0), abs=1e-12)
    flipped = read_bag(path, tf_topic="/robot1/tf", laser_upside_down=False)
    assert flipped.laser_offset_source.endswith("(upright, as given)")
