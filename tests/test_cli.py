"""The ``fusion-slam`` command line end to end, and every user-mistake path."""

from __future__ import annotations

import json
import math
import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

from _room import cast, room_segments
from fusion_slam.cli import main
from fusion_slam.eval import evaluate_relations, read_relations
from fusion_slam.io import read_carmen, read_tum
from test_pipeline import SUMMARY_KEYS, intel_excerpt  # noqa: F401 (fixture)


def _run(capsys, *argv: str) -> tuple[int, str, str]:
    code = main(list(argv))
    captured = capsys.readouterr()
    return code, captured.out, captured.err


def _assert_one_line_error(code: int, err: str) -> None:
    assert code != 0
    assert "Traceback" not in err
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith("fusion-slam: error: "), err


def _tum_lines(path: Path) -> list[list[str]]:
    rows = [ln.split() for ln in path.read_text().splitlines() if ln and not ln.startswith("#")]
    assert all(len(r) == 8 for r in rows)
    return rows


# -- run / eval / compare on a real log excerpt ----------------------------------------------


@pytest.fixture(scope="module")
def run_dir(intel_excerpt, tmp_path_factory):  # noqa: F811
    log, relations = intel_excerpt
    out = tmp_path_factory.mktemp("run")
    code = main(
        [
            "run",
            str(log),
            "--method",
            "fusion",
            "--particles",
            "6",
            "--relations",
            str(relations),
            "--out",
            str(out),
            "--quiet",
        ]
    )
    assert code == 0
    return out


def test_run_writes_outputs(run_dir, intel_excerpt):  # noqa: F811
    log, relations = intel_excerpt
    summary = json.loads((run_dir / "summary.json").read_text())
    for key in SUMMARY_KEYS:
        assert key in summary, key
    assert summary["method"] == "fusion" and summary["particles"] == 6
    assert summary["relations"]["used"] == len(read_relations(relations))
    scans = read_carmen(log).scans
    assert summary["scans"] == len(scans)
    assert len(_tum_lines(run_dir / "trajectory.tum")) == len(scans)
    assert (run_dir / "map.pgm").read_bytes()[:2] == b"P5"
    assert yaml.safe_load((run_dir / "map.yaml").read_text())["image"] == "map.pgm"
    corrected = read_carmen(run_dir / "corrected.clf")
    np.testing.assert_array_equal(corrected.scan_stamps().round(6), read_carmen(log).scan_stamps())
    assert (run_dir / "map.png").stat().st_size > 1000


def test_eval_reproduces_relations_on_raw_odometry(capsys, intel_excerpt, tmp_path):  # noqa: F811
    log, relations_file = intel_excerpt
    out_json = tmp_path / "eval.json"
    code, out, err = _run(
        capsys, "eval", str(log), "--relations", str(relations_file), "--json", str(out_json)
    )
    assert code == 0, err
    carmen = read_carmen(log, odometry="as_logged")  # eval scores the poses as written
    expected = evaluate_relations(
        read_relations(relations_file), carmen.scan_stamps(), carmen.scan_odometry()
    )
    data = json.loads(out_json.read_text())
    trans = data["relations"]["translational_m"]
    assert trans["mean"] == pytest.approx(expected.translational.mean, rel=1e-12)
    assert trans["std"] == pytest.approx(expected.translational.std, rel=1e-12)
    assert data["relations"]["rotational_deg"]["mean"] == pytest.approx(
        expected.rotational_deg.mean, rel=1e-12
    )
    assert f"{expected.translational.mean:.4f} ± {expected.translational.std:.4f}" in out
    local = expected.translational_within(0.0, 5.0)
    assert local is not None
    assert data["relations"]["local_gap_s"] == 5.0
    assert data["relations"]["translational_m_local"]["mean"] == pytest.approx(local.mean)
    assert data["relations"]["translational_m_local"]["count"] == local.count
    assert f"under 5 s apart: abs trans [m] (N={local.count})" in out


def test_eval_of_run_outputs_matches_run(capsys, run_dir, intel_excerpt, tmp_path):  # noqa: F811
    _, relations_file = intel_excerpt
    expected = json.loads((run_dir / "summary.json").read_text())["relations"]
    for name in ("trajectory.tum", "corrected.clf"):
        out_json = tmp_path / f"{name}.json"
        args = ["eval", str(run_dir / name), "--relations", str(relations_file)]
        if name.endswith(".tum"):
            # A relation time far from every pose is moved by the log's odometry, as in `run`.
            args += ["--odometry", str(intel_excerpt[0])]
        code, _, err = _run(capsys, *args, "--json", str(out_json))
        assert code == 0, err
        got = json.loads(out_json.read_text())["relations"]
        assert got["translational_m"]["mean"] == pytest.approx(
            expected["translational_m"]["mean"], abs=2e-6
        )
        assert got["used"] == expected["used"]


