# ruff: noqa: F811 (the intel_excerpt fixture, imported, is every test's argument)
"""``fusion-slam run --save`` and ``--resume`` (issue 19): a log mapped in two parts, the
second resumed from the first's state file, gives the poses of the log mapped in one go."""

from __future__ import annotations

from pathlib import Path

import pytest

from fusion_slam.cli import main
from test_pipeline import intel_excerpt  # noqa: F401 (fixture)

HEAD_SCANS = 250
RUN = [
    "--particles",
    "6",
    "--scan-latency",
    "0",
    "--carmen-odometry",
    "as_logged",
    "--quiet",
    "--no-figure",
]


def _split(log: Path, scans: int, root: Path) -> tuple[Path, Path]:
    """The log cut after its ``scans``-th FLASER line; the second part keeps the PARAM lines."""
    head, tail = root / "head.clf", root / "tail.clf"
    seen = 0
    with open(log) as lines, open(head, "w") as h, open(tail, "w") as t:
        for line in lines:
            if line.startswith("FLASER"):
                seen += 1
            if line.startswith(("PARAM", "#")):
                h.write(line)
                t.write(line)
            elif seen <= scans and not (seen == scans and not line.startswith("FLASER")):
                h.write(line)
            else:
                t.write(line)
    return head, tail


def _poses(out: Path) -> list[str]:
    return [ln for ln in (out / "trajectory.tum").read_text().splitlines() if ln[:1] != "#"]


def test_a_log_mapped_in_two_parts_is_the_log_mapped_at_once(intel_excerpt, tmp_path, capsys):
    log, _ = intel_excerpt
    head, tail = _split(log, HEAD_SCANS, tmp_path)
    state = tmp_path / "head.fslam"
    assert main(["run", str(log), "--out", str(tmp_path / "whole"), *RUN]) == 0
    assert main(["run", str(head), "--out", str(tmp_path / "a"), "--save", str(state), *RUN]) == 0
    assert state.is_file()
    capsys.readouterr()
    resume = [a for a in RUN if a not in ("--particles", "6", "--scan-latency", "0")]
    assert (
        main(
            [
                "run",
                str(tail),
                "--out",
                str(tmp_path / "b"),
                "--resume",
                str(state),
                "--threads",
                "2",
                *resume,
            ]
        )
        == 0
    )
    # The second part goes on in the same clock and odometry frame: nothing was re-based.
    assert "saved filter's last one" not in capsys.readouterr().err
    whole = _poses(tmp_path / "whole")
    first, second = _poses(tmp_path / "a"), _poses(tmp_path / "b")
    assert len(first) == HEAD_SCANS and len(first) + len(second) == len(whole)
    assert second == whole[HEAD_SCANS:]


@pytest.mark.parametrize(
    "option",
    [
        ["--particles", "9"],
        ["--method", "rbpf"],
        ["--set", "resolution=0.1"],
        ["--scan-latency", "0.1"],
    ],
)
def test_options_that_would_change_a_resumed_filter_are_refused(
    intel_excerpt, tmp_path, capsys, option
):
    log, _ = intel_excerpt
    head, _ = _split(log, 20, tmp_path)
    state = tmp_path / "s.fslam"
    assert main(["run", str(head), "--out", str(tmp_path / "a"), "--save", str(state), *RUN]) == 0
    capsys.readouterr()
    code = main(
        ["run", str(head), "--out", str(tmp_path / "b"), "--resume", str(state), *option, "--quiet"]
    )
    err = capsys.readouterr().err
    assert code != 0 and "Traceback" not in err
    assert "--resume goes on with the saved filter's own configuration" in err
    assert option[0].split("=")[0] in err


