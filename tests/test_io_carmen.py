"""CARMEN log reading and corrected-log writing."""

from __future__ import annotations

import bz2
import gzip
import math
import warnings
from pathlib import Path

import numpy as np
import pytest

from _shared_data import radish_file
from fusion_slam.geometry import wrap_angle
from fusion_slam.io.carmen import (
    FLASER_RANGE_MAX,
    flaser_laser_spec,
    iter_carmen_scans,
    monotone_stamps,
    read_carmen,
    write_carmen_corrected,
)
from fusion_slam.io.carmen import writer as carmen_writer
from fusion_slam.io.records import LaserScanRecord
from fusion_slam.laser import LaserSpec


def excerpt(name: str, lines: int, tmp_path: Path) -> Path:
    """The first ``lines`` lines of a radish log, as a plain file."""
    out = tmp_path / name.replace(".bz2", "")
    with bz2.open(radish_file(name), "rt") as src, open(out, "w") as dst:
        for _, line in zip(range(lines), src, strict=False):
            dst.write(line)
    return out


def flaser_line(ranges: list[float], pose: tuple[float, float, float], stamp: float) -> str:
    r = " ".join(f"{v:.2f}" for v in ranges)
    p = " ".join(f"{v:.6f}" for v in pose)
    return f"FLASER {len(ranges)} {r} {p} {p} {stamp:.6f} host {stamp - 100.0:.6f}\n"


def test_intel_excerpt(tmp_path: Path) -> None:
    log = read_carmen(excerpt("intel.clf.bz2", 40, tmp_path))
    assert log.params["robot_frontlaser_offset"] == "0.0"
    assert log.skipped["#"] == 9
    assert len(log.scans) > 5
    first = log.scans[0]
    assert first.ranges.dtype == np.float32 and first.ranges.shape == (180,)
    assert first.ranges[0] == pytest.approx(1.07)
    assert first.stamp == pytest.approx(976052857.34, abs=0.1)
    assert first.odom == pytest.approx((0.0, 0.0, -0.002458))
    assert first.laser.count == 180
    assert first.laser.angle_min == pytest.approx(-math.pi / 2)
    assert math.degrees(first.laser.angle_max) == pytest.approx(89.0)
    assert first.laser.range_max == FLASER_RANGE_MAX
    assert log.odometry.shape[1] == 4 and log.odometry[0, 0] == pytest.approx(976052857.337284)
    assert log.truepos is None


def test_no_return_codes_are_not_returns() -> None:
    spec = flaser_laser_spec(180)
    ranges = np.array([81.83, 81.91, 50.0, 49.99, 0.0, 3.0] + [1.0] * 174, dtype=np.float32)
    rec = LaserScanRecord(stamp=0.0, ranges=ranges, odom=(0, 0, 0), laser=spec)
    assert rec.valid_mask()[:6].tolist() == [False, False, False, True, False, True]


@pytest.mark.parametrize(
    ("count", "last_deg", "step_deg"),
    [(180, 89.0, 1.0), (181, 90.0, 1.0), (361, 90.0, 0.5), (360, 89.5, 0.5), (1, -90.0, 180.0)],
)
def test_flaser_geometry(count: int, last_deg: float, step_deg: float) -> None:
    spec = flaser_laser_spec(count)
    assert math.degrees(spec.angle_min) == pytest.approx(-90.0)
    assert math.degrees(spec.angle_max) == pytest.approx(last_deg)
    assert math.degrees(spec.angle_increment) == pytest.approx(step_deg)


def test_param_offset_and_truepos(tmp_path: Path) -> None:
    path = tmp_path / "offset.clf"
    path.write_text(
        "# comment\n"
        "PARAM robot_frontlaser_offset 0.25 nohost 0\n"
        "PARAM robot_frontlaser_side_offset -0.05 nohost 0\n"
        "PARAM robot_frontlaser_angular_offset 0.1 nohost 0\n"
        "TRUEPOS 1.0 2.0 0.0 0 0 0 10.0 host 0\n"
        + flaser_line([1.0, 2.0, 3.0], (0.1, 0.2, 0.3), 10.5)
        + "SOMETHING_NEW 1 2 3\n"
        "TRUEPOS 2.0 4.0 1.0 0 0 0 11.0 host 1\n"
        + flaser_line([1.0, 2.0, 3.0], (0.1, 0.2, 0.3), 12.0)
    )
    log = read_carmen(path)
    assert log.scans[0].laser.offset == pytest.approx((0.25, -0.05, 0.1))
    assert log.scans[0].laser.count == 3
    assert math.degrees(log.scans[0].laser.angle_max) == pytest.approx(90.0)
    assert log.scans[0].truth == pytest.approx((1.5, 3.0, 0.5))
    assert log.scans[1].truth is None  # 1 s after the last TRUEPOS: too far to extrapolate
    assert log.truepos is not None and log.truepos.shape == (2, 4)
    assert log.skipped == {"#": 1, "SOMETHING_NEW": 1}


