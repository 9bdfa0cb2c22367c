"""The relations metric (Kümmerle et al. 2009) on the Freiburg intel and ACES logs.

Data: Freiburg SLAM evaluation pages (originally Radish), CC-BY 3.0.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from _shared_data import radish_file
from fusion_slam.eval.relations import (
    LOCAL_GAP_S,
    REVISIT_GAP_S,
    Relations,
    evaluate_relations,
    read_relations,
)
from fusion_slam.geometry import compose, relative
from fusion_slam.io.carmen import CarmenLog, read_carmen, write_carmen_corrected


class _Logs(dict):  # type: ignore[type-arg]
    """The shared logs, each read (or its test skipped, naming it) when first asked for."""

    def __missing__(self, name: str) -> tuple[CarmenLog, Relations]:
        pair = (
            # The known answers score the poses exactly as the log's scan lines carry them.
            read_carmen(radish_file(f"{name}.clf.bz2"), odometry="as_logged"),
            read_relations(radish_file(f"{name}.relations")),
        )
        self[name] = pair
        return pair


@pytest.fixture(scope="module")
def logs() -> dict[str, tuple[CarmenLog, Relations]]:
    return _Logs()


# The data README's known answers for scoring the raw odometry.
KNOWN = {
    "intel": dict(
        mean=7.370238, std=14.351526, max=70.021538, rot=39.166302, rot_std=53.799568, n=2984
    ),
    "aces": dict(
        mean=0.549310, std=2.675492, max=18.899081, rot=2.327541, rot_std=6.505979, n=1279
    ),
}


@pytest.mark.parametrize("name", ["intel", "aces"])
def test_raw_odometry_known_answers(
    logs: dict[str, tuple[CarmenLog, Relations]], name: str
) -> None:
    log, relations = logs[name]
    result = evaluate_relations(relations, log.scan_stamps(), log.scan_odometry())
    known = KNOWN[name]
    t, r = result.translational, result.rotational_deg
    assert t.count == known["n"] == len(relations)
    assert t.mean == pytest.approx(known["mean"], abs=1e-4)
    assert t.std == pytest.approx(known["std"], abs=1e-4)
    assert t.max == pytest.approx(known["max"], abs=1e-4)
    assert r.mean == pytest.approx(known["rot"], abs=1e-4)
    assert r.std == pytest.approx(known["rot_std"], abs=1e-4)
    # Every relation time is a scan stamp of the log.
    assert np.all(result.time_offsets == 0.0)
    assert result.translational_squared.mean == pytest.approx(
        np.mean(np.hypot(result.errors[:, 0], result.errors[:, 1]) ** 2)
    )
    assert result.rotational_squared_deg.mean == pytest.approx(
        np.mean(np.degrees(np.abs(result.errors[:, 2])) ** 2)
    )


def test_perfect_estimate_scores_zero() -> None:
    stamps = np.arange(10.0)
    poses = np.column_stack([np.cos(stamps), np.sin(stamps), stamps * 0.7])
    i, j = np.array([0, 2, 5]), np.array([3, 9, 6])
    rel = Relations(t1=stamps[i], t2=stamps[j], poses=relative(poses[i], poses[j]))
    result = evaluate_relations(rel, stamps[::-1].copy(), poses[::-1].copy())  # any order
    assert result.translational.max == pytest.approx(0.0, abs=1e-12)
    assert result.rotational.max == pytest.approx(0.0, abs=1e-12)


def test_hand_computed_errors() -> None:
    # Estimated: robot at the origin facing +y, then at (0, 2). True relation: 2 m straight
    # ahead with +0.1 rad. Estimated relation: (2, 0, 0) -> error (0, 0, -0.1)... shift by 0.3 m.
    stamps = np.array([0.0, 1.0])
    poses = np.array([[0.0, 0.0, math.pi / 2], [-0.3, 2.0, math.pi / 2]])
    rel = Relations(t1=np.array([0.0]), t2=np.array([1.0]), poses=np.array([[2.0, 0.0, 0.1]]))
    result = evaluate_relations(rel, stamps, poses)
    np.testing.assert_allclose(result.errors, [[0.0, 0.3, -0.1]], atol=1e-12)
    assert result.translational.mean == pytest.approx(0.3)
    assert result.rotational.mean == pytest.approx(0.1)
    assert math.isnan(result.translational.std)  # N - 1 = 0


def test_errors_split_by_time_gap() -> None:
    # The robot stands still at the origin (scans at 0, 2, 30 and 200 s); each relation claims
    # the second pose is off along x by a chosen amount, so the errors are those amounts.
    stamps = np.array([0.0, 2.0, 30.0, 200.0])
    poses = np.zeros((4, 3))
    t1 = np.array([0.0, 0.0, 0.0, 2.0, 30.0])
    t2 = np.array([2.0, 30.0, 200.0, 200.0, 200.0])  # gaps 2, 30, 200, 198, 170 s
    true_x = np.array([0.01, 0.1, 0.4, 0.6, 0.8])
    rel = Relations(t1=t1, t2=t2, poses=np.column_stack([true_x, np.zeros(5), np.zeros(5)]))
    result = evaluate_relations(rel, stamps, poses)
    np.testing.assert_allclose(result.time_gaps, [2.0, 30.0, 200.0, 198.0, 170.0])
    local = result.translational_within(0.0, LOCAL_GAP_S)
    assert local is not None and local.count == 1 and local.mean == pytest.approx(0.01)
    revisits = result.translational_within(REVISIT_GAP_S)
    assert revisits is not None and revisits.count == 3
    assert revisits.mean == pytest.approx(0.6)
    middle = result.translational_within(LOCAL_GAP_S, REVISIT_GAP_S)
    assert middle is not None and middle.mean == pytest.approx(0.1)
    assert result.translational_within(0.0, 1.0) is None
    with pytest.raises(ValueError, match="min_gap must be below max_gap"):
        result.translational_within(10.0, 10.0)


def test_angle_wrap_in_error() -> None:
    stamps = np.array([0.0, 1.0])
    poses = np.array([[0.0, 0.0, 0.0], [0.0, 0.0, math.pi - 0.05]])
    rel = Relations(
        t1=np.array([0.0]), t2=np.array([1.0]), poses=np.array([[0.0, 0.0, -math.pi + 0.05]])
    )
    assert evaluate_relations(rel, stamps, poses).rotational.mean == pytest.approx(0.1)


def test_far_relation_moved_by_odometry_increment() -> None:
    # Scans at t = 0 and 10 s; the relation asks for t = 0.5 s (0.5 s from the nearest scan).
    stamps = np.array([0.0, 10.0])
    estimate = np.array([[5.0, 5.0, math.pi / 2], [0.0, 0.0, 0.0]])
    odometry = np.array([[0.0, 0.0, 0.0, 0.0], [1.0, 1.0, 0.0, 0.0], [10.0, 1.0, 0.0, 0.0]])
    # Odometry moved 0.5 m forward by t = 0.5: estimate at 0.5 s is (5, 5.5, pi/2).
    rel = Relations(t1=np.array([0.0]), t2=np.array([0.5]), poses=np.array([[0.5, 0.0, 0.0]]))
    result = evaluate_relations(rel, stamps, estimate, odometry=odometry)
    assert result.translational.mean == pytest.approx(0.0, abs=1e-12)
    assert result.time_offsets[0].tolist() == pytest.approx([0.0, 0.5])
    expected = compose(estimate[0], np.array([0.5, 0.0, 0.0]))
    assert expected.tolist() == pytest.approx([5.0, 5.5, math.pi / 2])
    with pytest.raises(ValueError, match="pass odometry="):
        evaluate_relations(rel, stamps, estimate)


def test_read_relations_compressed(tmp_path: Path) -> None:
    import bz2

    text = "# t1 t2 x y z roll pitch yaw\n1 2 0.5 0 0 0 0 0.1\n3 4.5 0 -0.2 0 0 0 0\n"
    plain = tmp_path / "plain.relations"
    plain.write_text(text)
    packed = tmp_path / "packed.relations.bz2"
    packed.write_bytes(bz2.compress(text.encode()))
    a, b = read_relations(plain), read_relations(packed)
    assert len(a) == len(b) == 2
    np.testing.assert_array_equal(a.t1, b.t1)
    np.testing.assert_array_equal(a.poses, b.poses)
    cut = tmp_path / "cut.relations.bz2"
    many = "".join(f"{i} {i + 1} 0.5 0 0 0 0 0.1\n" for i in range(100000))
    data = bz2.compress(many.encode())
    cut.write_bytes(data[: len(data) // 2])
    with pytest.raises(ValueError, match="damaged or cut short after line"):
        read_relations(cut)


def test_read_relations_rejects_bad_lines(tmp_path: Path) -> None:
    bad = tmp_path / "bad.relations"
    bad.write_text("1 2 0 0 0 0 0 0\n1 2 3\n")
    with pytest.raises(ValueError, match=r"bad.relations:2: a relation .* needs 8 numbers"):
        read_relations(bad)
    tilted = tmp_path / "tilted.relations"
    tilted.write_text("1 2 0 0 0 0.1 0 0\n")
    with pytest.raises(ValueError, match="roll and pitch must be 0"):
        read_relations(tilted)


def test_full_logs_as_documented(logs: dict[str, tuple[CarmenLog, Relations]]) -> None:
    intel, aces = logs["intel"][0], logs["aces"][0]
    assert (len(intel.scans), intel.odometry.shape[0]) == (13631, 26915)
    assert (len(aces.scans), aces.odometry.shape[0]) == (7374, 7375)
    assert intel.out_of_order_scans == 631 and aces.out_of_order_scans == 0
    # No-return codes: 81.83 in intel, 50.0 in ACES, all beyond range_max.
    assert not np.any(intel.scans[0].valid_mask() & (intel.scans[0].ranges > 80))
    aces_ranges = np.stack([s.ranges for s in aces.scans])
    assert np.count_nonzero(aces_ranges == 50.0) > 10000
    assert not np.any(aces.scans[0].valid_mask() & (aces.scans[0].ranges >= 50.0))


def test_corrected_log_round_trip_keeps_the_score(
    logs: dict[str, tuple[CarmenLog, Relations]], tmp_path: Path
) -> None:
    log, relations = logs["aces"]
    out = tmp_path / "aces_corrected.clf"
    write_carmen_corrected(out, log.scan_stamps(), log.scan_odometry(), log.scans)
    again = read_carmen(out)
    result = evaluate_relations(relations, again.scan_stamps(), again.scan_odometry())
    assert result.translational.mean == pytest.approx(KNOWN["aces"]["mean"], abs=1e-4)
    assert result.rotational_deg.mean == pytest.approx(KNOWN["aces"]["rot"], abs=1e-4)
