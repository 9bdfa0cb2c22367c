"""The files a pipeline run leaves in its output directory.

| file | what |
|---|---|
| ``trajectory.tum`` | estimated pose of every scan (TUM format; stamps as recorded) |
| ``odometry.tum`` | the raw odometry of every scan, from the same start pose |
| ``truth.tum`` | the true pose of every scan (only with ground truth) |
| ``corrected.clf`` | CARMEN log of the scans with the corrected poses (original stamps) |
| ``map.pgm``, ``map.yaml`` | the best particle's map, ROS map_server format |
| ``map.png`` | the map with the estimated (and true, and odometry) trajectory |
| ``diagnostics.csv`` | the filter's per-step diagnostics |
| ``summary.json`` | input, method, particles, scans, processed_scans, wall_time_s, |
|  | ms_per_processed_scan, peak_rss_mb, diagnostics summary, config, and the metrics |
"""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from fusion_slam.io.carmen import write_carmen_corrected
from fusion_slam.io.tum import write_tum

if TYPE_CHECKING:
    from fusion_slam.pipeline.run import PipelineResult

__all__ = ["summary_dict", "write_summary", "write_outputs", "write_diagnostics_csv"]


def summary_dict(result: PipelineResult) -> dict[str, Any]:
    """What ``summary.json`` holds, as plain JSON-ready data (NaN → ``None``)."""
    from fusion_slam.pipeline.report import jsonable, map_accuracy_dict, metrics_dict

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
    }
    summary.update(metrics_dict(result.metrics))
    summary.update(metrics_dict(result.odometry_metrics, prefix="odometry_"))
    if result.map_accuracy is not None:
        summary["map_accuracy"] = map_accuracy_dict(result.map_accuracy)
    summary["config"] = result.config.to_dict()
    return jsonable(summary)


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


def write_outputs(
    result: PipelineResult, out_dir: str | os.PathLike[str], *, figure: bool = True
) -> dict[str, Path]:
    """Writes every output file of ``result`` into ``out_dir`` (created if needed; see the
    module docs). ``figure=False`` skips ``map.png``. Returns file role → path."""
    from fusion_slam.plotting import MapPanel, save_map_figure

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    files: dict[str, Path] = {}
    stamps = result.stamps
    files["trajectory"] = out / "trajectory.tum"
    write_tum(files["trajectory"], stamps, result.poses)
    files["odometry"] = out / "odometry.tum"
    write_tum(files["odometry"], stamps, result.odometry)
    truth = result.source.truth
    if truth is not None:
        files["truth"] = out / "truth.tum"
        write_tum(files["truth"], stamps, truth)
    files["corrected"] = out / "corrected.clf"
    write_carmen_corrected(files["corrected"], stamps, result.poses, result.source.scans)
    files["map"], files["map_yaml"] = result.grid.save(out / "map")
    if figure:
        tracks: dict[str, np.ndarray] = {"odometry": result.odometry}
        if truth is not None:
            tracks["true"] = truth
        tracks[f"{result.method} estimate"] = result.poses
        files["figure"] = save_map_figure(
            out / "map.png",
            MapPanel(
                f"{result.method}, {result.config.particles} particles — {result.source.name}",
                result.grid,
                tracks,
            ),
        )
    files["diagnostics"] = write_diagnostics_csv(out / "diagnostics.csv", result)
    summary = summary_dict(result)
    summary["files"] = sorted(p.name for p in files.values()) + ["summary.json"]
    files["summary"] = write_summary(out / "summary.json", summary)
    return files
