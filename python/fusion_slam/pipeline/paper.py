"""The source paper's experiment (Table 1, Figures 5–7) redone on the sweep, with the
ablation of F1–F3, written as one markdown document (``fusion-slam paper``).

The filters are the paper's, with loop closure off: ``rbpf``, ``gmapping``, ``fusion`` and
``fusion`` with each of F1 (the fused proposal), F2 (the fused weight) and F3 (adaptive
low-variance resampling) off; with ``loop_closure_row``, ``fusion + loop closure`` (this
project's default, beyond the paper) is one more row. The data: the simulated TurtleBot in
``turtlebot3_house`` and ``office_loop`` (the same route and noise for every filter, per seed)
and the intel and aces logs with their relations.
"""

from __future__ import annotations

import math
import os
import statistics
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from fusion_slam.pipeline.sweep import (
    FAIL_OVER_M,
    CellStats,
    SweepRun,
    Variant,
    cell_stats,
    expand_grid,
    input_name,
    paired_by_seed,
    run_sweep,
    seed_text,
    slug,
)

__all__ = [
    "LOOP_CLOSURE_VARIANT",
    "PAPER_TABLE1_S",
    "PAPER_VARIANTS",
    "PaperPlan",
    "paper_plan",
    "write_paper",
]

_OFF = (("loop_closure", False),)

PAPER_VARIANTS: tuple[Variant, ...] = (
    Variant("rbpf", "rbpf", _OFF),
    Variant("gmapping", "gmapping", _OFF),
    Variant("fusion", "fusion", _OFF),
    Variant("fusion, F1 off", "fusion", (("fused_proposal", False), *_OFF)),
    Variant("fusion, F2 off", "fusion", (("fused_weight", False), *_OFF)),
    Variant("fusion, F3 off", "fusion", (("fused_resampling", False), *_OFF)),
)
"""The rows: the paper's three filters and the ablation, loop closure off."""

LOOP_CLOSURE_VARIANT = Variant("fusion + loop closure", "fusion", ())
"""This project's default, beyond the paper: a row with ``loop_closure=True``."""

PAPER_TABLE1_S = {"gmapping": 352.62, "rbpf": 426.44, "fusion": 290.71}
"""The paper's Table 1, "time spending in creating a map", seconds (its simulated world)."""

SIM_WORLDS = ("turtlebot3_house", "office_loop")
LOGS = ("intel", "aces")
MAP_FIGURE_WORLD = "turtlebot3_house"
"""Figures 5–7 redone: the three filters' maps of this world, seed 0."""


@dataclass(frozen=True)
class PaperPlan:
    """What the experiment runs: the sweep's runs and the inputs they cover."""

    runs: list[SweepRun]
    variants: tuple[Variant, ...]
    sim_inputs: list[str]
    log_inputs: list[str]
    sim_seeds: list[int]
    log_seeds: list[int]
    particles: int
    duration: float | None


def paper_plan(
    *,
    sim_seeds: Sequence[int],
    log_seeds: Sequence[int],
    data: str | os.PathLike[str] | None,
    particles: int = 30,
    duration: float | None = None,
    loop_closure_row: bool = False,
) -> PaperPlan:
    """The grid: both worlds over ``sim_seeds`` (``duration`` simulated seconds, ``None`` the
    whole route) and, when ``data`` holds them, intel and aces over ``log_seeds`` (none when
    ``log_seeds`` is empty); with ``loop_closure_row``, fusion with loop closure as well."""
    sims = [f"sim:{w}" for w in SIM_WORLDS]
    logs: list[str] = []
    if data is not None and log_seeds:
        for name in LOGS:
            path = Path(data) / f"{name}.clf.bz2"
            if path.is_file():
                logs.append(str(path))
    options = {} if duration is None else {"duration": duration}
    variants = PAPER_VARIANTS + ((LOOP_CLOSURE_VARIANT,) if loop_closure_row else ())
    runs = expand_grid(sims, variants, list(sim_seeds), particles, options)
    if logs:
        runs += expand_grid(logs, variants, list(log_seeds), particles)
    return PaperPlan(
        runs, variants, sims, logs, list(sim_seeds), list(log_seeds), particles, duration
    )


