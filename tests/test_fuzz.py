"""Property-based fuzzing of the entry points (issue 19), at a size that fits the suite: bad
input raises TypeError or ValueError (never a crash, a panic's RuntimeError, or another
exception), and a refused step leaves the filter exactly as it was (its state file is the same
byte for byte). ``benches/fuzz.py`` runs the same targets for minutes with atheris."""

from __future__ import annotations

import math
import warnings
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from _room import LASER, room_segments, scan
from fusion_slam import FusionSlam, LaserSpec, SlamConfig
from fusion_slam.io import read_carmen

SETTINGS = settings(
    max_examples=250, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)

odd_floats = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from([0.0, -0.0, 1e-300, -1e-300, 1e300, -1e300, 1e9, 0.5, 3.0, 7.9, 8.0]),
)


def _stepped() -> FusionSlam:
    slam = FusionSlam(SlamConfig(particles=2, threads=1, method="fusion"), LASER)
    for i in range(3):
        x = 2.0 + 0.2 * i
        slam.step(scan(room_segments(), (x, 2.0, 0.0)), (x, 2.0, 0.0), stamp=float(i))
    return slam


SLAM = _stepped()
GOOD = scan(room_segments(), (2.5, 2.0, 0.0))


@SETTINGS
@given(
    ranges=st.one_of(
        st.lists(odd_floats, min_size=LASER.count, max_size=LASER.count),
        st.lists(odd_floats, max_size=400),
    ),
    odom=st.tuples(odd_floats, odd_floats, odd_floats),
    stamp=st.one_of(odd_floats, st.none()),
)
def test_a_step_either_works_or_is_refused_without_a_trace(ranges, odom, stamp):
    slam = SLAM.__copy__()
    before = slam._core.save_state()
    try:
        pose = slam.step(np.array(ranges, dtype=np.float64), odom, stamp)
    except (TypeError, ValueError):
        assert slam._core.save_state() == before
    else:
        assert all(math.isfinite(v) for v in pose)
        assert slam.steps == SLAM.steps + 1


@SETTINGS
@given(
    field=st.sampled_from(
        [
            "particles",
            "resolution",
            "kernel_size",
            "sample_range_xy",
            "sample_step_xy",
            "max_range",
            "linear_update",
            "threads",
            "occ_threshold",
            "scan_latency",
            "seed",
            "max_odometry_jump",
            "iterations",
            "method",
            "resampler",
        ]
    ),
    value=st.one_of(
        odd_floats, st.integers(-(2**70), 2**70), st.text(max_size=8), st.booleans(), st.none()
    ),
)
def test_a_config_is_refused_where_it_is_built_or_makes_a_filter(field, value):
    try:
        config = SlamConfig(**{field: value})
    except (TypeError, ValueError):
        return
    if config.particles > 50 or config.threads > 4:
        return  # valid, but too large to build in a test
    try:
        FusionSlam(config, LASER)
    except ValueError as exc:
        # Only what depends on the laser may still be refused here.
        assert "laser" in str(exc) or "max_range" in str(exc), exc


@SETTINGS
@given(
    angle_min=odd_floats,
    angle_increment=odd_floats,
    count=st.integers(-5, 2_000_000),
    range_min=odd_floats,
    range_max=odd_floats,
    offset=st.tuples(odd_floats, odd_floats, odd_floats),
)
def test_a_laser_spec_is_sane_or_refused(
    angle_min, angle_increment, count, range_min, range_max, offset
):
    try:
        spec = LaserSpec(angle_min, angle_increment, count, range_min, range_max, offset)
    except (TypeError, ValueError):
        return
    assert 0 <= spec.range_min < spec.range_max < math.inf
    assert abs(spec.angle_increment) >= 1e-6 and abs(spec.angle_min) <= 2 * math.pi


_TOKENS = [
    "FLASER",
    "ROBOTLASER1",
    "ODOM",
    "TRUEPOS",
    "PARAM",
    "#",
    "180",
    "3",
    "0",
    "-1",
    "1e300",
    "nan",
    "inf",
    "0.5",
    "robot_frontlaser_offset",
    "host",
    "x",
    "\x00",
    "\u00ff",
]


@SETTINGS
@given(
    lines=st.lists(
        st.one_of(
            st.lists(st.sampled_from(_TOKENS), max_size=12).map(" ".join),
            st.text(max_size=40),
        ),
        max_size=30,
    ),
    on_error=st.sampled_from(["raise", "skip"]),
)
def test_a_carmen_log_reads_or_is_refused(tmp_path_factory, lines, on_error):
    path = tmp_path_factory.mktemp("clf") / "fuzz.clf"
    path.write_text("\n".join(lines), encoding="utf-8", errors="surrogatepass")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            log = read_carmen(path, on_error=on_error)
        except ValueError:
            return
    for s in log.scans:
        assert len(s.ranges) == s.laser.count


STATE = SLAM._core.save_state()


@SETTINGS
@given(data=st.data())
def test_a_damaged_state_file_is_a_value_error(tmp_path_factory, data):
    kind = data.draw(st.sampled_from(["flip", "cut", "random", "splice"]))
    b = bytearray(STATE)
    if kind == "flip":
        for _ in range(data.draw(st.integers(1, 4))):
            i = data.draw(st.integers(0, len(b) - 1))
            b[i] ^= data.draw(st.integers(1, 255))
    elif kind == "cut":
        b = b[: data.draw(st.integers(0, len(b) - 1))]
    elif kind == "random":
        b = bytearray(data.draw(st.binary(max_size=2000)))
    else:
        b = b[:20] + bytearray(data.draw(st.binary(min_size=1, max_size=200))) + b[20:]
    assume(bytes(b) != STATE)  # two flips of one byte can undo each other
    path = tmp_path_factory.mktemp("state") / "fuzz.fslam"
    path.write_bytes(bytes(b))
    with pytest.raises(ValueError):
        FusionSlam.load(path)


def test_the_unchanged_state_file_loads(tmp_path: Path):
    (tmp_path / "s.fslam").write_bytes(STATE)
    assert FusionSlam.load(tmp_path / "s.fslam").steps == SLAM.steps


@settings(max_examples=60, deadline=None)
@given(
    data=st.binary(max_size=3000),
    as_directory=st.booleans(),
)
def test_a_bag_of_random_bytes_is_a_value_error(tmp_path_factory, data, as_directory):
    pytest.importorskip("rosbags")
    from fusion_slam.io import read_bag

    root = tmp_path_factory.mktemp("bag")
    if as_directory:
        path = root / "bag2"
        path.mkdir()
        (path / "metadata.yaml").write_bytes(data)
    else:
        path = root / "random.bag"
        path.write_bytes(data)
    with pytest.raises(ValueError) as info:
        read_bag(path)
    assert str(path) in str(info.value)