def test_truepos_is_extrapolated_a_little_beyond_its_ends(tmp_path: Path) -> None:
    # A logger stopped just after a scan leaves that scan after the last TRUEPOS line. Scans
    # within 0.1 s of an end get the pose on the end segment's line (here the robot moves
    # 1 m/s and turns 0.2 rad/s, or crosses ±pi); scans further out get none.
    path = tmp_path / "ends.clf"
    step = 2 * math.pi - 6.2  # from 3.1 to -3.1 rad, across pi
    path.write_text(
        "TRUEPOS 1.0 0.0 0.0 0 0 0 10.0 host 0\n"
        "TRUEPOS 2.0 0.0 0.2 0 0 0 11.0 host 0\n"
        "TRUEPOS 3.0 0.0 3.1 0 0 0 12.0 host 0\n"
        "TRUEPOS 4.0 0.0 -3.1 0 0 0 13.0 host 0\n"
        + "".join(
            flaser_line([1.0, 2.0, 3.0], (0.0, 0.0, 0.0), t)
            for t in (9.85, 9.95, 10.5, 13.0001, 13.1, 13.2)
        )
    )
    truth = [s.truth for s in read_carmen(path).scans]
    assert truth[0] is None  # 0.15 s before the first TRUEPOS
    assert truth[1] == pytest.approx((0.95, 0.0, -0.01))
    assert truth[2] == pytest.approx((1.5, 0.0, 0.1))
    assert truth[3] == pytest.approx((4.0001, 0.0, -3.1 + 0.0001 * step))
    assert truth[4] == pytest.approx((4.1, 0.0, -3.1 + 0.1 * step))
    assert truth[5] is None  # 0.2 s after the last


def test_truepos_with_a_repeated_stamp_uses_the_last_line(tmp_path: Path) -> None:
    path = tmp_path / "repeat.clf"
    path.write_text(
        "TRUEPOS 0.0 0.0 0.0 0 0 0 10.0 host 0\n"
        "TRUEPOS 5.0 5.0 0.0 0 0 0 11.0 host 0\n"  # replaced by the next line
        "TRUEPOS 2.0 0.0 0.0 0 0 0 11.0 host 0\n"
        "TRUEPOS 4.0 0.0 0.0 0 0 0 12.0 host 0\n"
        + flaser_line([1.0, 2.0, 3.0], (0.0, 0.0, 0.0), 10.5)
        + flaser_line([1.0, 2.0, 3.0], (0.0, 0.0, 0.0), 11.0)
        + flaser_line([1.0, 2.0, 3.0], (0.0, 0.0, 0.0), 11.5)
    )
    with pytest.warns(UserWarning, match=r"1 TRUEPOS line\(s\) share their stamp"):
        log = read_carmen(path)
    # by hand: halfway from (0, 0) to the kept (2, 0), at it, halfway on to (4, 0)
    assert [s.truth for s in log.scans] == [
        pytest.approx((1.0, 0.0, 0.0)),
        pytest.approx((2.0, 0.0, 0.0)),
        pytest.approx((3.0, 0.0, 0.0)),
    ]
    assert log.truepos is not None and log.truepos.shape == (4, 4)


def test_truepos_repeated_with_the_same_pose_is_silent(tmp_path: Path) -> None:
    path = tmp_path / "same.clf"
    path.write_text(
        "TRUEPOS 1.0 0.0 0.5 0 0 0 10.0 host 0\n"
        "TRUEPOS 1.0 0.0 0.5 0 0 0 10.0 host 0\n"
        "TRUEPOS 3.0 0.0 0.5 0 0 0 11.0 host 0\n"
        + flaser_line([1.0, 2.0, 3.0], (0.0, 0.0, 0.0), 10.25)
    )
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        log = read_carmen(path)
    assert log.scans[0].truth == pytest.approx((1.5, 0.0, 0.5))


