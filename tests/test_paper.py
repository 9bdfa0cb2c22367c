"""``fusion-slam paper``: the document's tables come from the sweep's rows."""

from __future__ import annotations

import json
import statistics
from pathlib import Path

import pytest

from fusion_slam.cli import main
from fusion_slam.pipeline.paper import PAPER_TABLE1_S, PAPER_VARIANTS, paper_plan

pytest.importorskip("distributed")


def test_the_plan_is_the_papers_filters_on_both_worlds_and_the_logs(tmp_path: Path) -> None:
    labels = [v.label for v in PAPER_VARIANTS]
    assert labels[:3] == ["rbpf", "gmapping", "fusion"]
    assert all(dict(v.overrides)["loop_closure"] is False for v in PAPER_VARIANTS)
    assert dict(PAPER_VARIANTS[3].overrides)["fused_proposal"] is False
    assert dict(PAPER_VARIANTS[4].overrides)["fused_weight"] is False
    assert dict(PAPER_VARIANTS[5].overrides)["fused_resampling"] is False
    (tmp_path / "intel.clf.bz2").touch()
    plan = paper_plan(sim_seeds=range(10), log_seeds=[0, 1], data=tmp_path)
    assert plan.log_inputs == [str(tmp_path / "intel.clf.bz2")]  # aces is not there
    assert len(plan.runs) == 2 * 6 * 10 + 1 * 6 * 2
    with_lc = paper_plan(sim_seeds=[0], log_seeds=[], data=None, loop_closure_row=True)
    assert [v.label for v in with_lc.variants][-1] == "fusion + loop closure"
    assert len(with_lc.runs) == 2 * 7
    assert not paper_plan(sim_seeds=[0], log_seeds=[], data=tmp_path).log_inputs


def test_the_document_holds_table_1_the_ablation_and_the_figures(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    out, doc = tmp_path / "paper", tmp_path / "docs" / "PAPER.md"
    argv = ["paper", "--sim-seeds", "0-1", "--no-logs", "--particles", "3", "--workers", "2"]
    # --quick's route length is too long for a test: the plan's duration is set directly.
    from fusion_slam.cli import paper as paper_cli

    monkeypatch.setattr(paper_cli, "QUICK_SECONDS", 12.0)
    assert main([*argv, "--quick", "--out", str(out), "--doc", str(doc), "-q"]) == 0
    assert "wrote" in capsys.readouterr().out
    text = doc.read_text()
    for heading in (
        "## Where the claims hold here",
        "## Table 1, redone",
        "## Accuracy",
        "## Ablation",
        "## The maps",
        "## N_e and SV over time",
    ):
        assert heading in text
    assert (doc.parent / "images" / "paper_maps.png").is_file()
    assert (doc.parent / "images" / "paper_neff_sv.png").is_file()
    rows = [json.loads(line) for line in (out / "runs.jsonl").read_text().splitlines()]
    assert len(rows) == 2 * 6 * 2 and all(r["status"] == "ok" for r in rows)
    # Table 1's fusion row on the house: the mean of the rows' own figures.
    house = [r for r in rows if r["input"] == "sim:turtlebot3_house" and r["variant"] == "fusion"]
    wall = statistics.fmean(r["wall_time_s"] for r in house)
    ms = statistics.fmean(r["ms_per_processed_scan"] for r in house)
    row = f"| sim:turtlebot3_house | fusion | {wall:.1f} | {ms:.1f} |"
    assert row in text and f"fusion {PAPER_TABLE1_S['fusion']:.2f} s" in text
    # The ablation's F2 row: the paired ATE difference over the two seeds.
    by = {
        (r["variant"], r["seed"]): r["ate.translational_m.rmse"]
        for r in rows
        if r["input"] == "sim:office_loop"
    }
    d = [by[("fusion, F2 off", s)] - by[("fusion", s)] for s in (0, 1)]
    se = statistics.stdev(d) / 2**0.5
    assert f"| sim:office_loop | F2 | {statistics.fmean(d):+.4f} ± {se:.4f} m |" in text
