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
        # Odometry jumps beyond max_odometry_jump (5 m), with both poses in the message.
        (GOOD, (1e4, 1.0, 0.0), 5.0, ValueError, r"jumped 9998.60 m .* max_odometry_jump"),
        (GOOD, (1.4, 1e9, 0.0), 5.0, ValueError, r"to \(1.40, 1.000e9\) m"),
        (GOOD, (1e300, 1.0, 0.0), 5.0, ValueError, "max_odometry_jump"),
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


@pytest.mark.parametrize(
    ("odom", "words"),
    [((1e4, 1.0, 0.0), "limit of 4194304"), ((1.4, 1e9, 0.0), "odometry for a jump")],
)
def test_without_a_jump_limit_the_map_bounds_refuse_a_jump(odom, words):
    # With max_odometry_jump off, the map's own bounds still refuse what memory cannot hold.
    s = FusionSlam(SlamConfig(particles=3, max_odometry_jump=0.0), LASER)
    segs = room_segments()
    s.step(scan(segs, (1.4, 1.0, 0.0)), (1.4, 1.0, 0.0), 0.0)
    snap = _snapshot(s)
    with pytest.raises(ValueError, match=words):
        s.step(scan(segs, (1.4, 1.0, 0.0)), odom, 1.0)
    _unchanged(s, snap)


def test_absurd_range_reading_is_refused_not_allocated():
    # A laser whose range_max is float32's largest (some drivers report it) and one reading
    # of 100 km: the map would need ~10^10 tiles. The step is refused, the filter kept.
    laser = LaserSpec(-1.0, 0.01, 201, 0.1, 3.4e38)
    s = FusionSlam(SlamConfig(particles=3), laser)
    r = np.full(201, 5.0)
    for i in range(3):
        s.step(r, (0.2 * i, 0.0, 0.0), float(i))
    snap = _snapshot(s)
    far = r.copy()
    far[100] = 1e5
    with pytest.raises(ValueError, match=r"longest range reading is 100000\.00 m"):
        s.step(far, (0.6, 0.0, 0.0), 3.0)
    _unchanged(s, snap)
    s.step(r, (0.6, 0.0, 0.0), 3.0)
    assert s.steps == 4


def test_a_far_but_steady_odometry_frame_is_fine():
    # UTM-like coordinates (metres from a far origin) are not a jump.
    s = FusionSlam(SlamConfig(particles=3), LASER)
    segs = room_segments()
    for i in range(3):
        pose = (1.0 + 0.2 * i, 1.0, 0.0)
        odom = (5e5 + pose[0], 4e6 + pose[1], 0.0)
        s.step(scan(segs, pose), odom, stamp=float(i))
    assert s.steps == 3
    assert np.isfinite(s.trajectory()).all()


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
        ({"resolution": 1e-6}, ValueError, r"resolution must be at least 0\.001 m .* got 1e-06"),
        ({"resolution": 9.9e-5}, ValueError, "resolution must be at least"),
        ({"method": "ekf"}, ValueError, "method"),
        ({"resampler": "best"}, ValueError, "resampler"),
        ({"occ_threshold": 1.5}, ValueError, "occ_threshold"),
        ({"resample_threshold": 2.0}, ValueError, "resample_threshold"),
        ({"linear_update": math.nan}, ValueError, "linear_update"),
        ({"fused_weight": 1}, TypeError, "fused_weight"),
        ({"kernel_size": 100}, ValueError, "kernel_size"),
        ({"particles": 2**40}, ValueError, "particles must be <= 100000"),
        ({"threads": 100_000}, ValueError, "threads must be <= 1024"),
        ({"iterations": 41}, ValueError, "iterations must be <= 40"),
        ({"iterations": 2**40}, ValueError, "iterations must be <= 40"),
        ({"seed": 2**64}, ValueError, "seed must be <= 18446744073709551615"),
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
    with pytest.raises(ValueError, match="seed must be <= 18446744073709551615"):
        _core.Filter({"seed": 2**64}, geometry, None)
    with pytest.raises(ValueError, match="threads must be <= 1024"):
        _core.Filter({"threads": 2**40}, geometry, None)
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


def test_a_full_turn_is_allowed_give_or_take_half_a_beam():
    # The TurtleBot3 Gazebo laser: 360 beams from 0 to 6.28319 rad, both ends included.
    tb3 = LaserSpec(0.0, 6.28319 / 359, 360, 0.12, 3.5)
    assert tb3.angle_max == pytest.approx(6.28319)
    inc = 2 * math.pi / 360
    LaserSpec(0.0, inc, 361, 0.1, 5.0)  # both ends at exactly 2π apart
    with pytest.raises(ValueError, match="360 degrees"):
        LaserSpec(0.0, inc, 362, 0.1, 5.0)  # one beam past a full turn


def test_trajectory_particle_index_is_checked(slam):
    with pytest.raises(ValueError, match="out of range"):
        slam.trajectory(-1)
    with pytest.raises(ValueError, match="out of range"):
        slam.trajectory(2**70)  # not an OverflowError from the conversion
    with pytest.raises(ValueError, match="out of range"):
        slam.trajectory(4)
    with pytest.raises(TypeError, match="int index"):
        slam.trajectory(1.5)
    assert slam.trajectory(np.int64(3)).shape == slam.trajectory().shape


def _steps_twice(config: SlamConfig) -> FusionSlam:
    slam = FusionSlam(config, LaserSpec(-0.5, 0.5, 3, 0.0, 10.0))
    slam.step(np.full(3, 2.0), (0.0, 0.0, 0.0), 0.0)
    return slam


