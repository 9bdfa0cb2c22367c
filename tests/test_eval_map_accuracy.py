"""Map accuracy (precision, recall, F1, surface distance) on hand-built grids."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pytest

from fusion_slam.eval._distance import distance_transform
from fusion_slam.eval.map_accuracy import map_accuracy

RES = 0.05


@dataclass
class Grid:
    """Duck-typed stand-in for fusion_slam.grid.OccupancyGrid."""

    data: np.ndarray
    resolution: float = RES
    origin: tuple[float, ...] = (0.0, 0.0, 0.0)


def world(rows: int = 40, cols: int = 40) -> np.ndarray:
    """A free 2 m x 2 m square with a wall along row 20 (y = 1.025 m), columns 5..34."""
    data = np.zeros((rows, cols), dtype=np.int8)
    data[20, 5:35] = 100
    return data


def test_distance_transform_matches_brute_force() -> None:
    rng = np.random.default_rng(3)
    for shape, p in [((23, 41), 0.02), ((1, 17), 0.2), ((30, 1), 0.1), ((25, 25), 0.4)]:
        mask = rng.random(shape) < p
        mask[shape[0] // 2, shape[1] // 3] = True
        ys, xs = np.nonzero(mask)
        yy, xx = np.mgrid[: shape[0], : shape[1]]
        brute = np.sqrt(((yy[..., None] - ys) ** 2 + (xx[..., None] - xs) ** 2).min(axis=-1))
        np.testing.assert_allclose(distance_transform(mask), brute, atol=1e-12)
    assert np.all(np.isinf(distance_transform(np.zeros((3, 4), dtype=bool))))


def test_an_empty_estimate_scores_nothing_and_does_not_fail() -> None:
    # No scan had a return: nothing occupied, no true cell observed.
    result = map_accuracy(Grid(np.zeros((0, 0), dtype=np.int8)), Grid(world()))
    assert math.isnan(result.precision) and math.isnan(result.recall)
    assert result.f1 is not None and math.isnan(result.f1)
    assert (result.estimated_occupied, result.true_occupied, result.true_observable) == (0, 30, 0)
    assert result.distance is None


def test_identical_maps_are_perfect() -> None:
    truth = Grid(world())
    result = map_accuracy(Grid(world()), truth)
    assert (result.precision, result.recall, result.f1) == (1.0, 1.0, 1.0)
    assert result.distance is not None and result.distance.mean == 0.0
    assert result.estimated_occupied == result.true_occupied == result.true_observable == 30


@pytest.mark.parametrize(("shift", "score"), [(1, 1.0), (2, 1.0), (3, 0.0)])
def test_shifted_wall(shift: int, score: float) -> None:
    est = np.zeros((40, 40), dtype=np.int8)
    est[20 + shift, 5:35] = 100
    result = map_accuracy(Grid(est), Grid(world()))
    assert result.precision == score and result.recall == score
    assert result.distance is not None
    assert result.distance.mean == pytest.approx(shift * RES)


def test_partial_observation_and_spurious_cell() -> None:
    est = np.full((40, 40), -1, dtype=np.int8)
    est[:, :20] = 0  # only the left half was seen
    est[20, 5:15] = 100  # and the wall only up to column 14
    est[35, 10] = 90  # one spurious obstacle 15 rows from the wall
    result = map_accuracy(Grid(est), Grid(world()))
    assert result.estimated_occupied == 11
    assert result.precision == pytest.approx(10 / 11)
    # Observable: true wall columns within 0.1 m of a known cell, 5..21; found: 5..16.
    assert result.true_observable == 17
    assert result.recall == pytest.approx(12 / 17)
    p, r = 10 / 11, 12 / 17
    assert result.f1 == pytest.approx(2 * p * r / (p + r))
    assert result.distance is not None
    assert result.distance.max == pytest.approx(15 * RES)
    assert result.distance.mean == pytest.approx(15 * RES / 11)


def test_occupied_threshold() -> None:
    est = world()
    est[20, 5:35] = 30
    assert map_accuracy(Grid(est), Grid(world())).estimated_occupied == 30
    assert map_accuracy(Grid(est), Grid(world()), occupied_threshold=0.5).estimated_occupied == 0


def test_two_value_origin_means_zero_yaw() -> None:
    shifted = Grid(world()[:, 2:].copy(), origin=(2 * RES, 0.0))
    result = map_accuracy(shifted, Grid(world()))
    assert (result.precision, result.recall) == (1.0, 1.0)


def test_rotated_grid_frame() -> None:
    # The same world stored with a grid whose x axis points along world +y.
    truth = world()
    est = Grid(truth[:, ::-1].T.copy(), origin=(40 * RES, 0.0, math.pi / 2))
    result = map_accuracy(est, Grid(truth))
    assert (result.precision, result.recall) == (1.0, 1.0)
    assert result.distance is not None and result.distance.max == pytest.approx(0.0, abs=1e-9)


def test_surface_distance_callable_and_other_resolution() -> None:
    def wall_distance(points: np.ndarray) -> np.ndarray:
        # Segment y = 1.025 for 0.25 <= x <= 1.75.
        x = np.clip(points[:, 0], 0.25, 1.75)
        return np.hypot(points[:, 0] - x, points[:, 1] - 1.025)

    est = np.zeros((20, 20), dtype=np.int8)  # 0.1 m cells: row 10 is y in [1.0, 1.1)
    est[10, 3:17] = 100  # centres x = 0.35 .. 1.65, y = 1.05
    result = map_accuracy(Grid(est, resolution=0.1), surface_distance=wall_distance)
    assert result.precision == 1.0 and result.recall is None and result.f1 is None
    assert result.distance is not None and result.distance.mean == pytest.approx(0.025)
    # With the true grid as well, recall comes from it (cell centres, 0.025 m apart here).
    both = map_accuracy(Grid(est, resolution=0.1), Grid(world()), surface_distance=wall_distance)
    assert both.distance is not None and both.distance.mean == pytest.approx(0.025)
    assert both.recall == 1.0


def test_estimate_beyond_true_grid() -> None:
    est = Grid(np.full((10, 10), 100, dtype=np.int8), origin=(-1.0, -1.0, 0.0))
    result = map_accuracy(est, Grid(world()))
    assert result.precision == 0.0
    assert result.true_observable == 0 and result.recall is not None and math.isnan(result.recall)
    assert result.distance is not None and result.distance.min > 0.5


def test_empty_estimate() -> None:
    result = map_accuracy(Grid(np.zeros((40, 40), dtype=np.int8)), Grid(world()))
    assert math.isnan(result.precision) and result.distance is None
    assert result.recall == 0.0


def test_bad_inputs() -> None:
    with pytest.raises(ValueError, match="needs the true grid"):
        map_accuracy(Grid(world()))
    with pytest.raises(ValueError, match="must hold integers"):
        map_accuracy(Grid(world().astype(float)), Grid(world()))
    with pytest.raises(TypeError, match="needs .data, .resolution and .origin"):
        map_accuracy(object(), Grid(world()))  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="tolerance"):
        map_accuracy(Grid(world()), Grid(world()), tolerance=-1.0)