def test_compare_writes_table_and_figure(capsys, intel_excerpt, tmp_path):  # noqa: F811
    log, relations = intel_excerpt
    code, out, err = _run(
        capsys,
        "compare",
        str(log),
        "--methods",
        "rbpf,gmapping,fusion",
        "--particles",
        "5",
        "--relations",
        str(relations),
        "--out",
        str(tmp_path),
        "--quiet",
    )
    assert code == 0, err
    for method in ("rbpf", "gmapping", "fusion", "raw odometry"):
        assert method in out
    table = (tmp_path / "compare.md").read_text()
    assert table.count("\n| ") >= 5 and "rel. trans [m]" in table
    runs = json.loads((tmp_path / "compare.json").read_text())["runs"]
    assert [r["method"] for r in runs] == ["rbpf", "gmapping", "fusion"]
    assert all(set(SUMMARY_KEYS) <= set(r) for r in runs)
    # One latency estimate for the input, shown on stdout and in compare.md, used by all.
    assert "scan latency" in out and "scan latency" in table
    assert len({r["scan_latency_s"] for r in runs}) == 1
    assert (tmp_path / "compare.png").read_bytes()[:4] == b"\x89PNG"
    for method in ("rbpf", "gmapping", "fusion"):
        assert (tmp_path / method / "summary.json").exists()
    # The maps column is each method's own memory, as its summary gives it.
    lines = {line.split()[0]: line for line in out.splitlines() if line.strip()}
    column = lines["method"].index("maps [MB]")  # the table's columns are left-aligned
    for r in runs:
        cell = lines[r["method"]][column:].split()[0]
        assert float(cell) == pytest.approx(r["map_memory_mb"], abs=0.05)
    assert "peak so far" in out and "peak so far" in table


def test_run_on_ros_bag(capsys, tmp_path):
    pytest.importorskip("rosbags")
    from test_io_rosbag import write_bag

    bag = tmp_path / "drive.bag"
    write_bag(bag, ros1=True, use_tf=False)
    code, out, err = _run(
        capsys, "run", str(bag), "--particles", "3", "--out", str(tmp_path / "out"), "--quiet"
    )
    assert code == 0, err
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert summary["input_kind"] == "bag" and summary["scans"] == 10
    assert len(_tum_lines(tmp_path / "out" / "trajectory.tum")) == 10
    assert "no ground truth" in out and "eval trajectory.tum --truth" in out
    code, _, err = _run(capsys, "run", str(bag), "--scan-topic", "/nope", "--out", str(tmp_path))
    _assert_one_line_error(code, err)
    assert "LaserScan topic" in err


# -- the simulator ---------------------------------------------------------------------------


@pytest.fixture(scope="module")
def demo_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("demo")
    argv = ["demo", "--out", str(out), "--particles", "4", "--duration", "15", "--quiet"]
    return out, argv


def test_demo(capsys, demo_run):
    out, argv = demo_run
    code, stdout, err = _run(capsys, *argv)
    assert code == 0, err
    for name in ("map.pgm", "map.yaml", "map.png", "trajectory.tum", "truth.tum", "summary.json"):
        assert (out / name).exists(), name
    assert "ATE RMSE" in stdout and "raw odometry" in stdout and "compute time" in stdout
    est_stamps, _ = read_tum(out / "trajectory.tum")
    true_stamps, _ = read_tum(out / "truth.tum")
    np.testing.assert_array_equal(est_stamps, true_stamps)
    summary = json.loads((out / "summary.json").read_text())
    assert summary["input"] == "sim:turtlebot3_house" and summary["method"] == "fusion"
    assert "ate" in summary and "map_accuracy" in summary
    # `eval` against the simulator's truth gives the ATE the demo reported.
    code, stdout, err = _run(
        capsys, "eval", str(out / "trajectory.tum"), "--truth", str(out / "truth.tum")
    )
    assert code == 0, err
    assert f"{summary['ate']['translational_m']['rmse']:.4f}" in stdout
    code, stdout, err = _run(
        capsys, "eval", str(out / "trajectory.tum"), "--truth", str(out / "truth.tum"), "--align"
    )
    assert code == 0, err
    assert "ATE (SE(2)-aligned) RMSE" in stdout


def test_run_on_simulated_carmen_log(capsys, tmp_path):
    from fusion_slam.sim import Simulator

    sim = Simulator("turtlebot3_house", seed=2)
    log = sim.write_carmen(tmp_path / "sim.clf", sim.run(duration=10.0))
    out = tmp_path / "out"
    code, stdout, err = _run(
        capsys, "run", str(log), "--particles", "3", "--out", str(out), "--quiet", "--no-figure"
    )
    assert code == 0, err
    summary = json.loads((out / "summary.json").read_text())
    # TRUEPOS lines are ground truth; the 360° LDS-01 fan cannot be written as FLASER lines.
    assert summary["input_kind"] == "carmen" and "ate" in summary
    assert "ATE RMSE" in stdout
    assert not (out / "corrected.clf").exists()


