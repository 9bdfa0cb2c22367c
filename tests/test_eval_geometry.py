"""SE(2) helpers: composition, inverse, relative pose, wrapping, interpolation."""

from __future__ import annotations

import math

import numpy as np
import pytest

from fusion_slam.geometry import (
    compose,
    interpolate_poses,
    inverse,
    relative,
    wrap_angle,
    yaw_from_quaternion,
)


def test_wrap_angle() -> None:
    assert wrap_angle(3 * math.pi / 2) == pytest.approx(-math.pi / 2)
    # (-pi, pi], like the Rust core's wrap_angle
    assert wrap_angle(math.pi) == math.pi and wrap_angle(-math.pi) == math.pi
    assert wrap_angle(-math.pi + 1e-9) == pytest.approx(-math.pi + 1e-9)
    just_over = np.nextafter(math.pi, 4.0)  # rounds to a full turn inside the modulo
    assert -math.pi < wrap_angle(just_over) <= math.pi
    assert -math.pi < wrap_angle(np.array([just_over]))[0] <= math.pi
    assert isinstance(wrap_angle(0.5), float)
    np.testing.assert_allclose(
        wrap_angle(np.array([0.0, 2 * math.pi, -7.0])), [0, 0, -7 + 2 * math.pi]
    )


def test_compose_inverse_relative() -> None:
    a = np.array([1.0, 2.0, math.pi / 2])
    b = np.array([1.0, 0.0, math.pi / 2])
    assert compose(a, b).tolist() == pytest.approx([1.0, 3.0, math.pi])
    np.testing.assert_allclose(compose(a, inverse(a)), [0, 0, 0], atol=1e-12)
    rng = np.random.default_rng(1)
    p, q = rng.normal(size=(5, 3)), rng.normal(size=(5, 3))
    np.testing.assert_allclose(compose(p, relative(p, q))[:, :2], q[:, :2], atol=1e-12)
    np.testing.assert_allclose(
        wrap_angle(compose(p, relative(p, q))[:, 2] - q[:, 2]), 0, atol=1e-12
    )


def test_yaw_from_quaternion() -> None:
    assert yaw_from_quaternion(0, 0, math.sin(0.4), math.cos(0.4)) == pytest.approx(0.8)


def test_interpolate_across_the_wrap() -> None:
    stamps = np.array([0.0, 1.0])
    poses = np.array([[0.0, 0.0, math.pi - 0.1], [2.0, 0.0, -math.pi + 0.1]])
    mid = interpolate_poses(stamps, poses, np.array([0.5, -1.0, 3.0]))
    assert mid[0, 0] == pytest.approx(1.0)
    assert abs(wrap_angle(mid[0, 2] - math.pi)) < 1e-12
    assert mid[1].tolist() == pytest.approx(poses[0].tolist())  # clamped, no extrapolation
    assert mid[2].tolist() == pytest.approx(poses[1].tolist())
    with pytest.raises(ValueError, match="non-decreasing"):
        interpolate_poses(stamps[::-1], poses, np.array([0.5]))
