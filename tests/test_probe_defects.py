"""The defects an outside probe found (issue 19, D1-D6), each kept fixed: every error names
the file or the field and says what would fix it, and a refused step changes nothing."""

from __future__ import annotations

import gzip
import math
from pathlib import Path

import numpy as np
import pytest

from _room import LASER, room_segments, scan
from fusion_slam import FusionSlam, LaserSpec, SlamConfig
from fusion_slam.cli import main
from fusion_slam.io import read_bag, read_carmen


def _flaser_log(scans: int = 30, params: str = "") -> str:
    lines = [params] if params else []
    for i in range(scans):
        ranges = " ".join(["2.0"] * 180)
        x = 0.05 * i
        lines.append(f"FLASER 180 {ranges} {x} 0 0 {x} 0 0 {100 + 0.2 * i:.3f} host {i}")
    return "\n".join(lines) + "\n"


# -- D1: a damaged gzip log ------------------------------------------------------------------


@pytest.fixture
def damaged_gzip(tmp_path: Path) -> Path:
    damaged = bytearray(gzip.compress(_flaser_log(200).encode(), mtime=0))
    damaged[10] ^= 0xFF  # the first byte of the deflate stream
    path = tmp_path / "damaged.clf.gz"
    path.write_bytes(bytes(damaged))
    return path


def test_d1_a_damaged_gzip_log_is_a_value_error_naming_the_file(damaged_gzip: Path):
    with pytest.raises(ValueError, match="damaged or cut short") as info:
        read_carmen(damaged_gzip)
    assert str(damaged_gzip) in str(info.value)
    with pytest.warns(UserWarning, match="damaged or cut short"):
        log = read_carmen(damaged_gzip, on_error="skip")
    assert log.scans == []


def test_d1_run_on_a_damaged_gzip_log_is_one_line(damaged_gzip: Path, tmp_path: Path, capsys):
    code = main(["run", str(damaged_gzip), "--out", str(tmp_path / "out"), "--quiet"])
    err = capsys.readouterr().err.strip()
    assert code != 0 and "Traceback" not in err and err.count("\n") == 0
    assert str(damaged_gzip) in err


# -- D2: an odometry jump, and map() bounded ------------------------------------------------


def _stepped(**config: object) -> FusionSlam:
    slam = FusionSlam(SlamConfig(particles=3, threads=1, **config), LASER)  # type: ignore[arg-type]
    slam.step(scan(room_segments(), (2.0, 2.0, 0.0)), (2.0, 2.0, 0.0), stamp=0.0)
    return slam


def test_d2_an_odometry_jump_is_refused_with_its_figures_and_changes_nothing():
    slam = _stepped()
    before = (slam.steps, slam.pose, slam.map_memory_bytes())
    with pytest.raises(ValueError) as info:
        slam.step(scan(room_segments(), (2.0, 2.0, 0.0)), (1402.0, 2.0, 0.0), stamp=0.1)
    message = str(info.value)
    assert "jumped 1400.00 m" in message and "max_odometry_jump = 5.0 m" in message
    assert "(2.00, 2.00)" in message and "(1402.00, 2.00)" in message
    assert (slam.steps, slam.pose, slam.map_memory_bytes()) == before
    # The filter goes on with the next good step.
    slam.step(scan(room_segments(), (2.1, 2.0, 0.0)), (2.1, 2.0, 0.0), stamp=0.2)
    assert slam.steps == 2


def test_d2_map_refuses_a_dense_grid_over_its_cap():
    # With no jump limit, a 1.4 km jump is taken; the sparse tiles stay small, and map()
    # refuses the dense grid over the whole span instead of allocating gigabytes.
    slam = _stepped(max_odometry_jump=0.0)
    far = (1002.0, 202.0, 0.0)  # 1000 m x 200 m: 80 million cells at 0.05 m
    slam.step(scan(room_segments(), (2.0, 2.0, 0.0)), far, stamp=0.1)
    assert slam.map_memory_bytes() < 50e6
    with pytest.raises(ValueError, match="above the limit of 67108864 for a dense map"):
        slam.map()


