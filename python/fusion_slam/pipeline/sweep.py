"""Sweeps: every (input, variant, seed) of a grid run on Dask distributed, one row per run.

A *variant* is a method with config overrides (``fusion`` with ``fused_proposal=False``,
say); the grid is inputs × variants × seeds at one particle count. Each run is one
:func:`~fusion_slam.pipeline.run.run_pipeline` call on one filter thread, in a Dask worker
process: by default a :class:`distributed.LocalCluster` with one worker per core, or an
existing cluster given by its scheduler address. Why Dask: docs/SWEEP.md.

Every finished run appends one JSON line to ``OUT/runs.jsonl`` at once: the run's
parameters (``run_id``, ``input``, ``variant``, ``method``, ``seed``, ``particles``,
``overrides``), ``status`` (``ok`` or ``error``, with ``error`` the message) and every
``summary.json`` figure, flattened to dotted names (``relations.translational_m.mean``).
``runs.csv`` is the same table, rewritten after each run. A sweep started again with the same
grid skips the runs already ``ok`` in ``runs.jsonl`` (a run is identified by its parameters,
not by its position in the grid), so an interrupted sweep resumes where it stopped.
"""

from __future__ import annotations

import csv
import hashlib
import itertools
import json
import math
import os
import re
import statistics
import traceback
from collections.abc import Callable, Iterable, Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

__all__ = [
    "FAIL_OVER_M",
    "SweepRun",
    "Variant",
    "cell_stats",
    "expand_grid",
    "load_rows",
    "paired_by_seed",
    "paired_difference",
    "primary_error",
    "relations_beside",
    "run_sweep",
    "set_grid",
    "slug",
    "sweep_report",
    "write_sweep_report",
]

FAIL_OVER_M = 0.1
"""A run fails when its error is over this many metres: the mean translational relation
error on a log with relations, the ATE RMSE on a simulated input (issue 17's measure)."""

RUNS_JSONL = "runs.jsonl"
RUNS_CSV = "runs.csv"


@dataclass(frozen=True)
class Variant:
    """A method with config overrides, named by ``label`` in the tables."""

    label: str
    method: str
    overrides: tuple[tuple[str, Any], ...] = ()

    @staticmethod
    def of(
        method: str, overrides: dict[str, Any] | None = None, label: str | None = None
    ) -> Variant:
        """The variant; its label defaults to ``method`` followed by ``name=value`` pairs."""
        pairs = tuple(sorted((overrides or {}).items()))
        if label is None:
            label = " ".join([method, *(f"{k}={_text(v)}" for k, v in pairs)])
        return Variant(label, method, pairs)


@dataclass(frozen=True)
class SweepRun:
    """One run of the grid."""

    input: str
    variant: Variant
    seed: int
    particles: int
    relations: str | None = None
    options: tuple[tuple[str, Any], ...] = field(default=())
    """Further ``run_pipeline`` keywords, the same for every run (``duration``, say)."""

    @property
    def run_id(self) -> str:
        """A digest of everything that decides the run's result (not its label)."""
        key = json.dumps(
            [
                self.input,
                self.variant.method,
                [list(p) for p in self.variant.overrides],
                self.seed,
                self.particles,
                self.relations,
                [list(p) for p in self.options],
            ],
            default=str,
        )
        return hashlib.sha256(key.encode()).hexdigest()[:16]

    def out_dir(self, root: Path) -> Path:
        """Where the run's own outputs go: ``ROOT/runs/INPUT/VARIANT/sSEED``."""
        return (
            root
            / "runs"
            / slug(input_name(self.input))
            / slug(self.variant.label)
            / f"s{self.seed}"
        )


def _text(value: Any) -> str:
    if isinstance(value, bool):
        return str(value).lower()
    return str(value)


def slug(text: str) -> str:
    """``text`` as a folder name: runs of other characters than letters, digits and ``._=-``
    become one ``_``."""
    return re.sub(r"[^A-Za-z0-9._=-]+", "_", text).strip("_") or "_"


