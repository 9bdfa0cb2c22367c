"""``fusion-slam sweep``: the grid, the rows, resuming, the report, on a real Dask cluster."""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path

import pytest

from fusion_slam.cli import main
from fusion_slam.pipeline import run_pipeline
from fusion_slam.pipeline.sweep import (
    Variant,
    cell_stats,
    expand_grid,
    iter_seeds,
    load_rows,
    paired_difference,
    primary_error,
    relations_beside,
    run_sweep,
    set_grid,
    sweep_report,
)
from test_cli import _room_lines

pytest.importorskip("distributed")

WORLD = "sim:turtlebot3_world"
DURATION = 8.0


def test_the_grid_is_every_combination_and_a_run_is_named_by_its_parameters() -> None:
    combos = set_grid([("kernel_size", [1, 2]), ("loop_closure", [False])])
    assert combos == [
        {"kernel_size": 1, "loop_closure": False},
        {"kernel_size": 2, "loop_closure": False},
    ]
    variants = [Variant.of(m, c) for m in ("rbpf", "fusion") for c in combos]
    assert variants[3].label == "fusion kernel_size=2 loop_closure=false"
    runs = expand_grid(["sim:a", "sim:b"], variants, [0, 1, 2], 10)
    assert len(runs) == 2 * 4 * 3
    assert len({r.run_id for r in runs}) == len(runs)
    # The same parameters give the same id whatever the label; another seed another id.
    again = expand_grid(["sim:a"], [Variant.of("rbpf", combos[0], label="x")], [0], 10)[0]
    assert again.run_id == runs[0].run_id
    assert runs[0].run_id != runs[1].run_id
    with pytest.raises(ValueError, match="twice"):
        set_grid([("a", [1]), ("a", [2])])
    with pytest.raises(ValueError, match="same label"):
        expand_grid(["sim:a"], [Variant.of("rbpf"), Variant.of("rbpf")], [0], 10)