def _values(rows: Sequence[dict[str, Any]], key: str) -> list[float]:
    return [
        float(r[key])
        for r in rows
        if isinstance(r.get(key), (int, float)) and math.isfinite(float(r[key]))
    ]


def _mean_std(values: Sequence[float], digits: int = 4) -> str:
    if not values:
        return "-"
    if len(values) == 1:
        return f"{values[0]:.{digits}f}"
    return f"{statistics.fmean(values):.{digits}f} ± {statistics.stdev(values):.{digits}f}"


def _mean(values: Sequence[float], digits: int = 1) -> str:
    return f"{statistics.fmean(values):.{digits}f}" if values else "-"


def _by_cell(rows: Sequence[dict[str, Any]]) -> dict[tuple[str, str], list[dict[str, Any]]]:
    cells: dict[tuple[str, str], list[dict[str, Any]]] = {}
    for r in rows:
        if r.get("status") == "ok":
            cells.setdefault((r["input"], r["variant"]), []).append(r)
    return cells


def _paired(
    cells: dict[tuple[str, str], list[dict[str, Any]]], inp: str, a: str, b: str, key: str
) -> tuple[float, float, int] | None:
    """``b − a`` of ``key`` over the seeds both have: mean, standard error, count."""

    def numbers(variant: str) -> dict[int, float]:
        return {
            r["seed"]: float(r[key])
            for r in cells.get((inp, variant), [])
            if isinstance(r.get(key), (int, float))
        }

    return paired_by_seed(numbers(a), numbers(b))


def _signed(p: tuple[float, float, int] | None, digits: int = 4, unit: str = " m") -> str:
    if p is None:
        return "-"
    d, se, n = p
    if n < 2:
        return f"{d:+.{digits}f}{unit} (one seed)"
    return f"{d:+.{digits}f} ± {se:.{digits}f}{unit}"


def _verdict(p: tuple[float, float, int] | None) -> str:
    """``lower``, ``higher`` or ``no clear difference`` (within two standard errors)."""
    if p is None:
        return "not measured"
    d, se, n = p
    if n < 2:
        return f"{'lower' if d < 0 else 'higher'} on its one seed ({d:+.4f})"
    if abs(d) <= 2 * se:
        return "no clear difference"
    return "lower" if d < 0 else "higher"


def _error_key(inp: str) -> tuple[str, str]:
    if inp.startswith("sim:"):
        return "ate.translational_m.rmse", "ATE RMSE [m]"
    return "relations.translational_m.mean", "relations mean [m]"


def _table1(inputs: Sequence[str], cells: dict[tuple[str, str], list[dict[str, Any]]]) -> str:
    lines = [
        "| input | filter | map built in, wall [s] | ms / processed scan | processed scans |",
        "|---|---|---|---|---|",
    ]
    for inp in inputs:
        for v in PAPER_VARIANTS[:3]:
            rows = cells.get((inp, v.label), [])
            lines.append(
                f"| {inp} | {v.label} | {_mean(_values(rows, 'wall_time_s'))} "
                f"| {_mean(_values(rows, 'ms_per_processed_scan'))} "
                f"| {_mean(_values(rows, 'processed_scans'), 0)} |"
            )
    paper = " | ".join(f"{m} {PAPER_TABLE1_S[m]:.2f} s" for m in ("rbpf", "gmapping", "fusion"))
    lines += [
        "",
        f"The paper's Table 1, its own Gazebo world, for comparison of order only: {paper}.",
    ]
    return "\n".join(lines)