def test_a_damaged_state_file_is_one_line_naming_it(intel_excerpt, tmp_path, capsys):
    log, _ = intel_excerpt
    bad = tmp_path / "bad.fslam"
    bad.write_bytes(b"FSLAMST\x1a" + bytes(5))
    code = main(["run", str(log), "--out", str(tmp_path / "b"), "--resume", str(bad), "--quiet"])
    err = capsys.readouterr().err.strip()
    assert code != 0 and err.count("\n") == 0
    assert str(bad) in err and "truncated" in err


def test_a_new_recording_starts_where_the_filter_left_off():
    import math

    import numpy as np

    from _room import LASER, room_segments, scan
    from fusion_slam import FusionSlam, SlamConfig
    from fusion_slam.pipeline.resume import continuation

    slam = FusionSlam(SlamConfig(particles=2, threads=1), LASER)
    ranges = scan(room_segments(), (2.0, 1.0, 0.5))
    slam.step(ranges, (2.0, 1.0, 0.5), stamp=100.0)
    # The same frame, later stamps: nothing changes.
    same = continuation(slam, 101.0, (2.3, 1.1, 0.6))
    assert same.stamp_shift_s == 0.0 and same.odometry_transform is None and same.notes() == []
    # A new recording: odometry reset to the origin, its clock starting at 0.
    new = continuation(slam, 0.0, (0.0, 0.0, 0.0))
    assert new.stamp_shift_s == 100.0
    np.testing.assert_allclose(new.stamps(np.array([0.0, 0.5])), [100.0, 100.5])
    np.testing.assert_allclose(new.odometry((0.0, 0.0, 0.0)), (2.0, 1.0, 0.5), atol=1e-12)
    # One metre ahead in the new frame is one metre ahead along the saved heading.
    x, y, th = new.odometry((1.0, 0.0, 0.0))
    assert (x, y, th) == pytest.approx((2.0 + math.cos(0.5), 1.0 + math.sin(0.5), 0.5))
    assert len(new.notes()) == 2


def _room_source(start: int, stop: int):
    """The room loop of tests/_room.py (360 beams, drifting odometry, truth) as a Source."""
    import numpy as np

    from _room import LASER, drive, room_segments, scan
    from fusion_slam.io.records import LaserScanRecord
    from fusion_slam.pipeline.sources import Source

    truth, odom = drive()
    segs = room_segments()
    scans = [
        LaserScanRecord(
            stamp=0.2 * i,
            ranges=scan(segs, tuple(truth[i])).astype(np.float32),
            odom=tuple(odom[i]),
            laser=LASER,
            truth=tuple(truth[i]),
        )
        for i in range(start, stop)
    ]
    rows = np.column_stack([[s.stamp for s in scans], odom[start:stop]])
    return Source(
        name=f"room[{start}:{stop}]",
        kind="carmen",
        scans=scans,
        laser=LASER,
        odometry=rows,
        truth=truth[start:stop],
        scan_latency=0.0,
    )


def test_a_resumed_run_draws_the_loops_it_closed_across_both_parts(tmp_path):
    # The room loop closes at steps 188 and 196 onto step 0 (tests/test_state_file.py): saved
    # at 150, the resumed part's closures reach back into the saved part, and map.png must
    # still be drawn (it once indexed this part's poses with the whole run's steps).
    from fusion_slam.cli.output import write
    from fusion_slam.pipeline import run_pipeline

    state = tmp_path / "st" / "room.fslam"
    kwargs = dict(
        particles=8, seed=3, threads=1, overrides={"linear_update": 0.3, "angular_update": 0.3}
    )
    run_pipeline(_room_source(0, 150), save=state, **kwargs)
    assert state.is_file()  # its folder was created
    result = run_pipeline(_room_source(150, 203), resume=state, threads=1)
    assert result.poses.shape == (53, 3)
    assert result.loop_closures and min(c.from_step for c in result.loop_closures) < 150
    assert len(result.loop_closure_links) == len(result.loop_closures)
    with pytest.warns(UserWarning, match="corrected.clf is not written"):  # a 360-beam laser
        written = write(result, tmp_path / "out", figure=True)
    assert written["figure"].is_file()