def test_quiet_hides_notes_but_not_warnings(capsys, tmp_path):
    # A bag option on a sim: input does not apply; the warning says so even with --quiet.
    argv = ["run", "sim:turtlebot3_world", "--duration", "2", "--particles", "2", "--no-figure"]
    argv += ["--scan-topic", "/scan", "--out", str(tmp_path / "out"), "--quiet"]
    code, stdout, err = _run(capsys, *argv)
    assert code == 0, err
    # One line, the warning and nothing else: it names the option by its field, scan_topic.
    expected = (
        "fusion-slam: warning: scan_topic only applies to bag inputs; "
        "ignored for sim:turtlebot3_world"
    )
    assert err.splitlines() == [expected], err
    assert "ATE RMSE" in stdout


def test_results_are_printed_when_the_outputs_cannot_be_written(capsys, tmp_path, monkeypatch):
    import errno

    import fusion_slam.pipeline.outputs as outputs

    def disk_full(*_args, **_kwargs):
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(outputs, "write_outputs", disk_full)
    argv = ["run", "sim:turtlebot3_world", "--duration", "2", "--particles", "2", "--quiet"]
    code, stdout, err = _run(capsys, *argv, "--out", str(tmp_path / "out"))
    _assert_one_line_error(code, err)
    assert "No space left on device" in err
    assert "ATE RMSE" in stdout  # the finished run's figures are not lost
    code, stdout, err = _run(capsys, "demo", "--duration", "2", "--particles", "2", "--quiet")
    _assert_one_line_error(code, err)
    assert "ATE RMSE" in stdout


def test_the_config_files_seed_is_used_unless_seed_is_given(capsys, tmp_path):
    config = tmp_path / "seeded.yaml"
    config.write_text("seed: 7\nparticles: 2\n")
    base = ["run", "sim:turtlebot3_world", "--duration", "2", "--config", str(config), "-q"]
    code, _, err = _run(capsys, *base, "--no-figure", "--out", str(tmp_path / "a"))
    assert code == 0, err
    assert json.loads((tmp_path / "a" / "summary.json").read_text())["seed"] == 7
    code, _, err = _run(capsys, *base, "--no-figure", "--seed", "3", "--out", str(tmp_path / "b"))
    assert code == 0, err
    assert json.loads((tmp_path / "b" / "summary.json").read_text())["seed"] == 3


def test_files_of_an_earlier_run_that_this_run_does_not_write_are_removed(capsys, tmp_path):
    out = tmp_path / "out"
    argv = ["run", "sim:turtlebot3_world", "--duration", "2", "--particles", "2", "-q"]
    assert _run(capsys, *argv, "--out", str(out))[0] == 0
    assert (out / "map.png").exists()
    (out / "notes.txt").write_text("mine")  # not ours: never touched
    code, _, err = _run(capsys, *argv, "--out", str(out), "--no-figure")
    assert code == 0, err
    assert not (out / "map.png").exists(), "an earlier run's figure would pass for this one's"
    assert (out / "notes.txt").read_text() == "mine"
    assert "removed map.png" in err
    summary = json.loads((out / "summary.json").read_text())
    assert sorted(p.name for p in out.iterdir() if p.name != "notes.txt") == summary["files"]


def test_run_sim_with_config_file(capsys, tmp_path):
    config = tmp_path / "gmapping.yaml"
    config.write_text("slam_gmapping:\n  particles: 3\n  linearUpdate: 0.2\n")
    code, stdout, err = _run(
        capsys,
        "run",
        "sim:turtlebot3_house",
        "--method",
        "gmapping",
        "--config",
        str(config),
        "--duration",
        "8",
        "--out",
        str(tmp_path / "out"),
        "--no-figure",
        "--quiet",
    )
    assert code == 0, err
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert summary["particles"] == 3 and summary["config"]["linear_update"] == 0.2
    assert summary["method"] == "gmapping" and "ate" in summary
    assert "ATE RMSE" in stdout


def test_a_log_without_any_return_warns_and_writes_no_map(capsys, tmp_path):
    # Every range is 0 (no return): the run finishes, says the map is empty, and writes no
    # map file that map_server could not load.
    log = tmp_path / "blind.clf"
    zeros = " ".join(["0.0"] * 180)
    log.write_text(
        "".join(
            f"FLASER 180 {zeros} {0.1 * i:.3f} 0 0 {0.1 * i:.3f} 0 0 {100 + 0.1 * i:.6f} h 0\n"
            for i in range(10)
        )
    )
    out = tmp_path / "out"
    code, _, err = _run(capsys, "run", str(log), "--out", str(out), "--scan-latency", "0")
    assert code == 0, err
    assert "the map is empty" in err
    assert not (out / "map.pgm").exists() and (out / "trajectory.tum").exists()


