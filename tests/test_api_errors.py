"""Bad input raises a clear exception and leaves the filter unchanged."""

from __future__ import annotations

import math

import numpy as np
import pytest

from _room import LASER, room_segments, scan
from fusion_slam import FusionSlam, LaserSpec, SlamConfig


@pytest.fixture()
def slam():
    s = FusionSlam(SlamConfig(particles=4, linear_update=0.1), LASER)
    segs = room_segments()
    for i in range(3):
        pose = (1.0 + 0.2 * i, 1.0, 0.0)
        s.step(scan(segs, pose), pose, stamp=float(i))
    return s


def _snapshot(s):
    return s.trajectory().copy(), s.map().data.copy(), s.steps, s.processed_scans


def _unchanged(s, snap):
    t, m, n, p = _snapshot(s)
    np.testing.assert_array_equal(t, snap[0])
    np.testing.assert_array_equal(m, snap[1])
    assert (n, p) == snap[2:]


GOOD = np.full(360, 2.0)


@pytest.mark.parametrize(
    "ranges,odom,stamp,exc,words",
    [
        (np.full(359, 2.0), (1.4, 1.0, 0.0), 5.0, ValueError, "360"),
        (np.full((360, 1), 2.0), (1.4, 1.0, 0.0), 5.0, ValueError, "1-D"),
        (np.array(["a"] * 360), (1.4, 1.0, 0.0), 5.0, TypeError, "numeric"),
        (np.zeros(360, dtype=bool), (1.4, 1.0, 0.0), 5.0, TypeError, "numeric"),
        (GOOD, (1.4, math.nan, 0.0), 5.0, ValueError, "finite"),
        (GOOD, (1.4, 1.0, math.inf), 5.0, ValueError, "finite"),
        (GOOD, (1.4, 1.0), 5.0, ValueError, "3 values"),
        (GOOD, "odom", 5.0, TypeError, "sequence"),
        (GOOD, (1.4, 1.0, 0.0), 1.0, ValueError, "decrease"),
        (GOOD, (1.4, 1.0, 0.0), math.nan, ValueError, "finite"),
        (GOOD, (1.4, 1.0, 0.0), "now", TypeError, "stamp"),
    ],
)
def test_bad_step_input(slam, ranges, odom, stamp, exc, words):
    snap = _snapshot(slam)
    with pytest.raises(exc, match=words):
        slam.step(ranges, odom, stamp)
    _unchanged(slam, snap)
    # and the filter still works afterwards
    slam.step(GOOD, (1.45, 1.0, 0.0), 6.0)
    assert slam.steps == snap[2] + 1


def test_no_return_values_are_not_errors(slam):
    r = np.full(360, 3.0, dtype=np.float32)
    r[:50] = np.nan
    r[50:100] = np.inf
    r[100:150] = -np.inf
    r[150:200] = 0.0  # <= range_min
    r[200:250] = LASER.range_max  # >= range_max
    slam.step(r, (1.5, 1.0, 0.0), 10.0)
    slam.step(np.full(360, np.nan), (1.9, 1.0, 0.0), 11.0)
    slam.step(np.arange(360), (2.3, 1.0, 0.0), 12.0)  # ints are numbers too
    assert slam.steps == 6


@pytest.mark.parametrize(
    "kwargs,exc,words",
    [
        ({"particles": 0}, ValueError, "particles"),
        ({"particles": -3}, ValueError, "particles"),
        ({"particles": 2.5}, TypeError, "particles"),
        ({"resolution": 0.0}, ValueError, "resolution"),
        ({"resolution": -0.05}, ValueError, "resolution"),
        ({"method": "ekf"}, ValueError, "method"),
        ({"resampler": "best"}, ValueError, "resampler"),
        ({"occ_threshold": 1.5}, ValueError, "occ_threshold"),
        ({"resample_threshold": 2.0}, ValueError, "resample_threshold"),
        ({"linear_update": math.nan}, ValueError, "linear_update"),
        ({"fused_weight": 1}, TypeError, "fused_weight"),
        ({"kernel_size": 100}, ValueError, "kernel_size"),
    ],
)
def test_invalid_config(kwargs, exc, words):
    with pytest.raises(exc, match=words):
        SlamConfig(**kwargs)


def test_core_rejects_invalid_config_even_without_python_checks():
    from fusion_slam import _core

    geometry = (-1.0, 0.01, 200, 0.1, 10.0, 0.0, 0.0, 0.0)
    with pytest.raises(ValueError, match="particles"):
        _core.Filter({"particles": 0}, geometry, None)
    with pytest.raises(ValueError, match="resolution"):
        _core.Filter({"resolution": -1.0}, geometry, None)
    with pytest.raises(ValueError, match="method"):
        _core.Filter({"method": "nope"}, geometry, None)
    with pytest.raises(ValueError, match="unknown configuration key"):
        _core.Filter({"speed": 3}, geometry, None)
    with pytest.raises(TypeError, match="a number"):
        _core.Filter({"resolution": "fine"}, geometry, None)
    with pytest.raises(ValueError, match="laser"):
        _core.Filter({}, (-1.0, 0.0, 200, 0.1, 10.0, 0.0, 0.0, 0.0), None)
    f = _core.Filter({}, geometry, None)
    with pytest.raises(ValueError, match="200 beams"):
        f.step(np.zeros(10), (0.0, 0.0, 0.0), 0.0)
    with pytest.raises(ValueError, match="finite"):
        f.step(np.zeros(200), (0.0, math.nan, 0.0), 0.0)


@pytest.mark.parametrize(
    "kwargs,exc,words",
    [
        (
            dict(angle_min=0.0, angle_increment=0.0, count=10, range_min=0.1, range_max=5.0),
            ValueError,
            "non-zero",
        ),
        (
            dict(angle_min=0.0, angle_increment=0.01, count=0, range_min=0.1, range_max=5.0),
            ValueError,
            "count",
        ),
        (
            dict(angle_min=0.0, angle_increment=0.01, count=10, range_min=5.0, range_max=1.0),
            ValueError,
            "range_max",
        ),
        (
            dict(angle_min=0.0, angle_increment=0.1, count=100, range_min=0.1, range_max=5.0),
            ValueError,
            "360",
        ),
        (
            dict(angle_min=math.nan, angle_increment=0.01, count=10, range_min=0.1, range_max=5.0),
            ValueError,
            "finite",
        ),
        (
            dict(angle_min=0.0, angle_increment=0.01, count=10.5, range_min=0.1, range_max=5.0),
            TypeError,
            "count",
        ),
    ],
)
def test_invalid_laser(kwargs, exc, words):
    with pytest.raises(exc, match=words):
        LaserSpec(**kwargs)


def test_constructor_type_errors():
    with pytest.raises(TypeError, match="LaserSpec"):
        FusionSlam(SlamConfig(), None)
    with pytest.raises(TypeError, match="SlamConfig"):
        FusionSlam({"particles": 3}, LASER)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="initial_pose"):
        FusionSlam(SlamConfig(), LASER, initial_pose=(0.0, 0.0))
