"""The files a pipeline run leaves in its output directory.

| file | what |
|---|---|
| ``trajectory.tum`` | estimated pose of every scan (TUM format; stamps as recorded) |
| ``odometry.tum`` | the raw odometry of every scan, from the same start pose |
| ``truth.tum`` | the true pose of every scan (only with ground truth) |
| ``corrected.clf`` | CARMEN log of the scans with the corrected poses (original stamps); |
|  | only for a FLASER beam geometry (180° fans), the only one its FLASER lines can carry; |
|  | for a CARMEN input, a warning says why not |
| ``map.pgm``, ``map.yaml`` | the best particle's map, ROS map_server format |
| ``map.png`` | the map with the estimated (and true, and odometry) trajectory |
| ``diagnostics.csv`` | the filter's per-step diagnostics |
| ``summary.json`` | input, method, particles, scans, processed_scans, wall_time_s, |
|  | ms_per_processed_scan, peak_rss_mb, diagnostics summary, config, and the metrics |
|  | (strict JSON: a NaN or infinite value, e.g. ``temporal_update: .inf``, is ``null``) |
"""

from __future__ import annotations

import json
import math
import os
import warnings
from collections.abc import Collection
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from fusion_slam.io.carmen import flaser_laser_spec, is_flaser_fan, write_carmen_corrected
from fusion_slam.io.tum import write_tum
from fusion_slam.laser import LaserSpec
from fusion_slam.pipeline.report import jsonable, map_accuracy_dict, metrics_dict

if TYPE_CHECKING:
    from fusion_slam.pipeline.run import PipelineResult

__all__ = [
    "OUTPUT_ROLES",
    "summary_dict",
    "write_summary",
    "write_outputs",
    "write_diagnostics_csv",
]


def _not_flaser_reason(laser: LaserSpec) -> str:
    assumed = flaser_laser_spec(laser.count)
    return (
        f"a FLASER line carries only a 180° fan from -90° ({laser.count} beams at "
        f"{math.degrees(assumed.angle_increment):.4f}° steps), and these scans' {laser.count} "
        f"beams start at {math.degrees(laser.angle_min):.4f}° with "
        f"{math.degrees(laser.angle_increment):.4f}° steps"
    )


def summary_dict(result: PipelineResult) -> dict[str, Any]:
    """What ``summary.json`` holds, as plain JSON-ready data (NaN → ``None``)."""
    summary: dict[str, Any] = {
        "input": result.source.name,
        "input_kind": result.source.kind,
        "input_description": result.source.description,
        "method": result.method,
        "particles": result.config.particles,
        "seed": result.config.seed,
        "threads": result.config.threads,
        "scans": result.scans,
        "processed_scans": result.processed_scans,
        "wall_time_s": result.wall_time_s,
        "ms_per_processed_scan": result.ms_per_processed_scan,
        "peak_rss_mb": result.peak_rss_mb,
        "map_memory_mb": result.map_memory_mb,
        "map_cells": [result.grid.width, result.grid.height],
        "diagnostics": result.diagnostics.summary(),
        "scan_latency_s": result.config.scan_latency,
        "scan_latency_estimate": _latency_dict(result),
    }
    summary.update(metrics_dict(result.metrics))
    summary.update(metrics_dict(result.odometry_metrics, prefix="odometry_"))
    if result.map_accuracy is not None:
        summary["map_accuracy"] = map_accuracy_dict(result.map_accuracy)
    summary["config"] = result.config.to_dict()
    return jsonable(summary)


def _latency_dict(result: PipelineResult) -> dict[str, Any] | None:
    """The scan latency estimate the run used, or ``None`` when the latency was given."""
    e = result.latency_estimate
    if e is None:
        return None
    best = float(np.min(e.disagreement)) if e.disagreement.size else None
    return {
        "seconds": e.seconds,
        "scan_pairs": e.pairs,
        "reason_zero": e.reason or None,
        "heading_disagreement_at_0_deg": (
            math.degrees(float(e.disagreement[0])) if e.disagreement.size else None
        ),
        "heading_disagreement_min_deg": None if best is None else math.degrees(best),
    }


def write_summary(path: str | os.PathLike[str], summary: dict[str, Any]) -> Path:
    """Writes ``summary`` as indented strict JSON."""
    Path(path).write_text(json.dumps(summary, indent=2, allow_nan=False) + "\n", encoding="utf-8")
    return Path(path)


def write_diagnostics_csv(path: str | os.PathLike[str], result: PipelineResult) -> Path:
    """One row per step: stamp (s, as recorded) and every diagnostics field."""
    columns = result.diagnostics.arrays()
    names = list(columns)
    table = np.column_stack(
        [result.stamps] + [np.asarray(columns[n], dtype=np.float64) for n in names]
    )
    np.savetxt(
        path,
        table,
        delimiter=",",
        header=",".join(["stamp", *names]),
        comments="",
        fmt=["%.6f"] + ["%.9g"] * len(names),
    )
    return Path(path)