def test_robotlaser1_negative_increment(tmp_path: Path) -> None:
    ranges = [1.0, 2.0, 3.0, 81.9, 5.0]
    remissions = [0.5] * 5
    laser_pose = (1.0 + 0.2 * math.cos(0.5), 2.0 + 0.2 * math.sin(0.5), 0.5 + math.pi)
    robot_pose = (1.0, 2.0, 0.5)
    line = (
        "ROBOTLASER1 0 1.570796 3.141593 -0.785398 81.9 0.01 0 5 "
        + " ".join(map(str, ranges))
        + " 5 "
        + " ".join(map(str, remissions))
        + " "
        + " ".join(f"{v:.9f}" for v in laser_pose + robot_pose)
        + " 0.3 0.1 0.5 0.2 0.0 123.456 host 1.0\n"
    )
    path = tmp_path / "rl.clf"
    path.write_text(line)
    (scan,) = read_carmen(path).scans
    assert scan.laser.angle_min == pytest.approx(math.pi / 2)
    assert scan.laser.angle_increment == pytest.approx(-math.pi / 4)
    assert math.degrees(scan.laser.angle_max) == pytest.approx(-90.0, abs=1e-4)
    assert scan.laser.range_max == pytest.approx(81.9)
    assert scan.valid_mask().tolist() == [True, True, True, False, True]
    assert scan.odom == pytest.approx(robot_pose)
    x, y, yaw = scan.laser.offset
    assert (x, y) == pytest.approx((0.2, 0.0), abs=1e-6)
    assert abs(math.remainder(yaw - math.pi, 2 * math.pi)) < 1e-6
    assert scan.stamp == pytest.approx(123.456)


@pytest.mark.parametrize(("start", "step"), [(-math.pi, 1.0), (math.pi, -1.0), (3 * math.pi, 1.0)])
def test_robotlaser1_start_angle_keeps_its_sweep_in_the_circle(
    tmp_path: Path, start: float, step: float
) -> None:
    count = 360
    increment = step * 2 * math.pi / count
    line = (
        f"ROBOTLASER1 0 {start!r} {2 * math.pi - abs(increment)!r} {increment!r} 10 0.01 0 "
        f"{count} " + " ".join(["1.0"] * count) + " 0 0 0 0 0 0 0 0 0 0 0 0 1.0 host 1.0\n"
    )
    path = tmp_path / "circle.clf"
    path.write_text(line)
    (scan,) = read_carmen(path).scans
    # by hand: the sweep starts at -pi going up, or at +pi going down (3 pi is -pi)
    expected = -math.pi if step > 0 else math.pi
    assert scan.laser.angle_min == pytest.approx(expected, abs=1e-12)
    assert -math.pi - 1e-9 <= scan.laser.angle_max <= math.pi + 1e-9


def test_full_circle_any_count(tmp_path: Path) -> None:
    count = 720
    inc = 2 * math.pi / count
    rl = (
        f"ROBOTLASER1 0 -3.141593 6.283185 {inc:.9f} 30 0.01 0 {count} "
        + " ".join(["2.5"] * count)
        + " 0 0 0 0 0 0 0 0 0 0 0 0 5.0 h 0\n"
    )
    path = tmp_path / "full.clf"
    path.write_text(rl)
    (scan,) = read_carmen(path).scans
    assert scan.laser.count == count
    assert (scan.laser.angle_max - scan.laser.angle_min) == pytest.approx(2 * math.pi - inc)


def robotlaser1_line(
    ranges: list[float], robot: tuple[float, float, float], mount: tuple[float, float, float]
) -> str:
    """A ROBOTLASER1 line, poses printed with 6 decimals as CARMEN does."""
    x, y, th = robot
    mx, my, mth = mount
    laser = (
        x + mx * math.cos(th) - my * math.sin(th),
        y + mx * math.sin(th) + my * math.cos(th),
        th + mth,
    )
    poses = " ".join(f"{v:.6f}" for v in laser + robot)
    return (
        f"ROBOTLASER1 0 -1.570796 3.141593 0.785398 30 0.01 0 {len(ranges)} "
        + " ".join(f"{r:.3f}" for r in ranges)
        + f" 0 {poses} 0 0 0 0 0 5.0 h 0\n"
    )


