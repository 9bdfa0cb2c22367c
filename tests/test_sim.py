"""fusion_slam.sim: ranges against an analytic intersection, collisions, odometry drift
statistics, determinism, routes, the true grid, CARMEN output and bad input."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from fusion_slam.grid import OccupancyGrid
from fusion_slam.io.carmen import read_carmen
from fusion_slam.laser import LaserSpec
from fusion_slam.sim import Frame, Simulator

BODY_RADIUS = 0.105


def _surfaces(world: str) -> tuple[np.ndarray, np.ndarray]:
    """Segments (k, 4) and circles (m, 3) read straight from the world file."""
    data = json.loads(Simulator.world_json(world))
    segs, circles = [], []
    for s in data["shapes"]:
        if s["kind"] == "circle":
            circles.append([*s["center"], s["radius"]])
            continue
        pts = s["points"]
        n = len(pts) if s["kind"] == "polygon" else len(pts) - 1
        segs += [[*pts[i], *pts[(i + 1) % len(pts)]] for i in range(n)]
    return np.array(segs, float).reshape(-1, 4), np.array(circles, float).reshape(-1, 3)


def _analytic_ranges(segs, circles, origin, angles):
    """First intersection of rays (origin, angles) with segments and circles; inf if none."""
    d = np.stack([np.cos(angles), np.sin(angles)], axis=1)[:, None, :]  # (n, 1, 2)
    a, e = segs[None, :, :2], segs[None, :, 2:] - segs[None, :, :2]
    r = a - origin
    cross = lambda u, v: u[..., 0] * v[..., 1] - u[..., 1] * v[..., 0]  # noqa: E731
    denom = cross(d, e)
    with np.errstate(divide="ignore", invalid="ignore"):
        t = cross(r, e) / denom
        u = cross(r, d) / denom
    t = np.where((np.abs(denom) > 1e-12) & (t >= 0) & (u >= 0) & (u <= 1), t, np.inf)
    best = t.min(axis=1)
    if len(circles):
        m = origin - circles[None, :, :2]
        b = (m * d).sum(-1)
        c = (m * m).sum(-1) - circles[None, :, 2] ** 2
        disc = b * b - c
        with np.errstate(invalid="ignore"):
            tc = -b - np.sqrt(disc)
        tc = np.where((disc >= 0) & (tc >= 0), tc, np.inf)
        best = np.minimum(best, tc.min(axis=1))
    return best


@pytest.mark.parametrize("world", Simulator.worlds())
def test_noise_free_ranges_match_analytic_intersections(world):
    sim = Simulator(world, range_noise=0.0)
    laser = sim.laser
    segs, circles = _surfaces(world)
    rng = np.random.default_rng(5)
    (x0, y0), (x1, y1) = sim.bounds
    checked = 0
    while checked < 25:
        p = np.array([rng.uniform(x0, x1), rng.uniform(y0, y1)])
        if sim.distance_to_surface(p[None])[0] < 0.11 or sim.inside_obstacle(p[None])[0]:
            continue
        theta = rng.uniform(-math.pi, math.pi)
        ranges = sim.scan_at((p[0], p[1], theta))
        t = _analytic_ranges(segs, circles, p, theta + laser.angles())
        expected = np.where((t >= laser.range_min) & (t < laser.range_max), t, np.inf)
        near_limit = np.abs(t - laser.range_max) < 1e-3
        hit = np.isfinite(expected) & ~near_limit
        assert np.all(np.abs(ranges[hit] - expected[hit]) < 1e-3)
        assert np.all(np.isinf(ranges[~np.isfinite(expected) & ~near_limit]))
        checked += 1


def test_presets_and_laser_spec():
    lds = Simulator("turtlebot3_world").laser
    assert lds == LaserSpec(0.0, math.radians(1.0), 360, 0.12, 3.5)
    sim = Simulator("turtlebot3_world", lidar="utm30lx", laser_offset=(0.05, 0.0, 0.0))
    utm = sim.laser
    assert utm.count == 1081 and utm.range_max == 30.0
    assert math.isclose(utm.angle_min, -math.radians(135))
    assert math.isclose(utm.angle_max, math.radians(135))
    assert utm.offset == (0.05, 0.0, 0.0)
    assert sim.rate == 40.0 and sim.range_noise == 0.01
    frames = list(sim.run(duration=0.1))
    assert [f.index for f in frames] == [0, 1, 2, 3, 4]
    assert np.allclose([f.stamp for f in frames], [0.0, 0.025, 0.05, 0.075, 0.1])
    assert frames[0].ranges.dtype == np.float32 and frames[0].ranges.shape == (1081,)
    assert Simulator().robot["wheel_separation"] == 0.16


def test_robot_never_inside_an_obstacle():
    # Waypoints behind walls: the robot is pushed straight into them until it gives up.
    sim = Simulator("long_corridor")
    frames = list(sim.run(route=[(20.0, 0.0), (20.0, 5.0), (30.0, -5.0), (25.0, 0.0)]))
    truth = np.array([f.truth for f in frames])
    assert np.all(sim.distance_to_surface(truth[:, :2]) >= BODY_RADIUS - 1e-4)
    assert not sim.inside_obstacle(truth[:, :2]).any()
    # It got close to the wall while trying: within 5 mm of contact.
    assert sim.distance_to_surface(truth[:, :2]).min() < BODY_RADIUS + 0.005
    assert np.hypot(truth[-1, 0] - 25.0, truth[-1, 1]) < 0.06


def _heading_errors(seed: int, at_x: tuple[float, ...]) -> list[float]:
    sim = Simulator(
        "long_corridor",
        seed=seed,
        range_noise=0.0,
        odom_noise={
            "slip_std": 0.004,
            "left_radius_error": 0.0,
            "right_radius_error": 0.0,
            "separation_error": 0.0,
        },
    )
    out, targets = [], list(at_x)
    for f in sim.run(route=[(20.0, 0.0)], batch=256):
        if targets and f.truth[0] >= targets[0]:
            out.append(math.remainder(f.odom[2] - f.truth[2], math.tau))
            targets.pop(0)
    return out


def test_odometry_heading_variance_grows_with_distance_as_modelled():
    start_x = Simulator("long_corridor").spawn[0]
    marks = (start_x + 10.0, start_x + 20.0)
    errors = np.array([_heading_errors(seed, marks) for seed in range(60)])
    b = 0.16
    for column, distance in enumerate((10.0, 20.0)):
        predicted = 2 * 0.004**2 * distance / b**2
        measured = errors[:, column].var(ddof=1)
        # 60 draws: the sample variance has a relative standard deviation of 18 %.
        assert 0.5 < measured / predicted < 1.6, (distance, measured, predicted)
    growth = errors[:, 1].var(ddof=1) / errors[:, 0].var(ddof=1)
    assert 1.3 < growth < 3.0


def test_noise_off_gives_exact_odometry_and_noise_on_drifts():
    exact = list(Simulator("turtlebot3_house", odom_noise=0.0).run(duration=60.0))
    odom = np.array([f.odom for f in exact])
    truth = np.array([f.truth for f in exact])
    assert np.abs(odom - truth).max() < 1e-9
    noisy = list(Simulator("turtlebot3_house", odom_noise=None).run(duration=60.0))
    assert np.hypot(*(np.array(noisy[-1].odom[:2]) - noisy[-1].truth[:2])) > 1e-3
    doubled = Simulator(odom_noise=2.0).odom_noise
    assert doubled["slip_std"] == 2 * Simulator().odom_noise["slip_std"]


def _frames(seed: int) -> list[Frame]:
    return list(Simulator("turtlebot3_world", seed=seed).run(duration=10.0))


def test_same_seed_same_frames_different_seed_different_noise():
    a, b, c = _frames(3), _frames(3), _frames(4)
    assert len(a) == len(b) == len(c) == 51
    for fa, fb, fc in zip(a, b, c, strict=True):
        assert np.array_equal(fa.ranges, fb.ranges)
        assert fa.odom == fb.odom and fa.truth == fb.truth and fa.stamp == fb.stamp
        assert not np.array_equal(fa.ranges, fc.ranges)
        assert fa.truth == fc.truth  # the route is driven on the true pose
    assert a[-1].odom != c[-1].odom
    # One simulator, two runs: each run starts afresh.
    sim = Simulator("turtlebot3_world", seed=3)
    first, second = list(sim.run(duration=2.0)), list(sim.run(duration=2.0))
    assert all(np.array_equal(x.ranges, y.ranges) for x, y in zip(first, second, strict=True))
    with pytest.raises(ValueError):
        first[0].ranges[0] = 1.0  # read-only


@pytest.mark.parametrize("world", Simulator.worlds())
def test_exploration_route_completes_and_closes_a_loop(world):
    sim = Simulator(world, odom_noise=0.0)
    frames = list(sim.run(batch=512))
    truth = np.array([f.truth for f in frames])
    stamps = np.array([f.stamp for f in frames])
    length = np.hypot(*np.diff(truth[:, :2], axis=0).T).sum()
    assert stamps[-1] < 2 * length / 0.2 + 120.0
    assert np.hypot(*(truth[-1, :2] - sim.explore_route[-1])) < 0.06
    assert sim.skipped_waypoints == []  # the built-in routes are drivable
    assert sim.distance_to_surface(truth[:, :2]).min() > BODY_RADIUS + 0.05
    # Loop closure: a place passed again more than 60 s later, within 0.5 m.
    step = 5
    pts, ts = truth[::step, :2], stamps[::step]
    d = np.hypot(pts[:, None, 0] - pts[None, :, 0], pts[:, None, 1] - pts[None, :, 1])
    assert np.any((d < 0.5) & (ts[:, None] - ts[None, :] > 60.0))


def test_true_grid_and_distances():
    sim = Simulator("turtlebot3_house")
    grid = sim.true_grid(resolution=0.05)
    assert isinstance(grid, OccupancyGrid)
    assert grid.data.dtype == np.int8 and set(np.unique(grid.data)) == {-1, 0, 100}
    (x0, y0), (x1, y1) = sim.bounds
    assert grid.origin[0] <= x0 - 0.5 + 1e-9 and grid.origin[1] <= y0 - 0.5 + 1e-9
    assert grid.origin[0] + grid.width * 0.05 >= x1 + 0.5
    sx, sy, _ = sim.spawn
    col, row = int((sx - grid.origin[0]) / 0.05), int((sy - grid.origin[1]) / 0.05)
    assert grid.data[row, col] == 0
    rows, cols = np.nonzero(grid.data == 100)
    centres = np.stack(
        [grid.origin[0] + (cols + 0.5) * 0.05, grid.origin[1] + (rows + 0.5) * 0.05], axis=1
    )
    assert np.all(sim.distance_to_surface(centres) <= 0.05 * math.sqrt(0.5) + 1e-9)
    rows, cols = np.nonzero(grid.data == 0)
    centres = np.stack(
        [grid.origin[0] + (cols + 0.5) * 0.05, grid.origin[1] + (rows + 0.5) * 0.05], axis=1
    )
    assert np.all(sim.distance_to_surface(centres) >= 0.025 - 1e-9)
    # A point 0.3 m in front of the wall at y = -0.1 (Wall_108, x -5.125 .. 0.662).
    assert abs(sim.distance_to_surface([[-3.0, 0.2]])[0] - 0.3) < 1e-3
    coarse = sim.true_grid(resolution=0.1, margin=0.0)
    assert coarse.resolution == 0.1 and coarse.width < grid.width


def test_write_carmen_reads_back(tmp_path):
    sim = Simulator("turtlebot3_world", seed=2, laser_offset=(0.03, 0.0, 0.0))
    frames = list(sim.run(duration=4.0))
    path = sim.write_carmen(tmp_path / "sim.clf", frames)
    log = read_carmen(path)
    assert len(log.scans) == len(frames) == 21
    assert log.truepos is not None and len(log.truepos) == 21 and len(log.odometry) == 21
    for scan, frame in zip(log.scans, frames, strict=True):
        assert scan.laser.count == 360
        assert math.isclose(scan.laser.angle_increment, sim.laser.angle_increment)
        assert scan.laser.range_max == sim.laser.range_max
        assert np.allclose(scan.laser.offset, (0.03, 0.0, 0.0), atol=1e-6)
        assert np.allclose(scan.odom, frame.odom, atol=1e-6)
        assert np.allclose(scan.truth, frame.truth, atol=1e-6)
        returns = np.isfinite(frame.ranges)
        assert np.array_equal(scan.valid_mask(), returns)
        assert np.allclose(scan.ranges[returns], frame.ranges[returns], atol=1e-4)
    # Forced FLASER: well-formed lines, no-return written as 50 m.
    path = sim.write_carmen(tmp_path / "flaser.clf", frames, laser_message="flaser")
    lines = [ln.split() for ln in path.read_text().splitlines() if ln.startswith("FLASER")]
    assert len(lines) == 21 and all(len(t) == 2 + 360 + 6 + 3 for t in lines)
    no_returns = 0
    for tokens, frame in zip(lines, frames, strict=True):
        written = tokens[2 : 2 + 360]
        returns = np.isfinite(frame.ranges)
        no_returns += int(np.count_nonzero(~returns))
        # Every no-return beam, and only those, is written as exactly 50 m.
        values = np.array(written, dtype=float)
        assert all(written[k] == "50.0000" for k in np.flatnonzero(~returns))
        assert np.allclose(values[returns], frame.ranges[returns], atol=1e-4)
        assert np.all(values[returns] < 50.0)
    assert no_returns > 0, "the run should have beams with no return to encode"
    flaser = read_carmen(path)
    assert len(flaser.scans) == 21
    for scan, frame in zip(flaser.scans, frames, strict=True):
        assert np.array_equal(scan.valid_mask(), np.isfinite(frame.ranges))


def test_world_from_a_json_file(tmp_path):
    world = {
        "name": "box",
        "spawn": [0.0, 0.0, 0.0],
        "shapes": [
            {"kind": "segment", "points": [[-2, -2], [2, -2], [2, 2], [-2, 2], [-2, -2]]},
            {"kind": "circle", "center": [1.0, 0.0], "radius": 0.2},
        ],
    }
    path = tmp_path / "box.json"
    path.write_text(json.dumps(world))
    sim = Simulator(path, range_noise=0.0)
    assert sim.world == "box" and sim.explore_route is None
    ranges = sim.scan_at((0.0, 0.0, 0.0))
    assert np.isclose(ranges[0], 0.8, atol=1e-6) and np.isclose(ranges[90], 2.0, atol=1e-6)
    frames = list(sim.run(route=[(0.0, 1.0)]))
    assert abs(frames[-1].truth[1] - 1.0) < 0.06
    with pytest.raises(ValueError, match="route"):
        list(sim.run())


def test_world_file_with_a_byte_order_mark(tmp_path):
    # Windows editors save UTF-8 with a BOM; it is not part of the JSON.
    text = json.dumps(
        {
            "name": "bom_box",
            "spawn": [0.0, 0.0, 0.0],
            "shapes": [
                {"kind": "segment", "points": [[-2, -2], [2, -2], [2, 2], [-2, 2], [-2, -2]]}
            ],
        }
    )
    path = tmp_path / "bom.json"
    path.write_bytes(b"\xef\xbb\xbf" + text.encode())
    assert Simulator(path).world == "bom_box"


def test_duration_is_never_exceeded():
    # Frames come every 0.2 s (LDS-01 at 5 Hz): 0.1 s gives the frame at 0 only, 0.3 s the
    # frames at 0 and 0.2 s, and a frame exactly at the duration is included.
    sim = Simulator("turtlebot3_world")
    assert [f.stamp for f in sim.run(duration=0.1)] == [0.0]
    assert [round(f.stamp, 9) for f in sim.run(duration=0.3)] == [0.0, 0.2]
    assert [round(f.stamp, 9) for f in sim.run(duration=0.4)] == [0.0, 0.2, 0.4]


def test_bad_input_raises_clear_errors(tmp_path):
    with pytest.raises(ValueError, match="unknown world"):
        Simulator("atlantis")
    bad = tmp_path / "bad.json"
    bad.write_text('{"name": "x", "spawn": [0, 0], "shapes": []}')
    with pytest.raises(ValueError, match="world"):
        Simulator(bad)
    with pytest.raises(ValueError, match="lidar"):
        Simulator(lidar="kinect")
    with pytest.raises(ValueError, match="robot"):
        Simulator(robot="waffle_xl")
    with pytest.raises(ValueError, match="range_noise"):
        Simulator(range_noise=-1.0)
    with pytest.raises(TypeError):
        Simulator(odom_noise="lots")
    with pytest.raises(ValueError, match="odom_noise"):
        Simulator(odom_noise={"wobble": 1.0})
    with pytest.raises(ValueError, match="seed"):
        Simulator(seed=-1)
    with pytest.raises(ValueError, match=r"seed must be in \[0, 2\*\*64\)"):
        Simulator(seed=2**64)
    with pytest.raises(TypeError):
        Simulator(seed=1.5)
    with pytest.raises(ValueError, match="controller"):
        Simulator(controller={"cruise_speed": -1.0})
    sim = Simulator("turtlebot3_world")
    with pytest.raises(ValueError, match="route"):
        sim.run(route="zigzag")
    with pytest.raises(ValueError, match="waypoints"):
        sim.run(route=[(0.0, float("nan"))])
    with pytest.raises(ValueError, match="duration"):
        sim.run(duration=-1.0)
    with pytest.raises(ValueError, match="shape"):
        sim.distance_to_surface(np.zeros((3, 3)))
    with pytest.raises(ValueError, match="resolution"):
        sim.true_grid(resolution=0.0)
    with pytest.raises(ValueError, match="too large"):  # the cell count would overflow
        sim.true_grid(resolution=1e-300)
    with pytest.raises(ValueError, match="too large"):
        sim.true_grid(margin=1e20)
    with pytest.raises(ValueError, match="frame number >= 0"):
        sim.scan_at((0.0, 0.0, 0.0), index=-1)
    with pytest.raises(TypeError, match="int frame number"):
        sim.scan_at((0.0, 0.0, 0.0), index=1.7)
    with pytest.raises(ValueError, match="laser_message"):
        sim.write_carmen(tmp_path / "x.clf", [], laser_message="json")


def test_skipped_waypoints_of_the_last_run():
    sim = Simulator("turtlebot3_world")
    assert sim.skipped_waypoints == []
    route = [(-2.0, -0.5), (0.0, -1.5), (1.5, 0.0)]  # the first leg hits the pillar
    frames = list(sim.run(route=route))
    assert sim.skipped_waypoints == [(0.0, -1.5), (1.5, 0.0)]
    truth = np.array([f.truth for f in frames])
    # it stopped at the pillar (-1.1, -1.1), never near the skipped waypoints
    assert np.hypot(truth[:, 0] - 0.0, truth[:, 1] + 1.5).min() > 0.5
    list(sim.run(route=[(-1.5, -0.5)]))
    assert sim.skipped_waypoints == []
