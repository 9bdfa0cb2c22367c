"""What a new user tripped over (issue 20): silent piped runs, the progress bar's last count,
CARMEN messages that do not say how to go on, and outputs written into the current folder."""

from __future__ import annotations

import bz2
import json
import re
from pathlib import Path

import pytest

from fusion_slam.cli import main
from fusion_slam.pipeline import run as pipeline_run
from test_cli import _FAST, _room_lines

SIM = ("sim:turtlebot3_world", "--duration", "6", "--particles", "2", "--no-figure")


def test_a_piped_run_prints_progress_lines(
    capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch, tmp_path: Path
) -> None:
    # capsys is not a terminal: no bar, but a line every PROGRESS_LINE_EVERY_S (0 here).
    monkeypatch.setattr(pipeline_run, "PROGRESS_LINE_EVERY_S", 0.0)
    assert main(["run", *SIM, "--out", str(tmp_path / "a")]) == 0
    captured = capsys.readouterr()
    lines = [ln for ln in captured.err.splitlines() if " scans (" in ln]
    summary = json.loads((tmp_path / "a" / "summary.json").read_text())
    assert len(lines) == summary["scans"]
    last = re.match(r"fusion: (\d+)/(\d+) scans \(100 %\), (\d+) processed, \d+ s", lines[-1])
    assert last, lines[-1]
    # Its last line's counts are the result's.
    assert int(last[1]) == int(last[2]) == summary["scans"]
    assert int(last[3]) == summary["processed_scans"]
    # --quiet: none.
    assert main(["run", *SIM, "-q", "--out", str(tmp_path / "b")]) == 0
    assert " scans (" not in capsys.readouterr().err


def test_the_bar_ends_at_the_results_count(monkeypatch: pytest.MonkeyPatch) -> None:
    import tqdm  # run_filter imports tqdm.tqdm when it runs

    seen: list[dict] = []

    class Recording(tqdm.tqdm):  # type: ignore[misc]
        def set_postfix(self, *args: object, **kwargs: object) -> None:
            seen.append(dict(kwargs))
            super().set_postfix(*args, **kwargs)

    monkeypatch.setattr(tqdm, "tqdm", Recording)
    result = pipeline_run.run_pipeline(
        "sim:turtlebot3_world", particles=2, duration=6, progress="bar"
    )
    assert seen[-1]["processed"] == result.processed_scans


def test_a_malformed_line_says_how_to_skip_it(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    lines = _room_lines(10)
    lines[4] = lines[4].replace(" 2.500000 ", " 2.5x0000 ", 1)
    log = tmp_path / "bad.clf"
    log.write_text("\n".join(lines) + "\n")
    assert main(["run", str(log), *_FAST, "--out", str(tmp_path / "o")]) == 1
    err = capsys.readouterr().err
    assert "bad.clf:5: malformed" in err and "--skip-bad-lines" in err


def test_a_cut_bz2_names_where_and_how_to_go_on(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    data = bz2.compress(("\n".join(_room_lines(400)) + "\n").encode())
    # Cut inside the only block: no line can be read at all.
    cut = tmp_path / "cut.clf.bz2"
    cut.write_bytes(data[: len(data) // 2])
    assert main(["run", str(cut), *_FAST, "--out", str(tmp_path / "o")]) == 1
    err = capsys.readouterr().err
    assert "before its first complete line" in err and "after line 0" not in err
    # Two streams, the second cut: the first stream's lines can be kept.
    first = bz2.compress(("\n".join(_room_lines(20)) + "\n").encode())
    cut.write_bytes(first + data[: len(data) // 2])
    assert main(["run", str(cut), *_FAST, "--out", str(tmp_path / "o")]) == 1
    err = capsys.readouterr().err
    assert re.search(r"after line [1-9]\d*: .*--skip-bad-lines .* keeps the lines before", err)


def test_without_out_a_run_gets_its_own_folder(
    capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch, tmp_path: Path
) -> None:
    monkeypatch.chdir(tmp_path)
    assert main(["run", *SIM, "-q"]) == 0
    assert main(["run", *SIM, "-q"]) == 0
    folders = sorted(p.name for p in (tmp_path / "runs").iterdir())
    assert len(folders) == 2, folders
    assert all(re.fullmatch(r"turtlebot3_world-\d{8}-\d{6}(-\d+)?", f) for f in folders)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["runs"]
    for f in folders:
        assert (tmp_path / "runs" / f / "summary.json").is_file()
    assert f"outputs in runs/{folders[-1]}" in capsys.readouterr().out