def input_name(spec: str) -> str:
    """The name an input goes by in the tables: ``sim:WORLD`` as given, a file by its name
    without ``.clf``, ``.gz``, ``.bz2`` or ``.log``."""
    if spec.startswith("sim:"):
        return spec
    name = Path(spec).name
    for suffix in (".bz2", ".gz", ".clf", ".log"):
        name = name.removesuffix(suffix)
    return name or spec


def relations_beside(spec: str) -> str | None:
    """The relations file the radish data sets put beside a CARMEN log (``aces.clf.bz2`` →
    ``aces.relations``), when there is one."""
    if spec.startswith("sim:"):
        return None
    path = Path(spec)
    stem = input_name(spec)
    candidate = path.with_name(f"{stem}.relations")
    return str(candidate) if candidate.is_file() else None


def expand_grid(
    inputs: Sequence[str],
    variants: Sequence[Variant],
    seeds: Sequence[int],
    particles: int,
    options: dict[str, Any] | None = None,
) -> list[SweepRun]:
    """Every (input, variant, seed), inputs slowest and seeds fastest; each input's relations
    file found by :func:`relations_beside`. A file input is taken by its absolute path."""
    if not inputs or not variants or not seeds:
        raise ValueError("a sweep needs at least one input, one variant and one seed")
    labels = [v.label for v in variants]
    if len(set(labels)) != len(labels):
        raise ValueError(f"two variants have the same label: {labels}")
    opts = tuple(sorted((options or {}).items()))
    # A file is named by its absolute path, so that a run is the same run from any folder.
    resolved = [i if i.startswith("sim:") else str(Path(i).resolve()) for i in inputs]
    return [
        SweepRun(i, v, s, particles, relations_beside(i), opts)
        for i, v, s in itertools.product(resolved, variants, seeds)
    ]


def set_grid(assignments: Sequence[tuple[str, Sequence[Any]]]) -> list[dict[str, Any]]:
    """``[("a", [1, 2]), ("b", [x])]`` → ``[{a: 1, b: x}, {a: 2, b: x}]``; ``[{}]`` for none."""
    names = [name for name, _ in assignments]
    if len(set(names)) != len(names):
        raise ValueError(f"a --set field is given twice: {names}")
    return [
        dict(zip(names, combo, strict=True))
        for combo in itertools.product(*(v for _, v in assignments))
    ]


def flatten(summary: dict[str, Any], prefix: str = "") -> dict[str, Any]:
    """Nested dicts to dotted keys; lists kept only when short and scalar (``map_cells``)."""
    flat: dict[str, Any] = {}
    for key, value in summary.items():
        name = f"{prefix}{key}"
        if isinstance(value, dict):
            flat.update(flatten(value, f"{name}."))
        elif isinstance(value, list):
            flat[name] = json.dumps(value)
        else:
            flat[name] = value
    return flat


def execute_run(run: SweepRun, root: str) -> dict[str, Any]:
    """Runs one grid point (in a Dask worker); returns its row. A run that fails is a row
    with ``status: error`` and the message, so that one bad input does not stop the sweep."""
    from fusion_slam.pipeline.outputs import summary_dict, write_outputs
    from fusion_slam.pipeline.run import run_pipeline

    row: dict[str, Any] = _parameters(run)
    try:
        result = run_pipeline(
            run.input,
            method=run.variant.method,
            particles=run.particles,
            seed=run.seed,
            threads=1,
            overrides=dict(run.variant.overrides) or None,
            relations=run.relations,
            **dict(run.options),
        )
        write_outputs(result, run.out_dir(Path(root)), figure=False)
        summary = summary_dict(result)
        summary.pop("config", None)
        summary["source"] = summary.pop("input")  # the row's "input" is the grid's name
        row = {**flatten(summary), **row, "status": "ok"}
    except Exception as exc:  # noqa: BLE001 - a sweep records every failure and goes on
        row["status"] = "error"
        row["error"] = f"{type(exc).__name__}: {exc}"
        row["traceback"] = traceback.format_exc(limit=4)
    return row


def _parameters(run: SweepRun) -> dict[str, Any]:
    return {
        "run_id": run.run_id,
        "input": input_name(run.input),
        "input_spec": run.input,
        "variant": run.variant.label,
        "method": run.variant.method,
        "seed": run.seed,
        "particles": run.particles,
        "overrides": json.dumps(dict(run.variant.overrides), default=str),
        "options": json.dumps(dict(run.options), default=str),
    }