def test_partial_ground_truth_is_named_not_silently_dropped(capsys, tmp_path):
    # TRUEPOS lines from the third scan on: the run says how much they cover.
    log = tmp_path / "late_truth.clf"
    ranges = " ".join(["2.0"] * 180)
    lines = []
    for i in range(10):
        t = 100 + 0.1 * i
        p = f"{0.1 * i:.3f} 0 0"
        lines.append(f"FLASER 180 {ranges} {p} {p} {t:.6f} h 0\n")
        if i >= 2:
            lines.append(f"TRUEPOS {p} {p} {t:.6f} h 0\n")
    log.write_text("".join(lines))
    code, _, err = _run(
        capsys, "run", str(log), "--out", str(tmp_path / "o"), "--scan-latency", "0"
    )
    assert code == 0, err
    assert "covers 8 of 10 scans, those from 100.200 to 100.900 s" in err


def test_a_sim_run_without_a_true_grid_still_writes_its_outputs(capsys, tmp_path):
    # The true grid stops at 1 m cells; a coarser map is still scored for precision.
    out = tmp_path / "coarse"
    code, stdout, err = _run(
        capsys, "run", "sim:turtlebot3_world", "--duration", "2", "--particles", "3",
        "--set", "resolution=1.5", "--out", str(out),
    )  # fmt: skip
    assert code == 0, err
    assert "map recall not computed: no true grid" in err
    assert (out / "summary.json").exists() and (out / "map.pgm").exists()


def test_route_waypoints_for_a_world_without_a_route(capsys, tmp_path):
    import json

    world = tmp_path / "box.json"
    world.write_text(
        json.dumps(
            {
                "name": "box",
                "spawn": [0.0, 0.0, 0.0],
                "shapes": [
                    {"kind": "segment", "points": [[-3, -2], [3, -2], [3, 2], [-3, 2], [-3, -2]]},
                    {"kind": "circle", "center": [1.5, 1.0], "radius": 0.3},
                ],
            }
        )
    )
    args = ["run", f"sim:{world}", "--particles", "3", "--duration", "6"]
    code, _, err = _run(capsys, *args, "--out", str(tmp_path / "a"))
    _assert_one_line_error(code, err)
    assert "--route 'x,y;x,y'" in err
    code, out, err = _run(capsys, *args, "--route", "1,0;1.5,-0.5", "--out", str(tmp_path / "b"))
    assert code == 0, err
    assert "ATE RMSE" in out
    code, _, err = _run(capsys, *args, "--route", "1,0;north", "--out", str(tmp_path / "c"))
    assert code == 2 and "waypoints 'x,y;x,y;...'" in err


# -- CARMEN logs written here ---------------------------------------------------------------


def _room_lines(scans: int, *, truepos: bool = False, scan_delay: float = 0.0) -> list[str]:
    """A CARMEN log of a robot driving 5 cm per step through tests/_room.py's room: an ODOM
    line (and with ``truepos`` a TRUEPOS line, the same pose) at 100 + 0.2 i s, then a 180-beam
    FLASER line of exact ranges, stamped ``scan_delay`` s later."""
    segs = room_segments()
    angles = -math.pi / 2 + np.arange(180) * (math.pi / 180)
    lines = []
    for i in range(scans):
        x, y, t = 1.0 + 0.05 * i, 2.5, 100.0 + 0.2 * i
        pose = f"{x:.6f} {y:.6f} 0.000000"
        lines.append(f"ODOM {pose} 0 0 0 {t:.6f} host {t:.6f}")
        if truepos:
            lines.append(f"TRUEPOS {pose} {pose} {t:.6f} host {t:.6f}")
        ranges = " ".join(f"{r:.3f}" for r in cast(segs, x, y, angles))
        ts = t + scan_delay
        lines.append(f"FLASER 180 {ranges} {pose} {pose} {ts:.6f} host {ts:.6f}")
    return lines


def _room_log(path: Path, scans: int = 20, **kwargs) -> Path:
    path.write_text("\n".join(_room_lines(scans, **kwargs)) + "\n")
    return path


def _room_robotlaser_log(path: Path, fov_deg: float, res_deg: float, scans: int = 20) -> Path:
    """:func:`_room_lines`' drive seen by a ROBOTLASER1 laser at the robot's origin, a fan of
    ``fov_deg`` centred ahead; its angles printed with %f, six decimals, as CARMEN's logger
    does."""
    segs = room_segments()
    start, res = math.radians(-fov_deg / 2), math.radians(res_deg)
    count = round(fov_deg / res_deg) + 1
    lines = []
    for i in range(scans):
        x, y, t = 1.0 + 0.05 * i, 2.5, 100.0 + 0.2 * i
        pose = f"{x:.6f} {y:.6f} 0.000000"
        ranges = " ".join(f"{r:.3f}" for r in cast(segs, x, y, start + np.arange(count) * res))
        lines.append(f"ODOM {pose} 0 0 0 {t:.6f} host {t:.6f}")
        lines.append(
            f"ROBOTLASER1 0 {start:f} {math.radians(fov_deg):f} {res:f} 30 0.01 0 {count} "
            f"{ranges} 0 {pose} {pose} 0 0 0.5 0.3 0.2 {t:.6f} host {t:.6f}"
        )
    path.write_text("\n".join(lines) + "\n")
    return path