def test_seed_lists_and_relations_beside_a_log(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    assert list(iter_seeds("0-3, 7,9-9")) == [0, 1, 2, 3, 7, 9]
    with pytest.raises(ValueError, match="empty"):
        list(iter_seeds("5-2"))
    log = tmp_path / "aces.clf.bz2"
    log.touch()
    assert relations_beside(str(log)) is None
    (tmp_path / "aces.relations").touch()
    assert relations_beside(str(log)) == str(tmp_path / "aces.relations")
    assert relations_beside(WORLD) is None
    # A log given by a relative path is the same run as by its absolute path.
    monkeypatch.chdir(tmp_path)
    (relative,) = expand_grid(["aces.clf.bz2"], [Variant.of("rbpf")], [0], 3)
    (absolute,) = expand_grid([str(log)], [Variant.of("rbpf")], [0], 3)
    assert relative.run_id == absolute.run_id
    assert relative.relations == str(tmp_path / "aces.relations")


def _row(variant: str, seed: int, error: float | None, status: str = "ok") -> dict:
    row = {"input": "log", "variant": variant, "seed": seed, "status": status}
    if error is not None:
        row["relations.translational_m.mean"] = error
    return row


def test_the_report_counts_failed_runs_and_pairs_seeds() -> None:
    rows = [
        _row("a", 0, 0.10),
        _row("a", 1, 0.20),
        _row("a", 2, 0.03),
        _row("b", 0, 0.15),
        _row("b", 1, 0.10),
        _row("b", 2, None, status="error"),
    ]
    a, b = cell_stats(rows, threshold=0.1)
    assert (a.seeds, a.over, a.failed_runs) == ((0, 1, 2), 1, 0)
    assert math.isclose(a.mean, 0.11) and a.median == 0.10 and a.worst == 0.20
    assert (b.seeds, b.over, b.failed_runs) == ((0, 1), 1, 1)
    # b − a over seeds 0 and 1: +0.05 and −0.10; mean −0.025, standard error 0.075.
    d, se, n = paired_difference(a, b)
    assert n == 2 and math.isclose(d, -0.025) and math.isclose(se, 0.075)
    text, _ = sweep_report(rows, threshold=0.1)
    assert "| a | 0–2 (3) | 0 | 1 | 0.1100 | 0.1000 | 0.2000 |" in text
    assert "b − a: -0.0250 ± 0.0750 m over 2 seeds" in text
    assert primary_error({"ate.translational_m.rmse": 0.2}) == ("ATE RMSE [m]", 0.2)
    assert primary_error({"relations.translational_m.mean": None}) is None


def test_a_sweep_runs_on_dask_writes_a_row_per_run_and_resumes(tmp_path: Path) -> None:
    out = tmp_path / "sweep"
    runs = expand_grid(
        [WORLD], [Variant.of("rbpf"), Variant.of("gmapping")], [0, 1], 3, {"duration": DURATION}
    )
    seen: list[int] = []
    rows = run_sweep(runs, out, workers=2, on_row=lambda row, done, total: seen.append(done))
    assert seen == [1, 2, 3, 4]
    assert [r["status"] for r in rows] == ["ok"] * 4
    assert len((out / "runs.jsonl").read_text().splitlines()) == 4
    assert (out / "runs.csv").read_text().count("\n") == 5
    # A log's row is named by the log's name, its summary's input kept as "source".
    log = tmp_path / "room.clf"
    log.write_text("\n".join(_room_lines(30)) + "\n")
    (log_row,) = run_sweep(expand_grid([str(log)], [Variant.of("rbpf")], [0], 2), tmp_path / "l")
    assert (log_row["status"], log_row["input"], log_row["source"]) == ("ok", "room", str(log))
    # Each row holds the run's own summary: the same run in this process gives the same ATE.
    direct = run_pipeline(WORLD, method="gmapping", particles=3, seed=1, duration=DURATION)
    row = next(r for r in rows if r["variant"] == "gmapping" and r["seed"] == 1)
    assert row["ate.translational_m.rmse"] == direct.metrics.ate.rmse
    assert row["processed_scans"] == direct.processed_scans
    assert (out / "runs" / "sim_turtlebot3_world" / "gmapping" / "s1" / "summary.json").is_file()
    # Again with the same grid: nothing runs.
    seen.clear()
    assert run_sweep(runs, out, workers=2, on_row=lambda *a: seen.append(1)) == rows
    assert seen == []
    # An interruption that cut the last line: that run is done again, and only that one.
    lines = (out / "runs.jsonl").read_text().splitlines()
    (out / "runs.jsonl").write_text("\n".join(lines[:-1]) + "\n" + lines[-1][:40])
    again = run_sweep(runs, out, workers=2, on_row=lambda *a: seen.append(1))
    assert seen == [1]
    assert [r["ate.translational_m.rmse"] for r in again] == [
        r["ate.translational_m.rmse"] for r in rows
    ]


def test_the_command_reports_and_a_failing_run_does_not_stop_the_sweep(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    bad = tmp_path / "broken.clf"
    bad.write_text("this is not a CARMEN log\n")
    out = tmp_path / "cli"
    code = main(
        ["sweep", WORLD, str(bad), "--methods", "rbpf", "--seeds", "0-1", "--particles", "3"]
        + ["--duration", str(DURATION), "--workers", "2", "--out", str(out)]
    )
    assert code == 0
    printed = capsys.readouterr()
    assert "### sim:turtlebot3_world" in printed.out and "### broken" in printed.out
    assert "| rbpf | none (0) | 2 |" in printed.out  # both runs of the bad input failed
    rows = load_rows(out)
    failed = [r for r in rows if r["status"] == "error"]
    assert len(failed) == 2 and all("broken.clf" in r["error"] for r in failed)
    assert (out / "sweep.md").is_file() and (out / "sweep.png").is_file()
    summary = json.loads(
        (out / "runs" / "sim_turtlebot3_world" / "rbpf" / "s0" / "summary.json").read_text()
    )
    assert summary["seed"] == 0


def test_bad_arguments_fail_before_any_run(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "x"
    assert main(["sweep", WORLD, "--set", "kernel_size=1,-4", "--out", str(out)]) == 1
    assert "kernel_size" in capsys.readouterr().err
    assert main(["sweep", str(tmp_path / "missing.clf"), "--out", str(out)]) == 1
    assert "does not exist" in capsys.readouterr().err
    assert main(["sweep", WORLD, "--seeds", "3-1", "--out", str(out)]) == 2
    assert not out.exists()


def test_without_dask_the_message_says_what_to_install(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setitem(sys.modules, "distributed", None)
    runs = expand_grid([WORLD], [Variant.of("rbpf")], [0], 3, {"duration": DURATION})
    with pytest.raises(ImportError, match=r"fusion-slam\[sweep\]"):
        run_sweep(runs, tmp_path / "s")


def test_an_existing_cluster_is_reached_by_its_address(tmp_path: Path) -> None:
    from distributed import LocalCluster

    with LocalCluster(
        n_workers=1, threads_per_worker=1, processes=False, dashboard_address=":0"
    ) as cluster:
        runs = expand_grid([WORLD], [Variant.of("rbpf")], [3], 3, {"duration": DURATION})
        (row,) = run_sweep(runs, tmp_path / "s", scheduler=cluster.scheduler_address)
        assert row["status"] == "ok" and row["seed"] == 3
        # The cluster is the caller's: the sweep leaves it running.
        assert cluster.status.name == "running"
