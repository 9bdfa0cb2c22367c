"""Results as plain data (for ``summary.json``) and as text tables (for the terminal and
markdown)."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import asdict
from typing import TYPE_CHECKING, Any

from fusion_slam.eval import (
    LOCAL_GAP_S,
    REVISIT_GAP_S,
    ErrorStats,
    MapAccuracy,
    RelationsResult,
    TrajectoryError,
)
from fusion_slam.pipeline.metrics import RPE_DELTA_M, TrajectoryMetrics

if TYPE_CHECKING:
    from fusion_slam.pipeline.run import PipelineResult

__all__ = [
    "jsonable",
    "stats_dict",
    "metrics_dict",
    "map_accuracy_dict",
    "metric_rows",
    "format_table",
    "mean_std",
    "number",
    "run_rows",
    "result_table",
]

_DEG = 180.0 / math.pi


def jsonable(value: Any) -> Any:
    """``value`` with NaN/inf floats replaced by ``None`` and tuples by lists (strict JSON)."""
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, dict):
        return {str(k): jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [jsonable(v) for v in value]
    return value


def stats_dict(stats: ErrorStats | None, scale: float = 1.0) -> dict[str, Any] | None:
    """mean, std, min, max, rmse, median, count of ``stats`` times ``scale``."""
    if stats is None:
        return None
    return asdict(stats.scaled(scale) if scale != 1.0 else stats)


def _relations_dict(result: RelationsResult, used: int, total: int) -> dict[str, Any]:
    return {
        "used": used,
        "total": total,
        "translational_m": stats_dict(result.translational),
        "rotational_deg": stats_dict(result.rotational_deg),
        "translational_squared_m2": stats_dict(result.translational_squared),
        "rotational_squared_deg2": stats_dict(result.rotational_squared_deg),
        # The same translational error split by how far apart the two times are.
        "local_gap_s": LOCAL_GAP_S,
        "translational_m_local": stats_dict(result.translational_within(0.0, LOCAL_GAP_S)),
        "revisit_gap_s": REVISIT_GAP_S,
        "translational_m_revisits": stats_dict(result.translational_within(REVISIT_GAP_S)),
    }


def _trajectory_error_dict(error: TrajectoryError) -> dict[str, Any]:
    return {
        "translational_m": stats_dict(error.translational),
        "rotational_deg": stats_dict(error.rotational, _DEG),
    }


def metrics_dict(metrics: TrajectoryMetrics, prefix: str = "") -> dict[str, Any]:
    """``{prefix}relations``, ``{prefix}ate``, ``{prefix}rpe`` entries for what was scored."""
    out: dict[str, Any] = {}
    if metrics.relations is not None:
        out[f"{prefix}relations"] = _relations_dict(
            metrics.relations, metrics.relations_used, metrics.relations_total
        )
    if metrics.ate is not None:
        ate = _trajectory_error_dict(metrics.ate)
        ate["aligned"] = metrics.aligned
        ate["alignment"] = list(metrics.ate.alignment) if metrics.ate.alignment else None
        out[f"{prefix}ate"] = ate
    if metrics.rpe is not None:
        rpe = _trajectory_error_dict(metrics.rpe)
        rpe["delta_m"] = RPE_DELTA_M
        out[f"{prefix}rpe"] = rpe
    return out


def map_accuracy_dict(accuracy: MapAccuracy) -> dict[str, Any]:
    """The map accuracy as plain data (``mean_distance_m`` is the headline distance)."""
    return {
        "tolerance_m": accuracy.tolerance,
        "precision": accuracy.precision,
        "recall": accuracy.recall,
        "f1": accuracy.f1,
        "mean_distance_m": accuracy.distance.mean if accuracy.distance else None,
        "distance_m": stats_dict(accuracy.distance),
        "estimated_occupied": accuracy.estimated_occupied,
        "true_occupied": accuracy.true_occupied,
        "true_observable": accuracy.true_observable,
    }


def number(value: float | None, digits: int = 4, unit: str = "") -> str:
    """``value`` with ``digits`` decimals and ``unit``; ``"-"`` for ``None`` or NaN."""
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return "-"
    return f"{value:.{digits}f}{unit}"


def mean_std(stats: ErrorStats | None, digits: int = 4) -> str:
    """``"mean ± std"`` with ``digits`` decimals, ``"-"`` for ``None``; the mean alone, marked
    ``(1 value)``, when one value has no sample standard deviation."""
    if stats is None:
        return "-"
    if stats.count == 1:
        return f"{stats.mean:.{digits}f} (1 value)"
    return f"{stats.mean:.{digits}f} ± {stats.std:.{digits}f}"


def metric_rows(metrics: TrajectoryMetrics) -> list[tuple[str, str]]:
    """(metric, value) rows for a terminal table."""
    rows: list[tuple[str, str]] = []
    r = metrics.relations
    if r is not None:
        rows += [
            (
                f"relations: abs trans [m] (N={r.translational.count} of "
                f"{metrics.relations_total})",
                f"{mean_std(r.translational)}  (max {r.translational.max:.4f})",
            ),
            ("relations: abs rot [deg]", f"{mean_std(r.rotational_deg, 3)}"),
            ("relations: sq trans [m²]", mean_std(r.translational_squared, 5)),
            ("relations: sq rot [deg²]", mean_std(r.rotational_squared_deg, 3)),
        ]
        for label, part in (
            (f"under {LOCAL_GAP_S:g} s apart", r.translational_within(0.0, LOCAL_GAP_S)),
            (f"{REVISIT_GAP_S:g} s or more apart", r.translational_within(REVISIT_GAP_S)),
        ):
            count = part.count if part is not None else 0
            rows.append((f"  ... {label}: abs trans [m] (N={count})", mean_std(part)))
    if metrics.ate is not None:
        kind = "ATE (SE(2)-aligned)" if metrics.aligned else "ATE"
        rows += [
            (f"{kind} RMSE [m]", f"{metrics.ate.rmse:.4f}"),
            (f"{kind} trans [m]", f"{mean_std(metrics.ate.translational)}"),
            (f"{kind} rot [deg]", mean_std(metrics.ate.rotational.scaled(_DEG), 3)),
        ]
    if metrics.rpe is not None:
        rows += [
            (f"RPE per {RPE_DELTA_M:g} m: trans [m]", mean_std(metrics.rpe.translational)),
            (
                f"RPE per {RPE_DELTA_M:g} m: rot [deg]",
                mean_std(metrics.rpe.rotational.scaled(_DEG), 3),
            ),
        ]
    return rows


def format_table(
    headers: Sequence[str], rows: Sequence[Sequence[str]], *, markdown: bool = False
) -> str:
    """A text table with aligned columns, or a GitHub markdown table."""
    cells = [list(headers)] + [[str(c) for c in row] for row in rows]
    widths = [max(len(row[i]) for row in cells) for i in range(len(headers))]
    if markdown:
        lines = ["| " + " | ".join(cells[0]) + " |", "|" + "|".join("---" for _ in headers) + "|"]
        lines += ["| " + " | ".join(row) + " |" for row in cells[1:]]
        return "\n".join(lines)
    lines = ["  ".join(c.ljust(w) for c, w in zip(row, widths, strict=True)) for row in cells]
    lines.insert(1, "  ".join("-" * w for w in widths))
    return "\n".join(line.rstrip() for line in lines)


def run_rows(result: PipelineResult) -> list[tuple[str, str]]:
    """(what, value) rows about a run: input, method, scans, wall time, memory."""
    per_scan = number(result.ms_per_processed_scan, 1, " ms")
    return [
        ("input", f"{result.source.name} ({result.source.description})"),
        (
            "method",
            f"{result.method}, {result.config.particles} particles, seed {result.config.seed}",
        ),
        ("scans", f"{result.scans} ({result.processed_scans} processed)"),
        ("scan latency", latency_line(result)),
        ("filter", _filter_line(result.diagnostics.summary())),
        ("wall time", f"{result.wall_time_s:.2f} s ({per_scan} per processed scan)"),
        ("peak RSS", f"{result.peak_rss_mb:.0f} MB (maps {result.map_memory_mb:.1f} MB)"),
    ]


def latency_line(result: PipelineResult) -> str:
    """The scan latency a run used, and where it came from."""
    e = result.latency_estimate
    if e is None:
        return f"{result.config.scan_latency:.3f} s"
    if e.reason:
        return f"{0.0:.3f} s, estimated ({e.reason})"
    return f"{e.seconds:.3f} s, estimated ({e.describe()})"


def _filter_line(d: dict[str, float | int | None]) -> str:
    parts = [f"{d['resamplings']} resamplings"]
    if d["mean_n_eff"] is not None:
        parts.append(f"mean N_e {d['mean_n_eff']:.1f} (min {d['min_n_eff']:.1f})")
    if d["mean_sample_variance"] is not None:
        parts.append(f"mean SV {d['mean_sample_variance']:.4f}")
    if d["failed_matches"]:
        parts.append(f"{d['failed_matches']} failed scan matches")
    if d["loop_closures"] or d["loop_rejections"]:
        parts.append(
            f"{d['loop_closures']} loop closures ({d['loop_rejections']} candidates rejected)"
        )
    return ", ".join(parts)


def result_table(result: PipelineResult) -> str:
    """The metric table of a run, the estimate next to the raw odometry."""
    estimate = dict(metric_rows(result.metrics))
    odometry = dict(metric_rows(result.odometry_metrics))
    rows = [(name, value, odometry.get(name, "-")) for name, value in estimate.items()]
    accuracy = result.map_accuracy
    if accuracy is not None:
        rows += [
            (
                f"map F1 within {accuracy.tolerance:g} m (precision / recall)",
                f"{number(accuracy.f1, 3)} ({number(accuracy.precision, 3)} / "
                f"{number(accuracy.recall, 3)})",
                "-",
            ),
            (
                "map: mean distance to true surface [m]",
                number(accuracy.distance.mean if accuracy.distance else None),
                "-",
            ),
        ]
    if not rows:
        return (
            "no ground truth: give --relations FILE, or use a sim:WORLD input, or score "
            "trajectory.tum later with `fusion-slam eval trajectory.tum --truth FILE.tum`"
        )
    table = format_table(("metric", result.method, "raw odometry"), rows)
    if result.source.kind == "carmen":
        table += (
            "\nraw odometry: the log's odometry as read with --carmen-odometry (by default "
            "interpolated at each scan's stamp where the log's clocks allow, else as logged; the "
            "input line says which), before the scan-latency shift the filter applies; it is "
            "odometry.tum. `fusion-slam eval LOG` scores the poses the log's lines carry."
        )
    return table