# -- D4: config errors where the config is built, naming the field -------------------------


def test_d4_a_fused_proposal_grid_too_large_names_its_fields():
    with pytest.raises(ValueError, match="sample_range_xy = 1.0 m with sample_step_xy"):
        SlamConfig(sample_range_xy=1.0)


def test_d4_a_max_range_below_the_lasers_range_min_names_max_range():
    laser = LaserSpec(-math.pi, math.radians(1.0), 360, 0.12, 3.5)
    with pytest.raises(ValueError, match=r"max_range = 0.1 m cuts every beam.*range_min \(0.12"):
        FusionSlam(SlamConfig(max_range=0.1), laser)


def test_d4_a_resolution_too_fine_is_refused_by_the_config():
    with pytest.raises(ValueError, match="resolution must be at least 0.001 m"):
        SlamConfig(resolution=1e-4)


# -- D5: read_bag on what is not a bag -------------------------------------------------------


def test_d5_read_bag_on_garbage_names_the_path(tmp_path: Path):
    pytest.importorskip("rosbags")
    rng = np.random.default_rng(5)
    garbage = tmp_path / "garbage.bag"
    garbage.write_bytes(rng.bytes(3000))
    bad_meta = tmp_path / "bad_meta"
    bad_meta.mkdir()
    (bad_meta / "metadata.yaml").write_bytes(b"\x80\x81" + rng.bytes(500))
    empty = tmp_path / "emptydir"
    empty.mkdir()
    for path, expect in [
        (garbage, "cannot read the bag"),
        (bad_meta, "cannot read the bag"),
        (empty, "without metadata.yaml is not a ROS 2 bag"),
    ]:
        with pytest.raises(ValueError, match=expect) as info:
            read_bag(path)
        assert str(path) in str(info.value)


# -- D6: absurd values -----------------------------------------------------------------------


def test_d6_an_absurd_laser_offset_param_names_the_line(tmp_path: Path):
    log = tmp_path / "offset.clf"
    log.write_text(_flaser_log(5, params="PARAM robot_frontlaser_offset 1e300 host 0"))
    with pytest.raises(ValueError, match=r"offset.clf:1: .*robot_frontlaser_offset = 1e\+300 m"):
        read_carmen(log)


def test_d6_a_binary_file_is_not_read_as_an_empty_log(tmp_path: Path):
    path = tmp_path / "random.clf"
    path.write_bytes(np.random.default_rng(1).bytes(20000))
    with pytest.raises(ValueError, match="not a CARMEN log"):
        read_carmen(path)
    # An empty file and a file of comments are logs with no scans, not errors.
    (tmp_path / "empty.clf").write_text("")
    assert read_carmen(tmp_path / "empty.clf").scans == []


@pytest.mark.parametrize(
    ("field", "value", "expect"),
    [
        ("angle_min", 1e300, "angle_min must be within"),
        ("angle_increment", 1e-300, "angle_increment| must be at least"),
        ("offset", (1e300, 0.0, 0.0), "offset must be finite, within"),
    ],
)
def test_d6_absurd_laser_values_are_refused(field: str, value: object, expect: str):
    args: dict[str, object] = dict(
        angle_min=-math.pi, angle_increment=0.01, count=100, range_min=0.1, range_max=10.0
    )
    args[field] = value
    with pytest.raises(ValueError, match=expect):
        LaserSpec(**args)  # type: ignore[arg-type]


def test_d6_a_stamp_far_in_the_future_is_refused_and_does_not_poison_the_filter():
    slam = _stepped()
    ranges = scan(room_segments(), (2.0, 2.0, 0.0))
    with pytest.raises(ValueError, match="a clock that jumped"):
        slam.step(ranges, (2.0, 2.0, 0.0), stamp=1e300)
    slam.step(ranges, (2.0, 2.0, 0.0), stamp=0.5)  # still accepted
    fresh = FusionSlam(SlamConfig(particles=3, threads=1), LASER)
    with pytest.raises(ValueError, match="stamps are seconds"):
        fresh.step(ranges, (2.0, 2.0, 0.0), stamp=1e300)
    assert fresh.steps == 0