_FAST = ("--particles", "2", "--threads", "1", "-q", "--no-figure", "--scan-latency", "0")


def test_outputs_are_written_when_stdout_is_closed(tmp_path):
    # `fusion-slam run LOG | head -1`: the reader may go away before anything is printed.
    log = _room_log(tmp_path / "room.clf", 20)
    truth = tmp_path / "truth.tum"  # the log's own poses, in TUM: stamp x y z qx qy qz qw
    truth.write_text(
        "".join(f"{100 + 0.2 * i:.6f} {1 + 0.05 * i} 2.5 0 0 0 0 1\n" for i in range(20))
    )
    out = tmp_path / "out"
    command = [sys.executable, "-m", "fusion_slam"]
    for argv in (
        ["run", str(log), *_FAST, "--out", str(out)],
        ["eval", str(log), "--truth", str(truth), "--json", str(tmp_path / "e.json")],
    ):
        reader, writer = os.pipe()
        os.close(reader)  # gone before the first line
        try:
            done = subprocess.run(
                command + argv, stdout=writer, stderr=subprocess.PIPE, text=True, timeout=120
            )
        finally:
            os.close(writer)
        assert done.returncode == 1, done.stderr  # the rest of stdout is lost, nothing else
        assert "Traceback" not in done.stderr and "error" not in done.stderr, done.stderr
    stamps, _ = read_tum(out / "trajectory.tum")
    assert stamps.size == 20
    summary = json.loads((out / "summary.json").read_text())
    assert {"trajectory.tum", "odometry.tum", "map.pgm", "summary.json"} <= set(summary["files"])
    assert json.loads((tmp_path / "e.json").read_text())["poses"] == 20


def test_a_scan_just_after_the_last_truepos_keeps_the_ground_truth(capsys, tmp_path):
    # Each FLASER 0.1 ms after its TRUEPOS: the last scan lies just outside the TRUEPOS span.
    log = _room_log(tmp_path / "truth.clf", 20, truepos=True, scan_delay=1e-4)
    out = tmp_path / "out"
    code, stdout, err = _run(capsys, "run", str(log), *_FAST, "--out", str(out))
    assert code == 0 and err == "", err
    assert "ATE RMSE" in stdout
    stamps, poses = read_tum(out / "truth.tum")
    assert stamps.size == 20
    # the robot drives 5 cm per 0.2 s along y = 2.5: the true pose at each scan's stamp
    expected_x = 1.0 + 0.05 * np.arange(20) + 0.25 * 1e-4
    np.testing.assert_allclose(poses[:, 0], expected_x, atol=1e-6)
    np.testing.assert_allclose(poses[:, 1:], [[2.5, 0.0]] * 20, atol=1e-6)


def test_skip_bad_lines_in_run_compare_and_eval(capsys, tmp_path):
    lines = _room_lines(20)
    bad = {5: lines[5].replace(" 2.500000 ", " 2.5x0000 ", 1), 11: lines[11][:40]}  # 2 FLASER
    assert all(lines[i].startswith("FLASER") for i in bad)
    log = tmp_path / "bad.clf"
    log.write_text("\n".join(bad.get(i, ln) for i, ln in enumerate(lines)) + "\n")
    truth = tmp_path / "truth.tum"
    truth.write_text(
        "".join(f"{100 + 0.2 * i:.6f} {1 + 0.05 * i} 2.5 0 0 0 0 1\n" for i in range(20))
    )
    code, _, err = _run(capsys, "run", str(log), *_FAST, "--out", str(tmp_path / "no"))
    _assert_one_line_error(code, err)
    assert "bad.clf:6: malformed FLASER line" in err
    kept = 20 - 2
    out = tmp_path / "run"
    code, _, err = _run(capsys, "run", str(log), *_FAST, "--out", str(out), "--skip-bad-lines")
    assert code == 0, err
    assert err.strip() == f"fusion-slam: warning: {log}: skipped 2 malformed line(s)"
    assert read_tum(out / "trajectory.tum")[0].size == kept
    description = json.loads((out / "summary.json").read_text())["input_description"]
    assert "2 malformed line(s) skipped" in description
    code, _, err = _run(
        capsys, "compare", str(log), "--methods", "gmapping", *_FAST, "--skip-bad-lines",
        "--out", str(tmp_path / "cmp"),
    )  # fmt: skip
    assert code == 0, err
    assert read_tum(tmp_path / "cmp" / "gmapping" / "trajectory.tum")[0].size == kept
    argv = ["eval", str(log), "--truth", str(truth), "--json", str(tmp_path / "e.json")]
    code, _, err = _run(capsys, *argv)
    _assert_one_line_error(code, err)
    code, stdout, err = _run(capsys, *argv, "--odometry", str(log), "--skip-bad-lines")
    assert code == 0, err
    assert f"{log}: {kept} poses" in stdout
    assert "skipped 2 malformed line(s)" in err
    # A cut-off last line is skipped with or without the option.
    cut = tmp_path / "cut.clf"
    cut.write_text("\n".join(lines) + "\n" + lines[-1][:100])  # line 41 of 2 x 20 + 1
    code, _, err = _run(capsys, "run", str(cut), *_FAST, "--out", str(tmp_path / "cut"))
    assert code == 0, err
    assert "cut.clf:41: the last line" in err and "cut short" in err
    assert read_tum(tmp_path / "cut" / "trajectory.tum")[0].size == 20


