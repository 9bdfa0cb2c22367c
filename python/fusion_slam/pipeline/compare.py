"""Several methods on one input: the comparison table and its files."""

from __future__ import annotations

import json
import os
from collections.abc import Sequence
from pathlib import Path

from fusion_slam.eval import MapAccuracy
from fusion_slam.pipeline.metrics import RPE_DELTA_M, TrajectoryMetrics
from fusion_slam.pipeline.outputs import summary_dict
from fusion_slam.pipeline.report import format_table, jsonable, latency_line, mean_std, number
from fusion_slam.pipeline.run import PipelineResult

__all__ = ["COMPARISON_NOTE", "comparison_rows", "write_comparison"]

COMPARISON_NOTE = (
    "Wall time is the filter's compute time. Maps is the memory of the method's own maps at "
    "the end (shared tiles counted once); peak RSS is the process's peak so far, since the "
    "methods run one after the other in one process."
)
"""What the comparison table's time and memory columns mean (printed under it)."""


def comparison_rows(results: Sequence[PipelineResult]) -> tuple[list[str], list[list[str]]]:
    """``(headers, rows)``: one row per run, then the raw odometry's scores when there is
    ground truth. Metric columns appear for what the input's ground truth allows."""
    if not results:
        raise ValueError("comparison_rows needs at least one result")
    first = results[0]
    has_relations = first.metrics.relations is not None
    has_truth = first.metrics.ate is not None
    has_map = first.map_accuracy is not None
    headers = [
        "method",
        "particles",
        "processed",
        "wall [s]",
        "ms/scan",
        "maps [MB]",
        "peak RSS [MB]",
    ]
    if has_relations:
        headers += ["rel. trans [m]", "rel. rot [deg]"]
    if has_truth:
        headers += ["ATE RMSE [m]", f"RPE trans [m per {RPE_DELTA_M:g} m]"]
    if has_map:
        headers += ["map F1", "map dist [m]"]

    def metric_cells(metrics: TrajectoryMetrics, accuracy: MapAccuracy | None) -> list[str]:
        cells: list[str] = []
        if has_relations:
            r = metrics.relations
            cells += [
                mean_std(r.translational if r else None),
                mean_std(r.rotational_deg if r else None, 3),
            ]
        if has_truth:
            cells += [
                number(metrics.ate.rmse if metrics.ate else None),
                mean_std(metrics.rpe.translational if metrics.rpe else None),
            ]
        if has_map:
            distance = accuracy.distance.mean if accuracy and accuracy.distance else None
            cells += [number(accuracy.f1 if accuracy else None, 3), number(distance)]
        return cells

    rows = [
        [
            r.method,
            str(r.config.particles),
            str(r.processed_scans),
            f"{r.wall_time_s:.2f}",
            number(r.ms_per_processed_scan, 1),
            f"{r.map_memory_mb:.1f}",
            f"{r.peak_rss_mb:.0f}",
        ]
        + metric_cells(r.metrics, r.map_accuracy)
        for r in results
    ]
    if has_relations or has_truth:
        rows.append(["raw odometry"] + ["-"] * 6 + metric_cells(first.odometry_metrics, None))
    return headers, rows


def _figure(path: Path, results: Sequence[PipelineResult]) -> Path:
    from fusion_slam.plotting import MapPanel, save_comparison_figure

    panels = []
    first = results[0]
    truth = first.source.truth
    if first.true_grid is not None:
        panels.append(
            MapPanel("true map", first.true_grid, {} if truth is None else {"true": truth})
        )
    for r in results:
        tracks = {} if truth is None else {"true": truth}
        tracks[f"{r.method} estimate"] = r.poses
        title = f"{r.method} ({r.config.particles} particles, {r.wall_time_s:.1f} s)"
        if r.metrics.ate is not None:
            title += f", ATE {r.metrics.ate.rmse:.3f} m"
        elif r.metrics.relations is not None:
            title += f", rel. {r.metrics.relations.translational.mean:.3f} m"
        panels.append(MapPanel(title, r.grid, tracks))
    return save_comparison_figure(path, panels)


def write_comparison(
    out_dir: str | os.PathLike[str], results: Sequence[PipelineResult], *, figure: bool = True
) -> dict[str, Path]:
    """Writes ``compare.md`` (markdown table), ``compare.json`` (every run's summary) and,
    with ``figure``, ``compare.png`` (the true map, when known, and each run's map side by
    side with the trajectories). Returns role → path."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    source = results[0].source
    headers, rows = comparison_rows(results)
    written = {"markdown": out / "compare.md", "json": out / "compare.json"}
    written["markdown"].write_text(
        f"# {source.name}\n\n{source.description}; scan latency "
        f"{latency_line(results[0])}\n\n"
        f"{format_table(headers, rows, markdown=True)}\n\n{COMPARISON_NOTE}\n",
        encoding="utf-8",
    )
    summaries = {"input": source.name, "runs": [summary_dict(r) for r in results]}
    written["json"].write_text(
        json.dumps(jsonable(summaries), indent=2, allow_nan=False) + "\n", encoding="utf-8"
    )
    if figure:
        written["figure"] = _figure(out / "compare.png", results)
    return written