def test_robotlaser1_mounting_offset_is_one_laser_despite_printed_rounding(
    tmp_path: Path,
) -> None:
    # Each line's offset comes from two 6-decimal poses, so it differs by ~1e-6 from line to
    # line; the reader must still give one laser (the pipeline refuses a changing geometry).
    mount = (0.25, -0.05, 0.2)
    lines = [
        robotlaser1_line([2.0] * 5, (10.0 + 0.37 * i, -3.0 + 0.11 * i, 0.3 * i), mount)
        for i in range(40)
    ]
    path = tmp_path / "mounted.clf"
    path.write_text("".join(lines))
    scans = read_carmen(path).scans
    assert len({id(s.laser) for s in scans}) == 1
    assert scans[0].laser.offset == pytest.approx(mount, abs=1e-5)
    # A genuinely different mounting is still a different laser.
    path.write_text(lines[0] + robotlaser1_line([2.0] * 5, (10.0, -3.0, 0.0), (0.3, 0.0, 0.2)))
    a, b = read_carmen(path).scans
    assert a.laser != b.laser and b.laser.offset[0] == pytest.approx(0.3, abs=1e-5)


def test_full_circle_as_printed_both_ends(tmp_path: Path) -> None:
    # 721 beams at 0.5° with both ends, the increment printed with %f: the span is
    # 6.28344 rad, 2.5e-4 over 2π. That is one turn as far as the laser is concerned.
    rl = (
        "ROBOTLASER1 0 -3.141593 6.283185 0.008727 30 0.01 0 721 "
        + " ".join(["2.5"] * 721)
        + " 0 0 0 0 0 0 0 0 0 0 0 0 5.0 h 0\n"
    )
    path = tmp_path / "full721.clf"
    path.write_text(rl)
    (scan,) = read_carmen(path).scans
    assert scan.laser.count == 721


@pytest.mark.parametrize("compress", ["gz", "bz2", "gz-named-clf"])
def test_compressed_detected_by_magic(tmp_path: Path, compress: str) -> None:
    text = flaser_line([1.0] * 180, (1, 2, 3), 5.0) + "ODOM 1 2 3 0 0 0 5.0 host 0\n"
    if compress == "bz2":
        path = tmp_path / "log.clf.bz2"
        path.write_bytes(bz2.compress(text.encode()))
    else:
        path = tmp_path / ("log.clf" if compress == "gz-named-clf" else "log.clf.gz")
        path.write_bytes(gzip.compress(text.encode()))
    log = read_carmen(path)
    assert len(log.scans) == 1 and log.odometry.tolist() == [[5.0, 1.0, 2.0, 3.0]]


@pytest.mark.parametrize("compress", [None, "bz2", "gz"])
def test_a_log_read_from_a_pipe_is_read_whole(compress: str | None) -> None:
    # The compression sniff used to open the file a second time: on a pipe (`cat log |
    # fusion-slam run /dev/stdin`) that lost the first bytes, and the first scans, silently.
    import subprocess
    import sys

    text = "".join(flaser_line([1.0] * 180, (0.1 * i, 0, 0), 5.0 + i) for i in range(50))
    data = {
        None: text.encode(),
        "bz2": bz2.compress(text.encode()),
        "gz": gzip.compress(text.encode()),
    }
    code = (
        "from fusion_slam.io.carmen import read_carmen; print(len(read_carmen('/dev/stdin').scans))"
    )
    done = subprocess.run(
        [sys.executable, "-c", code], input=data[compress], capture_output=True, check=True
    )
    assert done.stdout.decode().strip() == "50"


@pytest.mark.parametrize(
    ("line", "message"),
    [
        ("FLASER 180 1.0 2.0 0 0 0 0 0 0 1.0 h 0\n", "180 beams need"),
        ("FLASER 3 1.0 x 3.0 0 0 0 0 0 0 1.0 h 0\n", "'x' is not a number"),
        ("FLASER 3 1.0 2.0 3.0 0 nan 0 0 0 0 1.0 h 0\n", "not finite"),
        ("FLASER three 1.0\n", "not an integer"),
        ("FLASER 0 0 0 0 0 0 0 1.0 h 0\n", "at least one beam"),
        ("ODOM 1 2\n", "at least 8 fields"),
        ("PARAM robot_frontlaser_offset abc h 0\n", "not a number"),
        # One value more than announced would shift the poses and the stamp by one field.
        ("FLASER 3 1.0 2.0 3.0 4.0 0 0 0 0 0 0 1.0 h 0\n", "counts do not match"),
        ("FLASER 3 1.0 2.0 3.0 0 0 0 0 0 0 1.0 h 0 extra\n", "counts do not match"),
        (
            "ROBOTLASER1 0 -1.57 3.14 1.57 30 0.01 0 3 1 2 3 2 0.5 0.5 0.5 "
            + "0 0 0 0 0 0 0 0 0 0 0 7.0 h 0\n",
            "3 beams and 2 remissions announced",
        ),
    ],
)
def test_malformed_line_raises_with_location(tmp_path: Path, line: str, message: str) -> None:
    path = tmp_path / "bad.clf"
    path.write_text("# ok\n" + flaser_line([1.0, 2.0], (0, 0, 0), 1.0) + line)
    with pytest.raises(ValueError, match=rf"bad\.clf:3: malformed .*{message}"):
        read_carmen(path)


