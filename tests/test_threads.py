"""A filter shared between threads (issue 19, D3): reads while another thread steps never
raise, and see a finished state; two threads stepping one filter are serialised."""

from __future__ import annotations

import copy
import threading

import numpy as np

from _room import LASER, drive, room_segments, scan
from fusion_slam import FusionSlam, SlamConfig

SEGS = room_segments()
TRUTH, ODOM = drive()
SCANS = [scan(SEGS, tuple(t)) for t in TRUTH[:120]]


def _slam() -> FusionSlam:
    config = SlamConfig(
        method="fusion", particles=8, seed=1, threads=1, linear_update=0.2, angular_update=0.2
    )
    return FusionSlam(config, LASER, initial_pose=tuple(TRUTH[0]))


def test_a_reader_thread_never_raises_and_sees_finished_steps():
    slam = _slam()
    reference = copy.copy(slam)
    errors: list[BaseException] = []
    reads = 0
    done = threading.Event()

    def reader() -> None:
        nonlocal reads
        last_steps = 0
        while not done.is_set():
            try:
                steps = slam.steps
                assert steps >= last_steps
                last_steps = steps
                pose = slam.pose
                assert all(np.isfinite(pose))
                grid = slam.map()
                assert grid.data.ndim == 2
                d = slam.diagnostics()
                assert d.n_eff >= 0
                traj = slam.trajectory(between="forward")
                # A trajectory read as one call belongs to one finished state.
                assert len(traj) >= steps
                slam.particles()
                copy.copy(slam)
                reads += 1
            except BaseException as e:  # noqa: BLE001 - every failure counts
                errors.append(e)
                return

    thread = threading.Thread(target=reader)
    thread.start()
    try:
        poses = [
            slam.step(s, tuple(o), stamp=0.2 * i)
            for i, (s, o) in enumerate(zip(SCANS, ODOM[: len(SCANS)], strict=True))
        ]
    finally:
        done.set()
        thread.join()
    assert errors == []
    assert reads > 10
    # Reading did not change what the filter did.
    expected = [
        reference.step(s, tuple(o), stamp=0.2 * i)
        for i, (s, o) in enumerate(zip(SCANS, ODOM[: len(SCANS)], strict=True))
    ]
    assert poses == expected


def test_two_threads_stepping_one_filter_are_serialised():
    slam = _slam()
    errors: list[BaseException] = []
    barrier = threading.Barrier(2)

    def stepper(offset: int) -> None:
        barrier.wait()
        try:
            for _ in range(offset, 40, 2):
                # The same stamp and odometry for both threads, so either order is valid input.
                slam.step(SCANS[0], tuple(ODOM[0]), stamp=0.0)
        except BaseException as e:  # noqa: BLE001
            errors.append(e)

    threads = [threading.Thread(target=stepper, args=(k,)) for k in (0, 1)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert errors == []
    assert slam.steps == 40