def load_rows(out: Path) -> list[dict[str, Any]]:
    """The rows of ``OUT/runs.jsonl``; a line cut by an interruption is skipped. A run given
    more than once (an error, then a retry) keeps its last row."""
    path = Path(out) / RUNS_JSONL
    if not path.is_file():
        return []
    rows: dict[str, dict[str, Any]] = {}
    for line in path.read_text(encoding="utf-8").splitlines():
        try:
            row = json.loads(line)
        except json.JSONDecodeError:
            continue
        if isinstance(row, dict) and "run_id" in row:
            rows[row["run_id"]] = row
    return list(rows.values())


def _write_csv(out: Path, rows: Sequence[dict[str, Any]]) -> None:
    columns: list[str] = []
    for row in rows:
        columns.extend(k for k in row if k not in columns and k != "traceback")
    tmp = out / f"{RUNS_CSV}.tmp"
    with tmp.open("w", newline="", encoding="utf-8") as f:
        writer = csv.DictWriter(f, fieldnames=columns, extrasaction="ignore")
        writer.writeheader()
        writer.writerows(rows)
    tmp.replace(out / RUNS_CSV)


def _client(scheduler: str | None, workers: int | None) -> Any:
    try:
        from distributed import Client, LocalCluster
    except ImportError:
        raise ImportError(
            "fusion-slam sweep runs on Dask distributed, which is not installed; "
            "install it with: python -m pip install 'fusion-slam[sweep]' "
            "(or: python -m pip install distributed)"
        ) from None
    if scheduler:
        return Client(scheduler)
    n = workers or os.cpu_count() or 1
    cluster = LocalCluster(
        n_workers=n, threads_per_worker=1, processes=True, dashboard_address=":0"
    )
    return Client(cluster)


def run_sweep(
    runs: Sequence[SweepRun],
    out: str | os.PathLike[str],
    *,
    scheduler: str | None = None,
    workers: int | None = None,
    on_row: Callable[[dict[str, Any], int, int], None] | None = None,
) -> list[dict[str, Any]]:
    """Runs the grid's runs not yet ``ok`` in ``OUT/runs.jsonl`` on Dask; each finished run's
    row is appended at once (``on_row(row, done, total)`` is called after). Returns the rows
    of the grid's runs, done before or now, in grid order.

    ``scheduler`` is an existing cluster's address; without it a local cluster with
    ``workers`` worker processes (default one per core) runs for the sweep's length. The
    workers must be able to import ``fusion_slam`` and read the inputs at the same paths.
    """
    root = Path(out)
    root.mkdir(parents=True, exist_ok=True)
    done = {r["run_id"]: r for r in load_rows(root) if r.get("status") == "ok"}
    todo = [r for r in runs if r.run_id not in done]
    total = len(runs)
    finished = total - len(todo)
    if todo:
        client = _client(scheduler, workers)
        try:
            from distributed import as_completed

            futures = [
                client.submit(
                    execute_run, run, str(root.resolve()), pure=False, key=f"run-{run.run_id}"
                )
                for run in todo
            ]
            with (root / RUNS_JSONL).open("a+", encoding="utf-8") as sink:
                # A line cut by an interruption stays alone on its line.
                if sink.tell() > 0:
                    sink.seek(sink.tell() - 1)
                    if sink.read(1) != "\n":
                        sink.write("\n")
                for future in as_completed(futures):
                    row = future.result()
                    sink.write(json.dumps(row, allow_nan=False, default=str) + "\n")
                    sink.flush()
                    if row["status"] == "ok":
                        done[row["run_id"]] = row
                    finished += 1
                    _write_csv(root, load_rows(root))
                    if on_row is not None:
                        on_row(row, finished, total)
        finally:
            client.close()
            cluster = getattr(client, "cluster", None)
            if cluster is not None:
                cluster.close()
    latest = {r["run_id"]: r for r in load_rows(root)}
    if not (root / RUNS_CSV).is_file():
        _write_csv(root, list(latest.values()))
    return [latest[r.run_id] for r in runs if r.run_id in latest]