@pytest.mark.parametrize("on_error", ["raise", "skip"])
def test_a_cut_short_last_line_is_skipped_whatever_on_error(tmp_path: Path, on_error) -> None:
    # A logger killed mid-write leaves half a line and no newline after it.
    lines = [flaser_line([1.0, 2.0, 3.0], (0.1 * i, 0, 0), 10.0 + i) for i in range(5)]
    cut = tmp_path / "cut.clf"
    cut.write_text("".join(lines) + lines[0][: len(lines[0]) // 2])
    with pytest.warns(UserWarning, match=r"cut\.clf:6: the last line.*cut short"):
        log = read_carmen(cut, on_error=on_error)
    assert [s.stamp for s in log.scans] == [10.0, 11.0, 12.0, 13.0, 14.0]
    assert log.skipped == {"truncated": 1}
    with pytest.warns(UserWarning, match="cut short"):
        assert len(list(iter_carmen_scans(cut))) == 5
    # The same half line with a newline after it is a malformed line, not a cut-off end.
    ended = tmp_path / "ended.clf"
    ended.write_text("".join(lines) + lines[0][: len(lines[0]) // 2] + "\n")
    with pytest.raises(ValueError, match=r"ended\.clf:6: malformed FLASER line"):
        read_carmen(ended)


def test_a_cut_short_compressed_log_is_an_error_or_keeps_what_was_read(tmp_path: Path) -> None:
    text = "".join(f"FLASER 3 1 2 3 {i} 0 0 {i} 0 0 {i}.0 h 0\n" for i in range(20000))
    data = gzip.compress(text.encode())
    path = tmp_path / "cut.clf.gz"
    path.write_bytes(data[: len(data) // 2])
    with pytest.raises(ValueError, match=r"cut\.clf\.gz: the file is damaged or cut short"):
        read_carmen(path)
    with pytest.warns(UserWarning, match="the lines before it were read"):
        log = read_carmen(path, on_error="skip")
    assert 1000 < len(log.scans) < 20000
    assert log.scan_stamps()[:3].tolist() == [0.0, 1.0, 2.0]


def test_malformed_lines_can_be_skipped_and_counted(tmp_path: Path) -> None:
    path = tmp_path / "bad.clf"
    path.write_text(
        flaser_line([1.0, 2.0], (0, 0, 0), 1.0)
        + "FLASER 5 1 2\n"
        + "ODOM 1 2\n"
        + flaser_line([1.0, 2.0], (0, 0, 0), 2.0)
    )
    with pytest.warns(UserWarning, match="skipped 2 malformed"):
        log = read_carmen(path, on_error="skip")
    assert len(log.scans) == 2 and log.skipped["malformed"] == 2


def test_out_of_order_stamps_keep_file_order(tmp_path: Path) -> None:
    stamps = [1.0, 1.2, 1.9, 1.4, 1.6, 2.0]
    path = tmp_path / "jitter.clf"
    path.write_text("".join(flaser_line([1.0], (0.1 * i, 0, 0), t) for i, t in enumerate(stamps)))
    log = read_carmen(path)
    assert log.scan_stamps().tolist() == pytest.approx(stamps)  # as written
    assert log.scan_odometry()[:, 0].tolist() == pytest.approx([0.0, 0.1, 0.2, 0.3, 0.4, 0.5])
    assert log.out_of_order_scans == 1
    assert monotone_stamps(log.scan_stamps()).tolist() == pytest.approx(
        [1.0, 1.2, 1.9, 1.9, 1.9, 2.0]
    )
    streamed = list(iter_carmen_scans(path))
    assert [s.stamp for s in streamed] == pytest.approx(stamps)


def test_write_corrected_round_trip(tmp_path: Path) -> None:
    log = read_carmen(excerpt("aces.clf.bz2", 60, tmp_path))
    n = len(log.scans)
    stamps = log.scan_stamps()
    poses = np.column_stack([np.linspace(0, 1, n), np.linspace(2, 3, n), np.linspace(3, 4, n)])
    out = tmp_path / "corrected.clf"
    write_carmen_corrected(out, stamps, poses, log.scans)
    again = read_carmen(out)
    assert again.scan_stamps() == pytest.approx(stamps, abs=1e-6)
    expected = poses.copy()
    expected[:, 2] = wrap_angle(expected[:, 2])
    assert again.scan_odometry() == pytest.approx(expected, abs=1e-6)
    for a, b in zip(again.scans, log.scans, strict=True):
        np.testing.assert_allclose(a.ranges, b.ranges, atol=1e-3)
    first = out.read_text().splitlines()[2].split()
    # Both pose triples carry the estimate; the ipc timestamp follows them.
    assert first[182:185] == first[185:188]
    assert float(first[188]) == pytest.approx(stamps[0], abs=1e-6)


def test_write_corrected_keeps_the_laser_mounting(tmp_path: Path) -> None:
    stamps = [1.0, 2.0]
    poses = np.array([[0.0, 0.0, 0.0], [0.5, 0.1, 0.2]])
    out = tmp_path / "mounted.clf"
    write_carmen_corrected(out, stamps, poses, [np.ones(181)] * 2, laser_offset=(0.3, -0.02, 0.1))
    again = read_carmen(out)
    assert again.scans[0].laser.offset == pytest.approx((0.3, -0.02, 0.1))
    assert again.scan_odometry() == pytest.approx(poses, abs=1e-6)
    # No offset, no PARAM line (the file stays what the evaluation tools expect).
    write_carmen_corrected(out, stamps, poses, [np.ones(181)] * 2)
    assert "PARAM" not in out.read_text()


def test_write_corrected_rejects_mismatch(tmp_path: Path) -> None:
    with pytest.raises(ValueError, match="one scan per stamp"):
        write_carmen_corrected(tmp_path / "x.clf", [1.0, 2.0], np.zeros((2, 3)), [np.ones(3)])
    with pytest.raises(ValueError, match="poses must have shape"):
        write_carmen_corrected(tmp_path / "x.clf", [1.0], np.zeros((2, 3)), [np.ones(3)])
    with pytest.raises(ValueError, match="one laser gives one beam count"):
        write_carmen_corrected(tmp_path / "x.clf", [1.0, 2.0], np.zeros((2, 3)), [[1.0], [1, 2]])
    with pytest.raises(ValueError, match="1-D"):
        write_carmen_corrected(tmp_path / "x.clf", [1.0], np.zeros((1, 3)), [np.ones((2, 2))])


def test_line_writers_take_precision_and_no_return_as_parameters() -> None:
    ranges = np.array([1.23456, np.inf, 70.0, np.nan])
    pose = (1.0, -2.0, 0.5)
    line = carmen_writer.flaser_line(ranges, pose, pose, 10.25, "h", logger_stamp=0.25)
    assert line == (
        "FLASER 4 1.235 0.000 70.000 0.000 1.000000 -2.000000 0.500000 "
        "1.000000 -2.000000 0.500000 10.250000 h 0.250000"
    )
    line = carmen_writer.flaser_line(
        ranges, pose, pose, 1.0, "h", pose_decimals=2, range_decimals=4, no_return=50.0, cap=50.0
    )
    assert line.split()[2:6] == ["1.2346", "50.0000", "50.0000", "50.0000"]
    assert line.split()[6:9] == ["1.00", "-2.00", "0.50"]
    assert carmen_writer.odom_line(pose, 0.1, -0.2, 3.0, "h", pose_decimals=3) == (
        "ODOM 1.000 -2.000 0.500 0.100000 -0.200000 0.000000 3.000000 h 3.000000"
    )
    truth = (1.5, -2.5, 0.25)
    assert carmen_writer.truepos_line(truth, pose, 3.0, "h").split()[1:7] == [
        "1.500000", "-2.500000", "0.250000", "1.000000", "-2.000000", "0.500000"
    ]  # fmt: skip
    # ROBOTLASER1: its own geometry, no return = max_range, laser pose = robot pose ⊕ offset.
    laser = LaserSpec(0.0, math.pi / 2, 3, 0.1, 3.5, offset=(0.2, 0.0, math.pi))
    tokens = carmen_writer.robotlaser1_line(
        laser, np.array([1.0, np.inf, 9.0]), (1.0, 2.0, math.pi / 2), 0.3, 0.0, 4.0, "h"
    ).split()
    assert tokens[:3] == ["ROBOTLASER1", "99", "0"]
    assert tokens[3:8] == [f"{math.pi:.17g}", f"{math.pi / 2:.17g}", "3.5", "0", "0"]
    assert tokens[8:13] == ["3", "1.000", "3.500", "3.500", "0"]
    assert [float(v) for v in tokens[13:16]] == pytest.approx([1.0, 2.2, -math.pi / 2])
    assert tokens[16:19] == ["1.000000", "2.000000", "1.570796"]


def odom_line(pose: tuple[float, float, float], stamp: float) -> str:
    p = " ".join(f"{v:.6f}" for v in pose)
    return f"ODOM {p} 0.0 0.0 0.0 {stamp:.6f} host {stamp - 100.0:.6f}\n"


def test_stale_scan_odometry_is_interpolated_at_the_scan_stamp(tmp_path: Path) -> None:
    # ODOM at 1.0 s and 1.2 s; the scan at 1.15 s carries the 1.0 s reading (CARMEN's stale
    # triple), so at its stamp it is 3/4 of the way to the 1.2 s reading; the angle crosses ±π.
    a, b = (1.0, 2.0, 3.1), (1.4, 2.2, -3.1)
    path = tmp_path / "stale.clf"
    path.write_text(
        odom_line(a, 1.0)
        + flaser_line([1.0] * 180, a, 1.15)
        + odom_line(b, 1.2)
        # a scan whose triple is not the last reading (already corrected) is kept
        + flaser_line([1.0] * 180, (9.0, 9.0, 0.0), 1.21)
        + odom_line(b, 1.4)
        # a scan after the last ODOM line has nothing to interpolate towards
        + flaser_line([1.0] * 180, b, 1.5)
    )
    log = read_carmen(path)
    assert log.interpolated_odometry == 1
    first, kept, last = log.scans
    turn = 2 * math.pi - 6.2  # from 3.1 to -3.1 rad through π: +0.0832 rad
    expected_theta = math.remainder(3.1 + 0.75 * turn, 2 * math.pi)
    assert first.odom == pytest.approx((1.3, 2.15, expected_theta), abs=1e-9)
    assert kept.odom == pytest.approx((9.0, 9.0, 0.0))
    assert last.odom == pytest.approx(b)
    assert [s.odom for s in iter_carmen_scans(path)] == [s.odom for s in log.scans]
    as_logged = read_carmen(path, odometry="as_logged")
    assert as_logged.interpolated_odometry == 0
    assert as_logged.scans[0].odom == pytest.approx(a)
    with pytest.raises(ValueError, match="odometry must be"):
        read_carmen(path, odometry="nearest")  # type: ignore[arg-type]


def test_odometry_is_kept_as_logged_when_stamps_go_backwards(tmp_path: Path) -> None:
    a, b = (1.0, 2.0, 0.0), (1.4, 2.2, 0.0)
    path = tmp_path / "jitter.clf"
    path.write_text(
        odom_line(a, 1.0)
        + flaser_line([1.0] * 180, a, 1.15)
        + odom_line(b, 1.2)
        + flaser_line([1.0] * 180, b, 1.1)  # the scan clock jumps back
        + odom_line(b, 1.4)
    )
    log = read_carmen(path)
    assert log.interpolated_odometry == 0
    assert log.scans[0].odom == pytest.approx(a)
    # Streaming cannot look ahead: it interpolated the first scan before seeing the jump.
    streamed = list(iter_carmen_scans(path))
    assert streamed[0].odom == pytest.approx((1.3, 2.15, 0.0))
    assert streamed[1].odom == pytest.approx(b)


def test_aces_scan_odometry_is_interpolated_and_intel_is_not() -> None:
    aces = read_carmen(radish_file("aces.clf.bz2"))
    intel = read_carmen(radish_file("intel.clf.bz2"))
    assert aces.interpolated_odometry > 0.95 * len(aces.scans)
    assert intel.interpolated_odometry == 0