def _accuracy(
    variants: Sequence[Variant],
    inputs: Sequence[str],
    cells: dict[tuple[str, str], list[dict[str, Any]]],
    stats: list[CellStats],
) -> str:
    lines = [
        "| input | filter | seeds | error, mean ± std | median | worst | runs over 0.1 m "
        "| map F1 | distance to the true walls [m] | ms / processed scan | loop closures |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    by = {(c.input, c.variant): c for c in stats}
    for inp in inputs:
        key, metric = _error_key(inp)
        for v in variants:
            rows = cells.get((inp, v.label), [])
            c = by.get((inp, v.label))
            errors = _values(rows, key)
            f1 = _values(rows, "map_accuracy.f1")
            dist = _values(rows, "map_accuracy.distance_m.mean")
            lines.append(
                f"| {inp} ({metric}) | {v.label} | {len(errors)} | {_mean_std(errors)} "
                f"| {statistics.median(errors):.4f} | {max(errors):.4f} "
                if errors
                else f"| {inp} ({metric}) | {v.label} | 0 | - | - | - "
            )
            lines[-1] += (
                f"| {c.over if c else '-'} | {_mean_std(f1, 3)} | {_mean_std(dist)} "
                f"| {_mean(_values(rows, 'ms_per_processed_scan'))} "
                f"| {_mean(_values(rows, 'diagnostics.loop_closures'))} |"
            )
    return "\n".join(lines)


def _caveats(plan: PaperPlan, cells: dict[tuple[str, str], list[dict[str, Any]]]) -> str:
    """What the reader should know before the verdicts: few seeds, no loop closed."""
    notes = []
    fewest = min(len(plan.sim_seeds), len(plan.log_seeds) if plan.log_inputs else 10**9)
    if fewest < 10:
        notes.append(
            f"Some inputs have only {fewest} seed{'s' * (fewest > 1)}: the verdicts below are "
            "indications, not measurements (this project judges a change by 24 seeds or more)."
        )
    closed = [
        inp
        for (inp, label), rows in cells.items()
        if label == LOOP_CLOSURE_VARIANT.label
        and not any(r.get("diagnostics.loop_closures") for r in rows)
    ]
    if closed:
        notes.append(
            f"No loop closed on {', '.join(closed)}, so there `{LOOP_CLOSURE_VARIANT.label}` "
            "is `fusion` exactly."
        )
    return "\n".join(f"> {n}\n>" for n in notes).rstrip(">\n") + "\n" if notes else ""


def _ablation(inputs: Sequence[str], cells: dict[tuple[str, str], list[dict[str, Any]]]) -> str:
    lines = [
        "| input | switched off | error, paired difference | ms / processed scan, paired "
        "difference | what it does here |",
        "|---|---|---|---|---|",
    ]
    for inp in inputs:
        key, _ = _error_key(inp)
        for v in PAPER_VARIANTS[3:6]:
            err = _paired(cells, inp, "fusion", v.label, key)
            ms = _paired(cells, inp, "fusion", v.label, "ms_per_processed_scan")
            verdict = _verdict(err)
            part = v.label[8:10]
            effect = {
                "lower": f"the error is lower without {part}: it costs accuracy",
                "higher": f"{part} lowers the error",
                "no clear difference": f"{part} makes no clear difference to the error",
                "not measured": "not measured",
            }.get(verdict, f"one seed: the error is {verdict.split(' on ')[0]} without {part}")
            lines.append(
                f"| {inp} | {v.label[8:10]} | {_signed(err)} | {_signed(ms, 1, ' ms')} | {effect} |"
            )
    return "\n".join(lines)


def _claims(inputs: Sequence[str], cells: dict[tuple[str, str], list[dict[str, Any]]]) -> str:
    """Plain sentences on where the paper's two claims hold here."""
    out = []
    for inp in inputs:
        key, metric = _error_key(inp)
        speed = {
            v.label: _values(cells.get((inp, v.label), []), "ms_per_processed_scan")
            for v in PAPER_VARIANTS[:3]
        }
        if not all(speed.values()):
            continue
        means = {k: statistics.fmean(v) for k, v in speed.items()}
        fastest = min(means, key=lambda k: means[k])
        time_claim = "holds" if fastest == "fusion" else f"does not hold: {fastest} is the fastest"
        acc = []
        for other in ("rbpf", "gmapping"):
            acc.append(f"against {other} {_verdict(_paired(cells, inp, other, 'fusion', key))}")
        out.append(
            f"- **{inp}.** Fastest to build the map (Table 1's claim): {time_claim} "
            f"(ms per processed scan: rbpf {means['rbpf']:.1f}, gmapping {means['gmapping']:.1f}, "
            f"fusion {means['fusion']:.1f}). The fusion filter's {metric}, paired over the same "
            f"seeds: {', '.join(acc)} (lower is better; a difference within two standard "
            "errors is no clear difference)."
        )
    return "\n".join(out)


def _time_series_figure(path: Path, root: Path, world: str) -> Path | None:
    """N_e and SV over time, seed 0 of ``world``, the paper's three filters."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    series = {}
    for v in PAPER_VARIANTS[:3]:
        csv = root / "runs" / slug(f"sim:{world}") / slug(v.label) / "s0" / "diagnostics.csv"
        if not csv.is_file():
            continue
        t = np.genfromtxt(csv, delimiter=",", names=True)
        keep = t["processed"] > 0
        series[v.label] = (t["stamp"][keep], t["n_eff"][keep], t["sample_variance"][keep])
    if not series:
        return None
    fig, (a, b) = plt.subplots(2, 1, figsize=(9, 5.5), sharex=True)
    for label, (stamp, n_eff, sv) in series.items():
        a.plot(stamp, n_eff, label=label, lw=0.9)
        b.plot(stamp, sv, label=label, lw=0.9)
    a.set_ylabel("N_e")
    b.set_ylabel("SV (eq. 3)")
    b.set_xlabel("time [s]")
    a.set_title(f"sim:{world}, seed 0, 30 particles")
    a.legend(loc="upper right", fontsize=8)
    for ax in (a, b):
        ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def _maps_figure(path: Path, plan: PaperPlan) -> Path:
    """Figures 5–7 redone: the three filters' maps of one world, seed 0, true walls over
    them (the simulation is run once and shared by the three)."""
    from fusion_slam.pipeline.run import run_pipeline
    from fusion_slam.pipeline.sources import open_source
    from fusion_slam.plotting import MapPanel, save_comparison_figure

    kwargs: dict[str, Any] = {} if plan.duration is None else {"duration": plan.duration}
    source = open_source(f"sim:{MAP_FIGURE_WORLD}", sim_seed=0, **kwargs)
    results = [
        run_pipeline(
            source,
            method=v.method,
            particles=plan.particles,
            seed=0,
            threads=1,
            overrides=dict(v.overrides),
        )
        for v in PAPER_VARIANTS[:3]
    ]
    panels = []
    for v, r in zip(PAPER_VARIANTS[:3], results, strict=True):
        tracks = {"true": source.truth} if source.truth is not None else {}
        tracks[f"{v.label} estimate"] = r.poses
        error = f", ATE {r.metrics.ate.rmse:.3f} m" if r.metrics.ate is not None else ""
        f1 = f", F1 {r.map_accuracy.f1:.3f}" if r.map_accuracy is not None else ""
        panels.append(MapPanel(f"{v.label}{error}{f1}", r.grid, tracks, walls=r.true_grid))
    return save_comparison_figure(path, panels)


def write_paper(
    plan: PaperPlan,
    out: str | os.PathLike[str],
    doc: str | os.PathLike[str],
    *,
    scheduler: str | None = None,
    workers: int | None = None,
    command: str = "fusion-slam paper",
    on_row: Any = None,
) -> Path:
    """Runs ``plan`` on the sweep into ``out`` (resuming what is there) and writes the
    document ``doc`` with its figures in ``images/`` beside it. Returns the document."""
    rows = run_sweep(plan.runs, out, scheduler=scheduler, workers=workers, on_row=on_row)
    doc_path = Path(doc)
    images = doc_path.parent / "images"
    images.mkdir(parents=True, exist_ok=True)
    cells = _by_cell(rows)
    stats = cell_stats(rows, FAIL_OVER_M)
    inputs = [input_name(i) for i in plan.sim_inputs + plan.log_inputs]
    maps = _maps_figure(images / "paper_maps.png", plan)
    series = _time_series_figure(images / "paper_neff_sv.png", Path(out), MAP_FIGURE_WORLD)
    failed = sum(r.get("status") != "ok" for r in rows)
    filter_min = sum(_values(rows, "wall_time_s")) / 60
    lc_note = (
        " (but `fusion + loop closure`, this project's default, beyond the paper)"
        if LOOP_CLOSURE_VARIANT in plan.variants
        else "; `--with-loop-closure` adds this project's default, fusion with loop closure"
    )
    seeds = f"seeds {seed_text(plan.sim_seeds)} on the simulator"
    if plan.log_inputs:
        seeds += f", {seed_text(plan.log_seeds)} on the logs"
    duration = "the whole route" if plan.duration is None else f"{plan.duration:g} s of it"
    text = f"""# The paper's experiment, redone

Written by `{command}`: {len(rows)} runs, {failed} failed, whose filters took
{filter_min:.0f} minutes of compute in all (one thread each; the simulation and reading the
logs come on top). The runs are kept in the sweep folder, so running the command again only
redraws. {plan.particles} particles, {seeds}; the simulator drives {duration}. Each run has
one filter thread. Loop closure is off: these are the paper's filters exactly{lc_note}.

The paper ("Improvement of Particle Filter based on Fusion Method of Gmapping Algorithm Based
on 2D Environment") claims two things: the fusion filter builds the map fastest (its
Table 1) and its maps are more accurate and delicate, without obstacle loss, ghosting or
misalignment (its Figures 5–7, compared by eye). Its world is a Gazebo model whose map it
does not publish, so its figures are beside ours, not comparable to them: its Table 1 is the
time of a whole mapping session in Gazebo, ours the filter's compute time.

## Where the claims hold here

{_caveats(plan, cells)}
{_claims(inputs, cells)}

## Table 1, redone: the time to build the map

{_table1(inputs, cells)}

"Map built in" is the filter's compute time over the whole input (the mean over the seeds),
not counting the simulation or reading the log.

## Accuracy

The error is the ATE RMSE against the simulator's ground truth, or the mean translational
relation error (Kümmerle et al. 2009) on the logs; mean ± standard deviation over the seeds,
and the runs over {FAIL_OVER_M} m. Map F1 (within 0.1 m) and the distance to the true walls
are the simulator's.

{_accuracy(plan.variants, inputs, cells, stats)}

## Ablation: what each of F1, F2 and F3 adds or costs

Each switched off alone, against `fusion` over the same seeds (the mean paired difference ±
its standard error; negative is lower with the part switched off).

{_ablation(inputs, cells)}

## The maps (the paper's Figures 5–7)

The three filters on `sim:{MAP_FIGURE_WORLD}`, seed 0, with the true walls drawn over the
maps and the true path in green:

![The three filters' maps of {MAP_FIGURE_WORLD}]({os.path.relpath(maps, doc_path.parent)})
"""
    if series is not None:
        text += f"""
## N_e and SV over time

The effective number of particles and the sample variance of eq. 3 at each processed scan,
`sim:{MAP_FIGURE_WORLD}` seed 0:

![N_e and SV over time]({os.path.relpath(series, doc_path.parent)})
"""
    doc_path.write_text(text, encoding="utf-8")
    return doc_path