def primary_error(row: dict[str, Any]) -> tuple[str, float] | None:
    """The figure a run is judged by: the mean translational relation error (metres) where
    the input has relations, else the ATE RMSE (metres); ``None`` without either."""
    for name, key in (
        ("relations mean [m]", "relations.translational_m.mean"),
        ("ATE RMSE [m]", "ate.translational_m.rmse"),
    ):
        value = row.get(key)
        if isinstance(value, (int, float)) and math.isfinite(value):
            return name, float(value)
    return None


@dataclass(frozen=True)
class CellStats:
    """One (input, variant) cell of a sweep: its runs' primary error and cost."""

    input: str
    variant: str
    metric: str
    seeds: tuple[int, ...]
    errors: tuple[float, ...]
    failed_runs: int
    """Runs that raised (no error figure)."""
    over: int
    """Runs whose error is over the threshold."""
    ms_per_scan: float
    wall_s: float
    f1: float | None

    @property
    def mean(self) -> float:
        return statistics.fmean(self.errors) if self.errors else math.nan

    @property
    def median(self) -> float:
        return statistics.median(self.errors) if self.errors else math.nan

    @property
    def worst(self) -> float:
        return max(self.errors) if self.errors else math.nan


def _mean_of(rows: Iterable[dict[str, Any]], key: str) -> float | None:
    values = [r[key] for r in rows if isinstance(r.get(key), (int, float))]
    return statistics.fmean(values) if values else None


def cell_stats(rows: Sequence[dict[str, Any]], threshold: float = FAIL_OVER_M) -> list[CellStats]:
    """One :class:`CellStats` per (input, variant), in the order the rows first name them."""
    cells: dict[tuple[str, str], list[dict[str, Any]]] = {}
    for row in rows:
        cells.setdefault((row["input"], row["variant"]), []).append(row)
    out = []
    for (inp, variant), group in cells.items():
        group = sorted(group, key=lambda r: r["seed"])
        scored = [(r["seed"], primary_error(r)) for r in group]
        ok = [(s, e) for s, e in scored if e is not None]
        metric = ok[0][1][0] if ok else "-"
        errors = tuple(e[1] for _, e in ok)
        out.append(
            CellStats(
                inp,
                variant,
                metric,
                tuple(s for s, _ in ok),
                errors,
                sum(r.get("status") != "ok" for r in group),
                sum(e > threshold for e in errors),
                _mean_of(group, "ms_per_processed_scan") or math.nan,
                _mean_of(group, "wall_time_s") or math.nan,
                _mean_of(group, "map_accuracy.f1"),
            )
        )
    return out


def paired_by_seed(
    base: dict[int, float], other: dict[int, float]
) -> tuple[float, float, int] | None:
    """``other − base`` over the seeds both have: (mean difference, its standard error,
    seeds); the standard error is NaN for one seed, and ``None`` for none."""
    common = sorted(set(base) & set(other))
    if not common:
        return None
    diff = [other[s] - base[s] for s in common]
    se = statistics.stdev(diff) / math.sqrt(len(diff)) if len(diff) > 1 else math.nan
    return statistics.fmean(diff), se, len(common)


def paired_difference(base: CellStats, other: CellStats) -> tuple[float, float, int] | None:
    """:func:`paired_by_seed` of two cells' primary errors; ``None`` under two common seeds."""
    p = paired_by_seed(
        dict(zip(base.seeds, base.errors, strict=True)),
        dict(zip(other.seeds, other.errors, strict=True)),
    )
    return p if p is not None and p[2] >= 2 else None


def seed_text(seeds: Sequence[int]) -> str:
    if not seeds:
        return "none"
    runs: list[str] = []
    for _, group in itertools.groupby(enumerate(sorted(seeds)), lambda p: p[1] - p[0]):
        g = [s for _, s in group]
        runs.append(str(g[0]) if len(g) == 1 else f"{g[0]}–{g[-1]}")
    return ", ".join(runs)


def _f(value: float | None, digits: int = 4) -> str:
    return "-" if value is None or not math.isfinite(value) else f"{value:.{digits}f}"


