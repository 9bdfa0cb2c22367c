"""ATE and RPE against hand-computed values."""

from __future__ import annotations

import math

import numpy as np
import pytest

from fusion_slam.eval.trajectory import (
    absolute_trajectory_error,
    align_se2,
    associate,
    relative_pose_error,
)
from fusion_slam.geometry import compose, wrap_angle


def square_path(n: int = 40) -> np.ndarray:
    t = np.linspace(0, 2 * math.pi, n, endpoint=False)
    return np.column_stack([3 * np.cos(t), 2 * np.sin(t), wrap_angle(t + math.pi / 2)])


def test_ate_constant_offset() -> None:
    ref = square_path()
    est = ref + np.array([0.3, -0.4, 0.0])
    result = absolute_trajectory_error(est, ref)
    assert result.rmse == pytest.approx(0.5)
    assert result.translational.max == pytest.approx(0.5)
    assert result.rotational.max == pytest.approx(0.0, abs=1e-12)
    aligned = absolute_trajectory_error(est, ref, align=True)
    assert aligned.rmse == pytest.approx(0.0, abs=1e-9)
    assert aligned.alignment == pytest.approx((-0.3, 0.4, 0.0), abs=1e-9)


def test_ate_rotation_about_origin_and_alignment() -> None:
    ref = square_path()
    transform = np.array([1.0, -2.0, 0.7])
    est = compose(transform, ref)
    raw = absolute_trajectory_error(est, ref)
    assert raw.rotational.mean == pytest.approx(0.7)
    aligned = absolute_trajectory_error(est, ref, align=True)
    assert aligned.rmse == pytest.approx(0.0, abs=1e-9)
    assert aligned.rotational.max == pytest.approx(0.0, abs=1e-9)
    back = compose(np.array(align_se2(est, ref)), est)
    np.testing.assert_allclose(back, ref, atol=1e-9)


def test_ate_with_stamps_association() -> None:
    ref = square_path(10)
    ref_stamps = np.arange(10) * 1.0
    est_stamps = np.array([0.004, 2.0, 2.003, 5.0, 7.5, 9.0])  # 2.003 loses to 2.0; 7.5 too far
    est = ref[[0, 2, 2, 5, 7, 9]] + np.array([0.1, 0.0, 0.0])
    result = absolute_trajectory_error(
        est, ref, estimate_stamps=est_stamps, reference_stamps=ref_stamps, max_time_difference=0.01
    )
    assert result.pairs.tolist() == [[0, 0], [1, 2], [3, 5], [5, 9]]
    assert result.rmse == pytest.approx(0.1)


def test_associate_empty_and_errors() -> None:
    assert associate(np.array([]), np.array([1.0])).shape == (0, 2)
    with pytest.raises(ValueError, match="no estimate stamp"):
        absolute_trajectory_error(
            np.zeros((1, 3)), np.zeros((1, 3)), estimate_stamps=[0.0], reference_stamps=[5.0]
        )
    with pytest.raises(ValueError, match="same length"):
        absolute_trajectory_error(np.zeros((2, 3)), np.zeros((3, 3)))


def test_rpe_frames_scale_error() -> None:
    # Straight line, 1 m steps; the estimate steps 1.1 m: each 1-frame segment is 0.1 m off,
    # 2-frame segments 0.2 m; a constant global offset changes nothing.
    ref = np.column_stack([np.arange(6.0), np.zeros(6), np.zeros(6)])
    est = np.column_stack([np.arange(6.0) * 1.1 + 5, np.full(6, -3.0), np.zeros(6)])
    one = relative_pose_error(est, ref, delta=1)
    assert one.translational.count == 5
    assert one.translational.mean == pytest.approx(0.1)
    two = relative_pose_error(est, ref, delta=2)
    assert two.translational.max == pytest.approx(0.2)


def test_rpe_heading_drift_and_metres() -> None:
    # The estimate turns 0.01 rad more per step than the reference.
    n = 21
    ref = np.column_stack([np.arange(n) * 0.5, np.zeros(n), np.zeros(n)])
    est = ref.copy()
    est[:, 2] = 0.01 * np.arange(n)
    est[:, :2] = 0.0
    for k in range(1, n):  # integrate 0.5 m steps along the drifting heading
        est[k, :2] = est[k - 1, :2] + 0.5 * np.array(
            [math.cos(est[k - 1, 2]), math.sin(est[k - 1, 2])]
        )
    frames = relative_pose_error(est, ref, delta=4)
    metres = relative_pose_error(est, ref, delta=2.0, unit="metres")  # 2 m = 4 steps
    assert frames.rotational.mean == pytest.approx(0.04)
    assert metres.rotational.mean == pytest.approx(0.04)
    assert metres.translational.count == frames.translational.count == n - 4
    with pytest.raises(ValueError, match="too short"):
        relative_pose_error(est, ref, delta=50.0, unit="metres")
    with pytest.raises(ValueError, match="whole number"):
        relative_pose_error(est, ref, delta=1.5)


def test_rpe_metres_refuses_a_delta_within_the_path_tolerance() -> None:
    # Standing still for two poses: a delta under the 1e-6 m tolerance could end a segment at
    # its own start (zero motion) or before it, and score a jump in the estimate as error.
    ref = np.array([[0, 0, 0], [0, 0, 0], [0, 0, 0], [1, 0, 0], [2, 0, 0]], dtype=float)
    est = ref.copy()
    est[1] = [5, 0, 0]
    for delta in (5e-7, 1e-6):
        with pytest.raises(ValueError, match="more than 1e-06 m"):
            relative_pose_error(est, ref, delta=delta, unit="metres")
    # just over it, each segment ends at the first pose that moved: (0→3), (1→3), (2→3), (3→4)
    small = relative_pose_error(est, ref, delta=2e-6, unit="metres")
    assert small.pairs[:, 0].tolist() == [0, 1, 2, 3]
    assert small.translational.max == pytest.approx(5.0)  # the jump at pose 1, seen from it


def test_rpe_segments_do_not_move_with_file_rounding() -> None:
    # A steady 0.04 m per pose, so many segment ends lie at exactly 1 m. Rounding the poses
    # at 1e-9 m (a TUM file's 9 decimals) must pick the same ends, hence the same error.
    n = 400
    ref = np.column_stack([0.04 * np.arange(n), np.zeros(n), np.zeros(n)])
    rng = np.random.default_rng(0)
    est = ref + rng.normal(0.0, 0.01, ref.shape)
    exact = relative_pose_error(est, ref, delta=1.0, unit="metres")
    rounded = ref + rng.uniform(-5e-10, 5e-10, ref.shape)
    again = relative_pose_error(est, rounded, delta=1.0, unit="metres")
    assert again.translational.count == exact.translational.count == n - 25
    assert again.translational.mean == pytest.approx(exact.translational.mean, rel=1e-6)