@pytest.mark.parametrize(
    "config",
    [
        SlamConfig(method="rbpf", particles=1, motion_min_std_xy=3e8),
        SlamConfig(method="rbpf", particles=1, motion_min_std_xy=1e5),
        SlamConfig(method="rbpf", particles=1, motion_min_std_xy=1e9),
        SlamConfig(method="gmapping", particles=2, alpha3=1e308, alpha4=1e308),
    ],
    ids=["noise-3e8", "noise-1e5", "noise-1e9", "alpha-1e308"],
)
def test_a_proposal_the_map_cannot_take_is_refused_and_changes_nothing(config):
    # Settings that pass validation but move a particle kilometres (or to infinity) used to
    # panic, abort on a multi-GB allocation, or leave poses the map could not hold.
    slam = _steps_twice(config)
    steps, processed = slam.steps, slam.processed_scans
    trajectory, grid = slam.trajectory(), slam.map().data.copy()
    with pytest.raises(ValueError, match="proposal|beyond the map"):
        slam.step(np.full(3, 2.0), (1.0, 0.0, 0.0), 1.0)
    assert (slam.steps, slam.processed_scans) == (steps, processed)
    np.testing.assert_array_equal(slam.trajectory(), trajectory)
    np.testing.assert_array_equal(slam.map().data, grid)


def test_weights_that_overflow_are_refused():
    slam = _steps_twice(SlamConfig(particles=2, unmatched_distance=1e200, linear_update=0.1))
    with pytest.raises(ValueError, match="weight increment"):
        slam.step(np.full(3, 2.0), (0.5, 0.0, 0.0), 1.0)
    assert slam.steps == 1


def test_stamps_far_from_any_clock_are_refused():
    # A first stamp of -1e308 s, then +1e308 s, used to be taken until their difference
    # overflowed; now stamps beyond 1e11 s, and steps more than 1e6 s apart, are refused.
    slam = FusionSlam(SlamConfig(particles=1), LaserSpec(-0.5, 0.5, 3, 0.0, 10.0))
    with pytest.raises(ValueError, match="stamps are seconds"):
        slam.step(np.full(3, 2.0), (0.0, 0.0, 0.0), -1e308)
    slam.step(np.full(3, 2.0), (0.0, 0.0, 0.0), 0.0)
    with pytest.raises(ValueError, match="a clock that jumped"):
        slam.step(np.full(3, 2.0), (0.0, 0.0, 0.0), 1e308)
    assert slam.steps == 1


def test_a_tiny_sample_step_is_refused_not_wrapped():
    # 1e-300 m steps: the pose count used to wrap an integer to 3 and pass the check.
    with pytest.raises(ValueError, match="fused proposal grid"):
        FusionSlam(SlamConfig(sample_step_xy=1e-300), LaserSpec(-0.5, 0.5, 3, 0.0, 10.0))


def test_beam_count_and_scan_latency_have_upper_bounds():
    from fusion_slam import _core

    most = _core.LIMITS["beams"]
    LaserSpec(0.0, 1e-6, most, 0.0, 10.0)
    with pytest.raises(ValueError, match="count must be in"):
        LaserSpec(0.0, 1e-30, 2**62, 0.0, 10.0)
    with pytest.raises(ValueError, match="scan_latency must be <= 60"):
        SlamConfig(scan_latency=1e300)


def test_ints_beyond_the_float_range_are_value_errors():
    laser = LaserSpec(-0.5, 0.5, 3, 0.0, 10.0)
    with pytest.raises(ValueError, match="resolution must be finite"):
        SlamConfig(resolution=10**400)
    with pytest.raises(ValueError, match="finite"):
        LaserSpec(-0.5, 0.5, 3, 0.0, 10**400)
    with pytest.raises(ValueError, match="finite"):
        LaserSpec(-0.5, 0.5, 3, 0.0, 10.0, offset=(10**400, 0, 0))
    with pytest.raises(ValueError, match="finite"):
        FusionSlam(SlamConfig(particles=1), laser, initial_pose=(10**400, 0, 0))
    slam = FusionSlam(SlamConfig(particles=1), laser)
    with pytest.raises(ValueError, match="finite"):
        slam.step(np.full(3, 2.0), (10**400, 0, 0), 0.0)
    with pytest.raises(ValueError, match="finite"):
        slam.step(np.full(3, 2.0), (0, 0, 0), 10**400)
    assert slam.steps == 0


@pytest.mark.parametrize(
    ("params", "message"),
    [
        ({"srr": 1e200}, "too large to square"),
        ({"srr": 10**400}, "srr must be finite"),
        ({"particles": math.inf}, "finite"),
        ({"particles": math.nan}, "finite"),
        ({"particles": 10**30}, "particles must be <="),
        ({"particles": 2.5}, "whole number"),
    ],
)
def test_from_gmapping_refuses_numbers_out_of_range(params, message):
    with pytest.raises(ValueError, match=message):
        SlamConfig.from_gmapping(params)


def test_slam_config_accepts_numpy_numbers():
    c = SlamConfig(particles=np.int64(5), resolution=np.float32(0.05), clear_no_return=np.True_)
    assert (c.particles, c.clear_no_return) == (5, True)
    assert type(c.particles) is int and type(c.resolution) is float
    assert type(c.clear_no_return) is bool
    assert c.resolution == pytest.approx(0.05)


def test_a_far_initial_pose_is_not_blamed_on_the_odometry():
    slam = FusionSlam(SlamConfig(particles=1), LASER, initial_pose=(1e9, 0.0, 0.0))
    with pytest.raises(ValueError, match="check the initial pose, the laser offset"):
        slam.step(np.full(360, 2.0), (0.0, 0.0, 0.0), 0.0)