def sweep_report(
    rows: Sequence[dict[str, Any]], threshold: float = FAIL_OVER_M
) -> tuple[str, list[CellStats]]:
    """Markdown: per input, one row per variant (runs, failed, over the threshold, mean,
    median, worst, map F1, ms per processed scan), then each variant against the first over
    the same seeds (paired difference ± standard error)."""
    stats = cell_stats(rows, threshold)
    particles = sorted({r["particles"] for r in rows if "particles" in r})
    options = sorted({r.get("options", "{}") for r in rows} - {"{}"})
    lines: list[str] = [
        f"{len(rows)} runs; particles {', '.join(map(str, particles))}"
        + (f"; run options {', '.join(options)}" if options else "")
        + "; one filter thread per run.",
        "",
    ]
    for inp in dict.fromkeys(c.input for c in stats):
        cells = [c for c in stats if c.input == inp]
        metric = next((c.metric for c in cells if c.metric != "-"), "error")
        lines += [
            f"### {inp}",
            "",
            f"| variant | seeds | runs failed | over {threshold:g} m | mean {metric} | median "
            "| worst | map F1 | ms / processed scan | wall [s] |",
            "|---|---|---|---|---|---|---|---|---|---|",
        ]
        for c in cells:
            lines.append(
                f"| {c.variant} | {seed_text(c.seeds)} ({len(c.seeds)}) | {c.failed_runs} "
                f"| {c.over} | {_f(c.mean)} | {_f(c.median)} | {_f(c.worst)} | {_f(c.f1, 3)} "
                f"| {_f(c.ms_per_scan, 1)} | {_f(c.wall_s, 2)} |"
            )
        base = cells[0]
        paired = [(c, paired_difference(base, c)) for c in cells[1:]]
        paired_lines = [
            f"- {c.variant} − {base.variant}: {d:+.4f} ± {se:.4f} m over {n} seeds "
            "(mean paired difference ± standard error)"
            for c, p in paired
            if p is not None
            for d, se, n in [p]
        ]
        if paired_lines:
            lines += ["", *paired_lines]
        lines.append("")
    return "\n".join(lines).rstrip() + "\n", stats


def box_plot(path: Path, stats: Sequence[CellStats]) -> Path | None:
    """One panel per input, one box per variant of its runs' primary error; ``None`` when no
    run has one."""
    inputs = list(dict.fromkeys(c.input for c in stats if c.errors))
    if not inputs:
        return None
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, len(inputs), figsize=(4.5 * len(inputs), 4.2), squeeze=False)
    for ax, inp in zip(axes[0], inputs, strict=True):
        cells = [c for c in stats if c.input == inp and c.errors]
        ax.boxplot([list(c.errors) for c in cells], showmeans=True)
        ax.set_xticks(range(1, len(cells) + 1), [c.variant for c in cells], rotation=30, ha="right")
        ax.set_title(inp)
        ax.set_ylabel(cells[0].metric)
        ax.grid(axis="y", alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def write_sweep_report(
    out: str | os.PathLike[str], rows: Sequence[dict[str, Any]], threshold: float = FAIL_OVER_M
) -> tuple[str, list[Path]]:
    """Writes ``OUT/sweep.md`` (:func:`sweep_report`) and ``OUT/sweep.png`` (box plots);
    returns the markdown and the files written."""
    root = Path(out)
    text, stats = sweep_report(rows, threshold)
    written = [root / "sweep.md"]
    written[0].write_text(f"# Sweep\n\n{text}", encoding="utf-8")
    figure = box_plot(root / "sweep.png", stats)
    if figure is not None:
        written.append(figure)
    return text, written


def iter_seeds(text: str) -> Iterator[int]:
    """``"0-3,7"`` → 0, 1, 2, 3, 7 (a ``ValueError`` for an empty or reversed range)."""
    for part in (p.strip() for p in text.split(",")):
        if not part:
            continue
        if "-" in part[1:]:
            first, last = (int(v) for v in part.split("-", 1))
            if last < first:
                raise ValueError(f"empty seed range {part!r}")
            yield from range(first, last + 1)
        else:
            yield int(part)