def test_a_robotlaser1_180_degree_fan_as_printed_gets_a_corrected_log(capsys, tmp_path):
    # 361 beams at 0.5°, printed 0.008727 rad (pi/360 = 0.0087266...): FLASER's 361-beam fan.
    log = _room_robotlaser_log(tmp_path / "rl1.clf", 180.0, 0.5)
    out = tmp_path / "out"
    code, _, err = _run(capsys, "run", str(log), *_FAST, "--out", str(out))
    assert code == 0 and err == "", err
    corrected = read_carmen(out / "corrected.clf")
    assert [s.stamp for s in corrected.scans] == [100.0 + 0.2 * i for i in range(20)]
    original = read_carmen(log).scans[0].laser
    assert corrected.scans[0].laser.count == original.count == 361
    # the FLASER reader's beam angles are the printed ones, to the print's precision
    np.testing.assert_allclose(corrected.scans[0].laser.angles(), original.angles(), atol=2e-4)


def test_a_missing_corrected_log_is_explained_once(capsys, tmp_path):
    log = _room_robotlaser_log(tmp_path / "rl1_270.clf", 270.0, 0.5)  # no FLASER fan
    code, _, err = _run(capsys, "run", str(log), *_FAST, "--out", str(tmp_path / "run"))
    assert code == 0, err
    assert not (tmp_path / "run" / "corrected.clf").exists()
    assert err.strip() == (
        "fusion-slam: warning: corrected.clf is not written: a FLASER line carries only a "
        "180° fan from -90° (541 beams at 0.3333° steps), and these scans' 541 beams start at "
        "-135.0000° with 0.5000° steps"
    )
    code, _, err = _run(
        capsys, "compare", str(log), "--methods", "rbpf,gmapping", *_FAST,
        "--out", str(tmp_path / "cmp"),
    )  # fmt: skip
    assert code == 0, err
    assert err.count("corrected.clf is not written") == 1, err
    assert not any((tmp_path / "cmp" / m / "corrected.clf").exists() for m in ("rbpf", "gmapping"))


# -- user mistakes ---------------------------------------------------------------------------


@pytest.fixture(scope="module")
def mistakes(tmp_path_factory):
    """Bad inputs beside a small valid CARMEN log (written here, so these cases need no
    shared data): 20 FLASER scans 0.1 m apart, stamps 100-101.9 s."""
    root = tmp_path_factory.mktemp("mistakes")
    log = root / "small.clf"
    ranges = " ".join(["2.0"] * 180)
    lines = []
    for i in range(20):
        pose = f"{0.1 * i:.3f} 0 0"  # the laser pose and the odometry pose
        lines.append(f"FLASER 180 {ranges} {pose} {pose} {100 + 0.1 * i:.6f} host {0.1 * i:.6f}\n")
    log.write_text("".join(lines))
    (root / "image.png").write_bytes(b"\x89PNG\r\n\x1a\n" + bytes(range(256)) * 4)
    (root / "bad.yaml").write_text("particles: [1\n")
    (root / "unknown.yaml").write_text("warp_drive: 9\n")
    (root / "twice.yaml").write_text("particles: 20\nparticles: 40\n")
    (root / "notes.txt").write_text("hello world\n")
    (root / "dangling").symlink_to(root / "nowhere")
    (root / "cmp").mkdir()
    (root / "cmp" / "fusion").write_text("a file where compare wants a directory\n")
    other = root / "other.relations"
    other.write_text("1.0 2.0 0.1 0 0 0 0 0.01\n")
    (root / "readme.tum").write_text("# A title\nSome prose, not poses.\n")
    return root, log


