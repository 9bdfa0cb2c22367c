"""Benchmark: how a filter's relations error on a real log spreads over many seeds.

On a log with long loops (aces) one run's error depends on which lineage survives until the
loops close, so a single seed is a draw, not a measurement. This runs ``fusion-slam run`` once
per (method, seed), two processes at a time by default (one filter thread each), and reports
every seed's mean translational relation error with the mean, median, worst and the number of
seeds at or under a target; with several methods, each against the first, seed by seed (the
mean paired difference and its standard error). Two more columns split the error by how far
apart the related times are: under 5 s (the local accuracy) and 60 s or more (the loop
closures), each the mean over the seeds. The last two are the particles' position spread
(``Diagnostics.position_spread_m``): averaged over each run's processed scans, and at the
second times of the relations 60 s or more apart (how wide the cloud was when a loop had to
close), each then averaged over the seeds.

Usage (from the repository root; about 30 s per aces run and 60 s per intel run on one core):

    python benches/seed_spread.py --log aces --seeds 0-23 --methods fusion,gmapping \\
        --out bench_out/spread --markdown bench_out/spread.md
    python benches/seed_spread.py --log aces --seeds 0-23 --set observation_gain=1

Not a test: nothing is asserted.
"""

from __future__ import annotations

import argparse
import math
import statistics
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path

import numpy as np

# benches/ is on sys.path when this script runs
from radish_logs import add_log_options, bench_parser, log_files, publish, run_one

from fusion_slam.eval import REVISIT_GAP_S, read_relations
from fusion_slam.eval.relations import nearest_index


def parse_seeds(text: str) -> list[int]:
    """``"0-3,7"`` → ``[0, 1, 2, 3, 7]``."""
    seeds: list[int] = []
    for part in text.split(","):
        part = part.strip()
        if not part:
            continue
        if "-" in part:
            first, last = (int(v) for v in part.split("-", 1))
            if last < first:
                raise argparse.ArgumentTypeError(f"empty seed range {part!r}")
            seeds.extend(range(first, last + 1))
        else:
            seeds.append(int(part))
    if not seeds:
        raise argparse.ArgumentTypeError("no seed given")
    return seeds


@dataclass(frozen=True)
class RunError:
    """Mean translational relation errors of one run, metres: over all relations, over those
    under 5 s apart and over those 60 s or more apart (``nan`` when there are none); and the
    particles' position spread, metres: the mean over the processed scans, and the mean over
    the relations 60 s or more apart of the spread at the scan nearest their second time."""

    all: float
    local: float
    revisits: float
    spread: float
    spread_at_revisits: float


def spread_at_revisits(diagnostics_csv: Path, relations: Path) -> float:
    """Mean, over the relations 60 s or more apart, of ``position_spread_m`` at the scan whose
    stamp is nearest the relation's second time (metres; ``nan`` without such relations)."""
    table = np.genfromtxt(diagnostics_csv, delimiter=",", names=True)
    stamps, spread = table["stamp"], table["position_spread_m"]
    rel = read_relations(relations)
    t2 = rel.t2[np.abs(rel.t2 - rel.t1) >= REVISIT_GAP_S]
    if t2.size == 0:
        return math.nan
    order = np.argsort(stamps, kind="stable")
    return float(np.mean(spread[order[nearest_index(stamps[order], t2)]]))


def mean_error(
    log: Path, relations: Path, method: str, seed: int, particles: int, sets: list[str], out: Path
) -> RunError:
    """One run (one filter thread, no figure); its mean translational relation errors."""
    extra = ["--no-figure", *(a for s in sets for a in ("--set", s))]
    summary = run_one(log, relations, method, particles, 1, out, seed, extra)
    scored = summary["relations"]
    spread = summary["diagnostics"].get("mean_position_spread_m")

    def mean(key: str) -> float:
        stats = scored.get(key)
        return float(stats["mean"]) if stats else math.nan

    return RunError(
        mean("translational_m"),
        mean("translational_m_local"),
        mean("translational_m_revisits"),
        math.nan if spread is None else float(spread),
        spread_at_revisits(out / "diagnostics.csv", relations),
    )


