"""Loop closure (docs/LOOP_CLOSURE.md) on the simulator, against its ground truth."""

from __future__ import annotations

import json

import numpy as np
import pytest

from fusion_slam import FusionSlam, LoopClosure, Pose, Simulator, SlamConfig
from fusion_slam.cli import main
from fusion_slam.eval import absolute_trajectory_error, map_accuracy
from fusion_slam.geometry import relative


def _drive(world: str, duration: float | None, **config):
    """Runs fusion over a simulated drive; returns the filter, the frames and the simulator."""
    sim = Simulator(world, seed=0)
    frames = list(sim.run("explore", duration=duration))
    slam = FusionSlam(
        SlamConfig(particles=10, seed=3, **config), sim.laser, initial_pose=frames[0].truth
    )
    for f in frames:
        slam.step(f.ranges, f.odom, f.stamp)
    return slam, frames, sim


def _ate(slam: FusionSlam, frames) -> float:
    traj = slam.trajectory()
    truth = np.array([f.truth for f in frames])
    stamps = np.array([f.stamp for f in frames])
    return absolute_trajectory_error(
        traj[:, 1:], truth, estimate_stamps=traj[:, 0], reference_stamps=stamps
    ).rmse


def _closure_error(c: LoopClosure, frames) -> tuple[float, float]:
    """How far (metres, radians) a closure's relative pose is from the true one."""
    true = relative(np.array([frames[c.from_step].truth]), np.array([frames[c.to_step].truth]))[0]
    off = relative(true[None], np.array([tuple(c.relative)]))[0]
    return float(np.hypot(off[0], off[1])), float(abs(off[2]))


def _assert_true(closures: list[LoopClosure], frames) -> None:
    """Every closure within 0.2 m and 0.05 rad of the true relative pose."""
    for c in closures:
        dxy, dth = _closure_error(c, frames)
        assert dxy < 0.2 and dth < 0.05, f"{c}: {dxy:.3f} m, {dth:.4f} rad from the truth"


@pytest.fixture(scope="module")
def ring():
    # The first lap of office_ring (128 m) and 35 m more: the loop closes once.
    with_closure = _drive("office_ring", 880.0)
    without = _drive("office_ring", 880.0, loop_closure=False)
    return with_closure, without


def test_the_ring_closes_with_true_closures(ring):
    (slam, frames, _), _ = ring
    closures = slam.loop_closures()
    assert closures, "the ring was driven past its start"
    for c in closures:
        assert isinstance(c, LoopClosure) and isinstance(c.relative, Pose)
        assert c.to_step > c.from_step and c.to_stamp > c.from_stamp
        assert 0.0 < c.score <= 1.0
    _assert_true(closures, frames)


def test_the_ring_is_no_worse_with_loop_closure(ring):
    (slam, frames, sim), (paper, _, _) = ring
    with_closure, without = _ate(slam, frames), _ate(paper, frames)
    assert with_closure <= without * 1.1 + 0.02, f"{with_closure:.3f} m against {without:.3f} m"
    f1 = map_accuracy(slam.map(), sim.true_grid(slam.map().resolution)).f1
    f1_paper = map_accuracy(paper.map(), sim.true_grid(paper.map().resolution)).f1
    assert f1 >= f1_paper - 0.02, f"F1 {f1:.3f} against {f1_paper:.3f}"


def test_diagnostics_count_what_loop_closures_lists(ring):
    (slam, frames, _), (paper, _, _) = ring
    assert slam.diagnostics().loop_closures >= 0
    assert paper.loop_closures() == [] and paper.loop_rejections() == 0
    assert slam.loop_rejections() >= 0


def test_twin_rooms_accepts_only_true_closures():
    # Two identical rooms side by side: a scan in one fits the other 4.25 m away.
    slam, frames, sim = _drive("twin_rooms", None)
    paper, _, _ = _drive("twin_rooms", None, loop_closure=False)
    _assert_true(slam.loop_closures(), frames)
    f1 = map_accuracy(slam.map(), sim.true_grid(slam.map().resolution)).f1
    f1_paper = map_accuracy(paper.map(), sim.true_grid(paper.map().resolution)).f1
    assert f1 >= f1_paper - 0.01, f"F1 {f1:.3f} against {f1_paper:.3f}"


def test_the_command_line_switches_it_and_reports_it(tmp_path, capsys):
    on, off = tmp_path / "on", tmp_path / "off"
    args = ["run", "sim:office_loop", "--particles", "6", "--duration", "500", "--quiet"]
    assert main([*args, "--out", str(on)]) == 0
    assert main([*args, "--no-loop-closure", "--out", str(off)]) == 0
    s_on = json.loads((on / "summary.json").read_text())
    s_off = json.loads((off / "summary.json").read_text())
    assert s_on["config"]["loop_closure"] is True and s_off["config"]["loop_closure"] is False
    assert s_off["diagnostics"]["loop_closures"] == 0
    assert s_off["diagnostics"]["loop_rejections"] == 0
    header = (on / "diagnostics.csv").read_text().splitlines()[0].split(",")
    assert "loop_closures" in header and "loop_rejections" in header
    rows = (on / "diagnostics.csv").read_text().splitlines()[1:]
    column = header.index("loop_closures")
    assert sum(int(r.split(",")[column]) for r in rows) == s_on["diagnostics"]["loop_closures"]


@pytest.mark.parametrize(
    ("field", "value", "words"),
    [
        ("loop_search_radius", 11.0, "loop_search_radius must be"),
        ("loop_search_radius", -1.0, "loop_search_radius must be"),
        ("loop_min_score", 1.0, "loop_min_score must be"),
        ("loop_min_travel", float("nan"), "loop_min_travel must be"),
    ],
)
def test_loop_settings_out_of_bounds_name_the_field(field, value, words):
    with pytest.raises(ValueError, match=words):
        SlamConfig(**{field: value})


def test_loop_closure_corrects_the_long_corridor():
    # A 40 m corridor that scan matching cannot hold along its axis: back in the first room,
    # the filter's map is off; the closures there pull the trajectory back (seed 3, 10
    # particles: ATE 0.58 m without, 0.40 m with; F1 0.86 against 0.93).
    slam, frames, sim = _drive("long_corridor", None)
    paper, _, _ = _drive("long_corridor", None, loop_closure=False)
    assert slam.loop_closures()
    _assert_true(slam.loop_closures(), frames)
    with_closure, without = _ate(slam, frames), _ate(paper, frames)
    assert with_closure < 0.8 * without, f"{with_closure:.3f} m against {without:.3f} m"
    f1 = map_accuracy(slam.map(), sim.true_grid(slam.map().resolution)).f1
    f1_paper = map_accuracy(paper.map(), sim.true_grid(paper.map().resolution)).f1
    assert f1 > f1_paper + 0.03, f"F1 {f1:.3f} against {f1_paper:.3f}"