MISTAKES = [
    ["run", "{root}/missing.clf"],
    ["run", "{root}/image.png"],
    ["run", "{log}", "--particles", "0"],
    ["run", "{log}", "--particles", "many"],
    ["run", "{log}", "--method", "kalman"],
    ["run", "{log}", "--config", "{root}/bad.yaml"],
    ["run", "{log}", "--config", "{root}/unknown.yaml"],
    ["run", "{log}", "--config", "{root}/twice.yaml"],
    ["run", "{log}", "--config", "{root}/missing.yaml"],
    ["run", "{log}", "--set", "resolution=-1"],
    ["run", "{log}", "--set", "warp=1"],
    ["run", "{log}", "--scan-latency", "soon"],
    ["run", "{log}", "--set", "method=rbpf"],
    ["run", "{log}", "--scan-latency", "-0.1"],
    ["run", "{log}", "--scan-latency", "61"],
    ["run", "{log}", "--set", "alpha3=1e12"],
    ["run", "{log}", "--set", "sample_range_xy=1e300"],
    ["compare", "{log}", "--set", "motion_min_std_xy=1e300"],
    ["run", "{log}", "--relations", "{root}/missing.relations"],
    ["run", "{log}", "--relations", "{root}/notes.txt"],
    ["run", "{log}", "--relations", "{root}/other.relations"],
    ["run", "sim:atlantis"],
    ["run", "sim:office_loop", "--route", "nosuch"],
    ["run", "{log}", "--out", "{root}/notes.txt"],
    ["run", "{log}", "--out", "{root}/notes.txt/maps"],
    ["run", "{log}", "--out", "{root}/dangling"],
    ["compare", "{log}", "--methods", "rbpf,fusion", "--out", "{root}/cmp"],
    ["run"],
    ["explode"],
    [],
    ["compare", "{log}", "--methods", "rbpf,kalman"],
    ["compare", "{root}/missing.clf"],
    ["eval", "{root}/missing.tum", "--relations", "{root}/other.relations"],
    ["eval", "{root}/notes.txt", "--relations", "{root}/other.relations"],
    ["eval", "{root}/readme.tum", "--relations", "{root}/other.relations"],
    ["eval", "{log}"],
    ["eval", "{root}", "--relations", "{root}/other.relations"],
    ["eval", "{log}", "--truth", "{root}/missing.tum"],
    ["demo", "--particles", "-2"],
    ["demo", "--duration", "soon"],
]


@pytest.mark.parametrize("argv", MISTAKES, ids=[" ".join(a) or "(none)" for a in MISTAKES])
def test_user_mistakes_give_one_line(capsys, mistakes, argv):
    root, log = mistakes
    filled = [a.format(root=root, log=log) for a in argv]
    code, _, err = _run(capsys, *filled)
    _assert_one_line_error(code, err)


def test_a_resolution_too_fine_is_refused_naming_the_resolution(capsys, mistakes, tmp_path):
    # 1 µm cells: the map would need 10^11 tiles for one scan; this used to blame the odometry.
    root, log = mistakes
    tiny = tmp_path / "tiny.yaml"
    tiny.write_text("resolution: 1e-6\n")
    for option in (["--config", str(tiny)], ["--set", "resolution=1e-6"]):
        code, _, err = _run(capsys, "run", str(log), *_FAST, *option, "--out", str(tmp_path))
        _assert_one_line_error(code, err)
        assert "resolution must be at least 0.001 m (1 mm), got 1e-06 m" in err
        assert "odometry" not in err
    # A fine but real resolution, 1 mm, still runs.
    out = tmp_path / "mm"
    code, _, err = _run(
        capsys, "run", str(log), *_FAST, "--set", "resolution=0.001", "--out", str(out)
    )
    assert code == 0, err
    assert json.loads((out / "summary.json").read_text())["config"]["resolution"] == 0.001


def test_eval_of_prose_names_both_formats(capsys, mistakes):
    root, _ = mistakes
    code, _, err = _run(
        capsys, "eval", f"{root}/readme.tum", "--relations", f"{root}/other.relations"
    )
    _assert_one_line_error(code, err)
    assert "TUM" in err and "CARMEN" in err


@pytest.mark.parametrize("value", ["0", "-3"])
def test_particle_count_error_names_the_bound(capsys, value):
    code, _, err = _run(capsys, "run", "sim:turtlebot3_world", "--set", f"particles={value}")
    _assert_one_line_error(code, err)
    assert f"particles must be >= 1, got {value}" in err


def test_set_reads_exponent_floats(capsys):
    from fusion_slam.cli.options import parse_assignment

    assert parse_assignment("linear_update=1e-1") == ("linear_update", 0.1)
    assert parse_assignment("scan_latency=2E-3") == ("scan_latency", 0.002)
    assert parse_assignment("method=rbpf") == ("method", "rbpf")


def test_eval_on_a_directory_says_so(capsys, tmp_path):
    code, _, err = _run(capsys, "eval", str(tmp_path), "--truth", str(tmp_path / "t.tum"))
    _assert_one_line_error(code, err)
    assert "a directory, not a trajectory file" in err