def spread_table(results: dict[str, dict[int, RunError]], target: float) -> str:
    """Markdown: one row per method with every seed's error and the summary figures."""
    lines = [
        f"| method | per seed [m] | mean [m] | median [m] | worst [m] | seeds ≤ {target} m "
        "| under 5 s apart, mean [m] | 60 s or more apart, mean [m] "
        "| particle spread, mean [m] | particle spread at the revisits, mean [m] |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for method, by_seed in results.items():
        runs = [by_seed[s] for s in sorted(by_seed)]
        values = [r.all for r in runs]
        per_seed = " / ".join(f"{v:.4f}" for v in values)
        within = sum(v <= target for v in values)
        local = statistics.fmean(r.local for r in runs)
        revisits = statistics.fmean(r.revisits for r in runs)
        spread = statistics.fmean(r.spread for r in runs)
        at_revisits = statistics.fmean(r.spread_at_revisits for r in runs)
        lines.append(
            f"| {method} | {per_seed} | {statistics.fmean(values):.4f} | "
            f"{statistics.median(values):.4f} | {max(values):.4f} | {within} / {len(values)} "
            f"| {local:.4f} | {revisits:.4f} | {spread:.4f} | {at_revisits:.4f} |"
        )
    return "\n".join(lines)


def paired_lines(results: dict[str, dict[int, RunError]]) -> list[str]:
    """Each method after the first against the first, seed by seed: the mean of the paired
    differences of the mean error (this one − the first) with its standard error, and the
    seeds where this one is lower. Empty with one method or fewer than two seeds."""
    methods = list(results)
    lines = []
    for other in methods[1:]:
        seeds = sorted(set(results[methods[0]]) & set(results[other]))
        if len(seeds) < 2:
            continue
        diff = [results[other][s].all - results[methods[0]][s].all for s in seeds]
        se = statistics.stdev(diff) / math.sqrt(len(diff))
        lower = sum(d < 0 for d in diff)
        lines.append(
            f"{other} − {methods[0]}, paired over {len(seeds)} seeds: "
            f"{statistics.fmean(diff):+.4f} ± {se:.4f} m (standard error); "
            f"{other} lower on {lower} of {len(seeds)}"
        )
    return lines


def main(argv: list[str] | None = None) -> int:
    """Runs the seeds; prints (and optionally writes) the markdown table."""
    parser = bench_parser(__doc__)
    add_log_options(parser)
    parser.add_argument(
        "--methods", default="fusion", help="comma-separated methods (default: fusion)"
    )
    parser.add_argument(
        "--seeds",
        type=parse_seeds,
        default=parse_seeds("0-11"),
        help="seeds as ranges and lists, e.g. 0-23 or 0,4,9 (default: 0-11)",
    )
    parser.add_argument("--particles", type=int, default=30, help="per filter (default: 30)")
    parser.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="NAME=VALUE",
        help="a SlamConfig field, passed to every run; repeatable",
    )
    parser.add_argument("--jobs", type=int, default=2, help="runs at the same time (default: 2)")
    parser.add_argument(
        "--target", type=float, default=0.040, help="metres, for the count (default: 0.040)"
    )
    parser.add_argument(
        "--out",
        type=Path,
        default=Path("bench_out/spread"),
        help="run outputs go under OUT/LOG/METHOD-sSEED (default: bench_out/spread)",
    )
    parser.add_argument("--markdown", type=Path, help="also write the table to this file")
    args = parser.parse_args(argv)
    log, relations = log_files(parser, args)
    if args.jobs < 1:
        parser.error("--jobs must be at least 1")
    methods = [m for m in args.methods.split(",") if m]
    jobs = [(m, s) for m in methods for s in args.seeds]
    with ThreadPoolExecutor(max_workers=args.jobs) as pool:
        errors = list(
            pool.map(
                lambda job: mean_error(
                    log,
                    relations,
                    job[0],
                    job[1],
                    args.particles,
                    args.set,
                    args.out / args.log / f"{job[0]}-s{job[1]}",
                ),
                jobs,
            )
        )
    results: dict[str, dict[int, RunError]] = {m: {} for m in methods}
    for (method, seed), error in zip(jobs, errors, strict=True):
        results[method][seed] = error
    settings = " ".join(f"--set {s}" for s in args.set) or "defaults"
    seeds = args.seeds
    contiguous = seeds == list(range(seeds[0], seeds[0] + len(seeds)))
    if len(seeds) == 1:
        named = str(seeds[0])
    elif contiguous:
        named = f"{seeds[0]}–{seeds[-1]}"
    else:
        named = ", ".join(map(str, seeds))
    text = (
        f"{args.log}, {args.particles} particles, seed{'s' * (len(seeds) > 1)} {named} "
        f"({len(seeds)}), {settings}\n\n" + spread_table(results, args.target)
    )
    paired = paired_lines(results)
    if paired:
        text += "\n\n" + "\n".join(paired)
    publish(text, args.markdown)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
