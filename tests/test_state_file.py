"""Save, resume and pickle (issue 19): a resumed filter goes on bit for bit, saving changes
nothing, and a damaged state file raises ValueError saying what is wrong with it."""

from __future__ import annotations

import copy
import pickle
from pathlib import Path

import numpy as np
import pytest

from _room import LASER, drive, room_segments, scan
from fusion_slam import FusionSlam, SlamConfig

SEGS = room_segments()
TRUTH, ODOM = drive()
SCANS = [
    scan(SEGS, tuple(t), rng=np.random.default_rng(i), sigma=0.01) for i, t in enumerate(TRUTH)
]
SPLIT = 150  # before the loop closes (steps 188 and 196 with loop closure)
STEPS = len(TRUTH)


def _config(**changes: object) -> SlamConfig:
    base = SlamConfig(
        method="fusion", particles=8, seed=3, threads=1, linear_update=0.3, angular_update=0.3
    )
    return base.replace(**changes)


def _feed(slam: FusionSlam, start: int, stop: int) -> list[tuple[float, float, float]]:
    return [tuple(slam.step(SCANS[i], tuple(ODOM[i]), stamp=0.2 * i)) for i in range(start, stop)]


def _state(slam: FusionSlam) -> tuple[np.ndarray, ...]:
    grid = slam.map()
    particles = slam.particles()
    return (
        slam.trajectory(),
        slam.trajectory(between="forward"),
        grid.data,
        grid.probabilities(),
        particles.poses,
        particles.weights,
    )


def _assert_same(a: FusionSlam, b: FusionSlam) -> None:
    for x, y in zip(_state(a), _state(b), strict=True):
        np.testing.assert_array_equal(x, y)
    assert a.loop_closures() == b.loop_closures()
    assert a.diagnostics().n_eff == b.diagnostics().n_eff
    assert (a.steps, a.processed_scans) == (b.steps, b.processed_scans)


@pytest.mark.parametrize(
    ("method", "loop_closure"), [("fusion", True), ("gmapping", False), ("rbpf", True)]
)
def test_a_resumed_run_is_the_uninterrupted_run(tmp_path: Path, method: str, loop_closure: bool):
    config = _config(method=method, loop_closure=loop_closure)
    whole = FusionSlam(config, LASER, initial_pose=tuple(TRUTH[0]))
    poses_whole = _feed(whole, 0, STEPS)

    first = FusionSlam(config, LASER, initial_pose=tuple(TRUTH[0]))
    poses = _feed(first, 0, SPLIT)
    state = tmp_path / "run.fslam"
    first.save(state)
    resumed = FusionSlam.load(state, threads=2)  # another thread count
    assert resumed.config == config.replace(threads=2)
    assert resumed.laser == LASER
    assert resumed.pose == first.pose
    poses += _feed(resumed, SPLIT, STEPS)
    assert poses == poses_whole
    _assert_same(whole, resumed)
    if loop_closure and method == "fusion":
        # The resumed filter closed the loop from the saved graph.
        assert [c.to_step for c in resumed.loop_closures()] and all(
            c.to_step >= SPLIT for c in resumed.loop_closures()
        )


def test_saving_changes_nothing(tmp_path: Path):
    slam = FusionSlam(_config(), LASER, initial_pose=tuple(TRUTH[0]))
    _feed(slam, 0, SPLIT)
    twin = copy.copy(slam)
    slam.save(tmp_path / "a.fslam")
    slam.save(tmp_path / "b.fslam")
    assert (tmp_path / "a.fslam").read_bytes() == (tmp_path / "b.fslam").read_bytes()
    assert _feed(slam, SPLIT, SPLIT + 30) == _feed(twin, SPLIT, SPLIT + 30)
    # Nothing is left beside the file.
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.fslam", "b.fslam"]


def test_pickle_goes_through_the_state_file():
    slam = FusionSlam(_config(), LASER, initial_pose=tuple(TRUTH[0]))
    _feed(slam, 0, SPLIT)
    back = pickle.loads(pickle.dumps(slam))
    _assert_same(slam, back)
    assert _feed(back, SPLIT, SPLIT + 20) == _feed(slam, SPLIT, SPLIT + 20)


def test_a_fresh_filter_saves_and_loads(tmp_path: Path):
    slam = FusionSlam(_config(), LASER)
    slam.save(tmp_path / "empty.fslam")
    back = FusionSlam.load(tmp_path / "empty.fslam")
    assert back.steps == 0 and back.pose == (0.0, 0.0, 0.0)
    assert back.map().data.shape == (0, 0)


@pytest.fixture(scope="module")
def saved(tmp_path_factory: pytest.TempPathFactory) -> bytes:
    slam = FusionSlam(_config(), LASER, initial_pose=tuple(TRUTH[0]))
    _feed(slam, 0, 40)
    path = tmp_path_factory.mktemp("state") / "s.fslam"
    slam.save(path)
    return path.read_bytes()


def _load_error(tmp_path: Path, data: bytes) -> str:
    path = tmp_path / "damaged.fslam"
    path.write_bytes(data)
    with pytest.raises(ValueError) as info:
        FusionSlam.load(path)
    message = str(info.value)
    assert str(path) in message
    return message


def test_a_truncated_file_says_so(tmp_path: Path, saved: bytes):
    for cut in (4, 15, len(saved) // 2, len(saved) - 1):
        assert "truncated" in _load_error(tmp_path, saved[:cut])


def test_a_corrupted_file_says_so(tmp_path: Path, saved: bytes):
    for where in (30, len(saved) // 3, len(saved) - 10):
        damaged = bytearray(saved)
        damaged[where] ^= 0x5A
        assert "corrupted" in _load_error(tmp_path, bytes(damaged))


def test_another_format_version_says_so(tmp_path: Path, saved: bytes):
    other = bytearray(saved)
    other[8] += 1
    assert "format version 2" in _load_error(tmp_path, bytes(other))


def test_a_file_that_is_not_a_state_file_says_so(tmp_path: Path):
    assert "not a fusion-slam state file" in _load_error(tmp_path, b"P5\n10 10\n255\n" + bytes(100))
    assert "not a fusion-slam state file" in _load_error(tmp_path, b"")
    with pytest.raises(FileNotFoundError):
        FusionSlam.load(tmp_path / "missing.fslam")


def test_a_bad_thread_count_names_the_field(tmp_path: Path, saved: bytes):
    path = tmp_path / "s.fslam"
    path.write_bytes(saved)
    with pytest.raises(ValueError, match="threads"):
        FusionSlam.load(path, threads=-1)


def test_saving_into_a_missing_folder_says_which(tmp_path: Path):
    slam = FusionSlam(_config(), LASER)
    with pytest.raises(FileNotFoundError, match=r"there is no folder .*nowhere"):
        slam.save(tmp_path / "nowhere" / "s.fslam")
    with pytest.raises(IsADirectoryError, match="it is a folder"):
        slam.save(tmp_path)