def test_method_in_set_points_to_the_option(capsys):
    code, _, err = _run(capsys, "run", "sim:turtlebot3_world", "--set", "method=rbpf")
    _assert_one_line_error(code, err)
    assert "--method" in err and "run_pipeline" not in err


def test_run_help_lists_the_worlds(capsys):
    code, out, _ = _run(capsys, "run", "--help")
    assert code == 0
    flat = " ".join(out.split())
    for world in ("turtlebot3_world", "turtlebot3_house", "office_loop", "long_corridor"):
        assert world in flat


def test_plain_directory_is_not_taken_for_a_bag(capsys, tmp_path):
    (tmp_path / "outputs").mkdir()
    code, _, err = _run(capsys, "run", str(tmp_path / "outputs"))
    _assert_one_line_error(code, err)
    assert "not a ROS 2 bag (it has no metadata.yaml)" in err
    assert "rosbags" not in err


def test_mislabelled_compressed_log_says_so(capsys, tmp_path):
    fake = tmp_path / "log.clf.bz2"
    fake.write_text("hi\n")
    code, _, err = _run(capsys, "run", str(fake))
    _assert_one_line_error(code, err)
    assert "not bzip2-compressed" in err


def test_help_is_complete(capsys):
    code, out, _ = _run(capsys, "--help")
    assert code == 0
    for command in ("demo", "run", "eval", "compare"):
        assert command in out
    code, out, _ = _run(capsys, "run", "--help")
    assert code == 0
    for option in (
        "--method",
        "--particles",
        "--config",
        "--relations",
        "--out",
        "--seed",
        "--threads",
        "--align",
        "--quiet",
        "--progress",
        "--duration",
        "--skip-bad-lines",
    ):
        assert option in out, option


def test_console_script_subprocess(tmp_path):
    script = shutil.which("fusion-slam")
    command = [script] if script else [sys.executable, "-m", "fusion_slam"]
    missing = tmp_path / "missing.clf"
    done = subprocess.run(
        [*command, "run", str(missing)], capture_output=True, text=True, timeout=60
    )
    assert done.returncode == 1
    assert done.stderr.strip() == f"fusion-slam: error: input not found: {missing}"
    assert done.stdout == ""
    done = subprocess.run(
        [sys.executable, "-m", "fusion_slam", "--version"], capture_output=True, text=True
    )
    assert done.returncode == 0 and done.stdout.startswith("fusion-slam ")


def test_a_negative_first_number_after_route_or_laser_offset(capsys, tmp_path):
    from fusion_slam.cli import build_parser
    from fusion_slam.cli.options import attach_negative_values as _attach_negative_values

    argv = ["run", "sim:turtlebot3_world", "--route", "-2,-0.5;0,-1.5", "--seed", "-1"]
    assert _attach_negative_values(argv) == [
        "run", "sim:turtlebot3_world", "--route=-2,-0.5;0,-1.5", "--seed", "-1",
    ]  # fmt: skip
    args = build_parser().parse_args(_attach_negative_values(argv[:4]))
    assert args.route == [(-2.0, -0.5), (0.0, -1.5)]
    # after "--" nothing is rewritten
    assert _attach_negative_values(["--", "--route", "-1,0"]) == ["--", "--route", "-1,0"]
    code, out, err = _run(
        capsys, "run", "sim:turtlebot3_world", "--route", "-1.5,-0.5;-1.0,-0.5", *_FAST,
        "--out", str(tmp_path / "w"),
    )  # fmt: skip
    assert code == 0, err
    assert "(-1.5, -0.5)" in out


def test_demo_takes_the_config_files_particles_and_method(capsys, tmp_path):
    config = tmp_path / "demo.yaml"
    config.write_text("particles: 3\nmethod: gmapping\n")
    code, out, err = _run(
        capsys, "demo", "--config", str(config), "--duration", "3", "--no-figure", "-q",
        "--out", str(tmp_path / "d"),
    )  # fmt: skip
    assert code == 0, err
    assert "turtlebot3_house: gmapping filter, 3 particles" in out
    code, out, err = _run(
        capsys, "demo", "--config", str(config), "--method", "fusion", "--particles", "4",
        "--duration", "3", "--no-figure", "-q", "--out", str(tmp_path / "e"),
    )  # fmt: skip
    assert code == 0, err
    assert "turtlebot3_house: fusion filter, 4 particles" in out


def test_waypoints_the_simulated_robot_gives_up_on_are_named(capsys, tmp_path):
    # From the spawn (-2, -0.5) the straight line to (0, -1.5) runs into the pillar at
    # (-1.1, -1.1); the follower does not plan around it, so both later waypoints are skipped.
    code, _, err = _run(
        capsys, "run", "sim:turtlebot3_world", "--route=-2,-0.5;0,-1.5;1.5,0", *_FAST,
        "--out", str(tmp_path / "w"),
    )  # fmt: skip
    assert code == 0, err
    assert "gave up on 2 waypoint(s), (0, -1.5), (1.5, 0)" in err
