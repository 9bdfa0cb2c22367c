"""A synthetic room for tests: walls and boxes as segments, ranges by the test's own exact
ray-segment intersection (independent of the library), and a drive with noisy odometry."""

from __future__ import annotations

import math

import numpy as np

from fusion_slam import LaserSpec


def _polygon(points: list[tuple[float, float]]) -> list[tuple[float, float, float, float]]:
    return [(*points[i], *points[(i + 1) % len(points)]) for i in range(len(points))]


def room_segments() -> np.ndarray:
    """An 8 m x 5 m room (off the cell grid) with two boxes, a pillar and an alcove."""
    segs = []
    segs += _polygon(
        [
            (0.03, 0.02),
            (8.03, 0.02),
            (8.03, 2.0),
            (9.0, 2.0),
            (9.0, 3.0),
            (8.03, 3.0),
            (8.03, 5.02),
            (0.03, 5.02),
        ]
    )
    segs += _polygon([(2.0, 1.2), (2.7, 1.2), (2.7, 1.7), (2.0, 1.7)])
    segs += _polygon([(5.2, 3.3), (5.6, 3.3), (5.6, 4.1), (5.2, 4.1)])
    segs += _polygon([(4.1, 1.9), (4.3, 1.95), (4.25, 2.15), (4.05, 2.1)])
    return np.array(segs, dtype=np.float64)


def cast(segs: np.ndarray, ox: float, oy: float, angles: np.ndarray) -> np.ndarray:
    """Range to the first segment along each ray (inf when nothing is hit)."""
    dx, dy = np.cos(angles)[:, None], np.sin(angles)[:, None]
    ax, ay, bx, by = (segs[:, i][None, :] for i in range(4))
    ex, ey = bx - ax, by - ay
    den = dx * ey - dy * ex
    wx, wy = ax - ox, ay - oy
    with np.errstate(divide="ignore", invalid="ignore"):
        t = (wx * ey - wy * ex) / den
        u = (wx * dy - wy * dx) / den
    ok = (np.abs(den) > 1e-12) & (t > 0) & (u >= 0) & (u <= 1)
    t = np.where(ok, t, np.inf)
    return t.min(axis=1)


LASER = LaserSpec(
    angle_min=-math.pi, angle_increment=math.radians(1.0), count=360, range_min=0.1, range_max=8.0
)


def scan(
    segs: np.ndarray,
    pose: tuple[float, float, float],
    laser: LaserSpec = LASER,
    rng: np.random.Generator | None = None,
    sigma: float = 0.0,
) -> np.ndarray:
    ang = pose[2] + laser.angles()
    r = cast(segs, pose[0], pose[1], ang)
    if rng is not None and sigma > 0:
        r = r + rng.normal(0.0, sigma, r.shape)
    r[r >= laser.range_max] = np.inf
    return r


def compose(
    a: tuple[float, float, float], b: tuple[float, float, float]
) -> tuple[float, float, float]:
    c, s = math.cos(a[2]), math.sin(a[2])
    return (
        a[0] + c * b[0] - s * b[1],
        a[1] + s * b[0] + c * b[1],
        math.atan2(math.sin(a[2] + b[2]), math.cos(a[2] + b[2])),
    )


def drive(n_laps: int = 1, seed: int = 1, heading_bias: float = 0.06):
    """A loop around the room's boxes: true poses and drifting odometry, 0.1 m per step."""
    rng = np.random.default_rng(seed)
    waypoints = [(1.0, 0.8), (7.0, 0.8), (7.0, 4.3), (1.0, 4.3)] * n_laps + [(1.0, 0.8)]
    truth = [(1.0, 0.8, 0.0)]
    for wx, wy in waypoints[1:]:
        while True:
            x, y, th = truth[-1]
            d = math.hypot(wx - x, wy - y)
            if d < 0.05:
                break
            want = math.atan2(wy - y, wx - x)
            err = math.atan2(math.sin(want - th), math.cos(want - th))
            turn = max(-0.3, min(0.3, err))
            step = min(0.1, d) if abs(err) < 0.3 else 0.02
            truth.append(compose(truth[-1], (step, 0.0, turn)))
    odom = [truth[0]]
    for a, b in zip(truth[:-1], truth[1:], strict=True):
        c, s = math.cos(a[2]), math.sin(a[2])
        dx, dy = b[0] - a[0], b[1] - a[1]
        u = (
            c * dx + s * dy,
            -s * dx + c * dy,
            math.atan2(math.sin(b[2] - a[2]), math.cos(b[2] - a[2])),
        )
        noisy = (
            u[0] * (1 + rng.normal(0, 0.03)),
            u[1],
            u[2] * (1 + heading_bias) + rng.normal(0, 0.005),
        )
        odom.append(compose(odom[-1], noisy))
    return np.array(truth), np.array(odom)