OUTPUT_ROLES = (
    "trajectory",
    "odometry",
    "truth",
    "corrected",
    "map",
    "map_yaml",
    "figure",
    "diagnostics",
    "summary",
)
"""The files :func:`write_outputs` can write, by role (``map`` and ``map_yaml`` go together)."""

OUTPUT_FILE_NAMES = (
    "trajectory.tum",
    "odometry.tum",
    "truth.tum",
    "corrected.clf",
    "map.pgm",
    "map.yaml",
    "map.png",
    "diagnostics.csv",
    "summary.json",
)
"""The names of those files."""


def _files_of_earlier_run(summary: Path) -> set[str]:
    """The file names an earlier run's ``summary.json`` lists (none if it cannot be read)."""
    try:
        files = json.loads(summary.read_text()).get("files", [])
    except (OSError, ValueError, AttributeError):
        return set()
    return {f for f in files if isinstance(f, str)} if isinstance(files, list) else set()


def write_outputs(
    result: PipelineResult,
    out_dir: str | os.PathLike[str],
    *,
    figure: bool = True,
    files: Collection[str] | None = None,
) -> dict[str, Path]:
    """Writes the output files of ``result`` into ``out_dir`` (created if needed; see the
    module docs).

    Args:
        result: the run.
        out_dir: the directory.
        figure: ``False`` skips ``map.png``.
        files: the roles to write (see :data:`OUTPUT_ROLES`); ``None`` = all.

    Returns:
        role → path of every file written.
    """
    from fusion_slam.plotting import MapPanel, save_map_figure

    wanted = set(OUTPUT_ROLES if files is None else files)
    unknown = wanted - set(OUTPUT_ROLES)
    if unknown:
        raise ValueError(f"unknown output roles {sorted(unknown)}; known: {OUTPUT_ROLES}")
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    earlier = _files_of_earlier_run(out / "summary.json")
    written: dict[str, Path] = {}
    stamps = result.stamps
    truth = result.source.truth
    if "trajectory" in wanted:
        written["trajectory"] = out / "trajectory.tum"
        write_tum(written["trajectory"], stamps, result.poses)
    if "odometry" in wanted:
        written["odometry"] = out / "odometry.tum"
        write_tum(written["odometry"], stamps, result.odometry)
    if "truth" in wanted and truth is not None:
        written["truth"] = out / "truth.tum"
        write_tum(written["truth"], stamps, truth)
    if (
        "corrected" in wanted
        and not result.source.laser_changes
        and is_flaser_fan(result.source.laser)
    ):
        written["corrected"] = out / "corrected.clf"
        write_carmen_corrected(
            written["corrected"],
            stamps,
            result.poses,
            result.source.scans,
            laser_offset=result.source.laser.offset,
        )
    elif "corrected" in wanted and result.source.kind == "carmen":
        # Only a CARMEN input leads a user to expect a CARMEN log back.
        reason = (
            f"the laser geometry changes at {result.source.laser_changes} scans, and a FLASER "
            "line has one fan per beam count"
            if result.source.laser_changes
            else _not_flaser_reason(result.source.laser)
        )
        warnings.warn(f"corrected.clf is not written: {reason}", UserWarning, stacklevel=2)
    empty_map = result.grid.data.size == 0
    if empty_map and wanted & {"map", "map_yaml", "figure"}:
        warnings.warn(
            "the map is empty (no scan had a return): map.pgm, map.yaml and map.png were not "
            "written",
            UserWarning,
            stacklevel=2,
        )
    if ("map" in wanted or "map_yaml" in wanted) and not empty_map:
        written["map"], written["map_yaml"] = result.grid.save(out / "map")
    if figure and "figure" in wanted and not empty_map:
        tracks: dict[str, np.ndarray] = {"odometry": result.odometry}
        if truth is not None:
            tracks["true"] = truth
        tracks[f"{result.method} estimate"] = result.poses
        links = list(result.loop_closure_links)
        written["figure"] = save_map_figure(
            out / "map.png",
            MapPanel(
                f"{result.method}, {result.config.particles} particles — {result.source.name}",
                result.grid,
                tracks,
                links,
            ),
        )
    if "diagnostics" in wanted:
        written["diagnostics"] = write_diagnostics_csv(out / "diagnostics.csv", result)
    if "summary" in wanted:
        summary = summary_dict(result)
        summary["files"] = sorted([p.name for p in written.values()] + ["summary.json"])
        written["summary"] = write_summary(out / "summary.json", summary)
    # A file an earlier run into this directory wrote (its summary.json lists it) that this
    # run did not (a map.png after --no-figure, a truth.tum after a run without ground truth)
    # would be read as this run's. Files the earlier summary does not list are not touched.
    stale = sorted(
        name
        for name in earlier & set(OUTPUT_FILE_NAMES)
        if (out / name).is_file() and out / name not in written.values()
    )
    for name in stale:
        (out / name).unlink()
    if stale:
        warnings.warn(
            f"removed {', '.join(stale)} in {out}, left by an earlier run (this run writes "
            "no such file)",
            UserWarning,
            stacklevel=2,
        )
    return written
