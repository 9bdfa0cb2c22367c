"""Scan latency: the filter's delayed odometry, and estimating the latency from a log."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from _room import LASER, drive, room_segments, scan
from fusion_slam import FusionSlam, SlamConfig
from fusion_slam.geometry import interpolate_poses, relative
from fusion_slam.pipeline import latency as latency_module
from fusion_slam.pipeline.latency import estimate_scan_latency
from fusion_slam.pipeline.sources import open_source

STEP_S = 0.2


def test_filter_uses_the_odometry_at_the_acquisition_time():
    # Only the first scan is processed (a huge gate), so every later step's forward pose is
    # the first pose moved by the odometry increment; with a latency, by the increment between
    # the readings interpolated at stamp − latency (computed here by hand with np.interp).
    truth, odom = drive()
    rng = np.random.default_rng(1)
    segs = room_segments()
    latency = 0.13
    config = SlamConfig(
        method="gmapping",
        particles=2,
        linear_update=1e6,
        angular_update=1e6,
        scan_latency=latency,
    )
    slam = FusionSlam(config, LASER, initial_pose=tuple(truth[0]))
    n = 30
    stamps = STEP_S * np.arange(n)
    for i in range(n):
        slam.step(scan(segs, tuple(truth[i]), rng=rng), tuple(odom[i]), stamp=stamps[i])
    assert slam.processed_scans == 1
    fwd = slam.trajectory(between="forward")
    q = np.maximum(stamps - latency, stamps[0])
    theta = np.unwrap(odom[:n, 2])
    delayed = np.column_stack(
        [np.interp(q, stamps, odom[:n, k]) for k in (0, 1)] + [np.interp(q, stamps, theta)]
    )
    start = np.asarray(truth[0])
    inc = relative(np.broadcast_to(delayed[0], delayed.shape), delayed)
    c, s = math.cos(start[2]), math.sin(start[2])
    expected = np.column_stack(
        [
            start[0] + c * inc[:, 0] - s * inc[:, 1],
            start[1] + s * inc[:, 0] + c * inc[:, 1],
            start[2] + inc[:, 2],
        ]
    )
    np.testing.assert_allclose(fwd[:, 1:3], expected[:, :2], atol=1e-9)
    d_theta = np.angle(np.exp(1j * (fwd[:, 3] - expected[:, 2])))
    np.testing.assert_allclose(d_theta, 0.0, atol=1e-9)
    # The delayed odometry differs from the readings, so the check above is not vacuous.
    assert np.abs(delayed[5:, :2] - odom[5:n, :2]).max() > 0.01


def test_negative_latency_is_refused():
    with pytest.raises(ValueError, match="scan_latency"):
        SlamConfig(scan_latency=-0.1)


SIM_SECONDS = 90.0


@pytest.fixture(scope="module")
def sim_scans():
    source = open_source("sim:turtlebot3_house", sim_seed=2, duration=SIM_SECONDS)
    return source.scans, source.laser


def _with_latency(scans, latency: float):
    """The same scans, with odometry read ``latency`` s after each scan was taken."""
    stamps = np.array([s.stamp for s in scans])
    odom = np.array([s.odom for s in scans])
    later = interpolate_poses(stamps, odom, stamps + latency)
    return [
        dataclasses.replace(s, odom=tuple(float(v) for v in o))
        for s, o in zip(scans, later, strict=True)
    ]


def test_estimate_finds_an_injected_latency(sim_scans):
    scans, laser = sim_scans
    estimate = estimate_scan_latency(_with_latency(scans, 0.12), laser)
    assert estimate.reason == ""
    assert estimate.pairs >= 20
    assert estimate.seconds == pytest.approx(0.12, abs=0.03)
    # The disagreement curve has its minimum there and is clearly higher at 0 s.
    assert estimate.disagreement[0] > 1.2 * estimate.disagreement.min()
    assert "scan latency" in str(estimate)


def test_estimate_is_zero_without_latency(sim_scans):
    scans, laser = sim_scans
    estimate = estimate_scan_latency(scans, laser)
    assert estimate.seconds < 0.02


def test_estimate_finds_a_tenth_of_a_second(sim_scans):
    # Issue 17: a laser late by 0.1 s gives 0.1 ± 0.02 s (0 s without latency: above).
    scans, laser = sim_scans
    estimate = estimate_scan_latency(_with_latency(scans, 0.1), laser)
    assert estimate.seconds == pytest.approx(0.1, abs=0.02)


def test_estimate_needs_enough_scans(sim_scans):
    scans, laser = sim_scans
    estimate = estimate_scan_latency(scans[:5], laser)
    assert estimate.seconds == 0.0 and estimate.reason == "too few processed scans"


@pytest.mark.parametrize(
    "kwargs,match",
    [
        ({"max_latency": 0.0}, "max_latency"),
        ({"max_latency": float("nan")}, "max_latency"),
        ({"resolution": 0.0}, "resolution"),
        ({"resolution": 1.0}, "resolution"),
        ({"passes": 0}, "passes"),
    ],
)
def test_estimate_refuses_bad_settings(sim_scans, kwargs, match):
    scans, laser = sim_scans
    with pytest.raises(ValueError, match=match):
        estimate_scan_latency(scans, laser, **kwargs)


def test_stamps_that_stop_advancing_do_not_hold_the_robot_still():
    # A log whose clock stalls: with a latency, the odometry used to stay at the first
    # reading of the stall, so the filter reported a robot that never moved.
    segs = room_segments()
    slam = FusionSlam(SlamConfig(particles=2, scan_latency=0.1), LASER)
    slam.step(scan(segs, (1.0, 1.0, 0.0)), (1.0, 1.0, 0.0), 0.0)
    for i in range(1, 30):
        pose = (1.0 + 0.05 * i, 1.0, 0.0)
        slam.step(scan(segs, pose), pose, 1.0)
    assert slam.processed_scans >= 2
    assert slam.pose.x > 2.0


# The checks that keep a latency the log does not clearly show from being used (issue 17:
# a wrong latency doubled a held-out log's error). Per-pair disagreements built by hand:
# one row per lag (0, 0.1, 0.2 s), one column per scan pair.
LAGS = np.array([0.0, 0.1, 0.2])


def test_a_clear_latency_passes_the_checks():
    ripple = 0.01 * np.sin(np.arange(40.0))
    pair_cost = np.array([1.0 + ripple, 0.5 + ripple, 0.8 + ripple])
    cost = np.sqrt(pair_cost.mean(axis=1))
    assert latency_module._doubt(LAGS, pair_cost, cost, 1) == ""


def test_a_dip_within_the_noise_is_not_used():
    # Lag 0.1 s is better on average (0.8 against 1.0: an RMS 11 % lower) but by 0.2 with a
    # per-pair spread of 0.8: 1.6 standard errors over 40 pairs.
    at_lag = np.where(np.arange(40) % 2 == 0, 0.0, 1.6)
    pair_cost = np.array([np.ones(40), at_lag, np.full(40, 2.0)])
    cost = np.sqrt(pair_cost.mean(axis=1))
    assert cost[1] < 0.9 * cost[0]
    reason = latency_module._doubt(LAGS, pair_cost, cost, 1)
    assert reason.startswith("no significant latency") and "1.6 standard errors" in reason


def test_a_latency_only_part_of_the_log_shows_is_not_used():
    # The first half is best at 0.1 s, the second at 0.2 s.
    ripple = 0.01 * np.sin(np.arange(40.0))
    first = np.array([1.0, 0.2, 0.6])[:, None] + ripple[:20]
    second = np.array([1.0, 0.6, 0.2])[:, None] + ripple[20:]
    pair_cost = np.concatenate([first, second], axis=1)
    cost = np.sqrt(pair_cost.mean(axis=1))
    reason = latency_module._doubt(LAGS, pair_cost, cost, int(np.argmin(cost)))
    assert reason == "the log's halves disagree (0.100 s and 0.200 s)"


def test_no_gain_is_no_latency():
    pair_cost = np.array([np.ones(40), np.full(40, 0.95), np.full(40, 2.0)])
    cost = np.sqrt(pair_cost.mean(axis=1))
    assert latency_module._doubt(LAGS, pair_cost, cost, 1) == "no clear latency"
