"""``fusion-slam sweep``: inputs × methods × seeds × ``--set`` values on Dask distributed."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from fusion_slam.cli.compare import method_list
from fusion_slam.cli.options import seed_list, whole_number
from fusion_slam.cli.output import check_out_dir
from fusion_slam.pipeline import InputError, build_config
from fusion_slam.pipeline.sweep import (
    FAIL_OVER_M,
    Variant,
    expand_grid,
    run_sweep,
    set_grid,
    write_sweep_report,
)


def add_parser(commands: Any) -> None:
    """Adds the command to the ``fusion-slam`` subcommands."""
    sweep = commands.add_parser(
        "sweep",
        help="run a grid of inputs, methods, seeds and settings on Dask",
        description="Runs every combination of INPUT, --methods, --seeds and --set values, "
        "one filter thread per run, on Dask distributed (a local cluster with one worker per "
        "core, or --scheduler ADDRESS). Each finished run appends a row to OUT/runs.jsonl "
        "(and runs.csv) holding its parameters and every summary.json figure; running the "
        "same sweep again skips the runs already done. The report, OUT/sweep.md and "
        "OUT/sweep.png, gives per input and variant the mean, median and worst error, the "
        "runs over --fail-over, and each variant against the first over the same seeds. "
        "A CARMEN log's relations file is found beside it (aces.clf.bz2 -> aces.relations).",
    )
    sweep.add_argument("inputs", metavar="INPUT", nargs="+", help="CARMEN logs, bags, sim:WORLD")
    sweep.add_argument(
        "--methods",
        type=method_list,
        default=["fusion"],
        metavar="LIST",
        help="comma-separated methods (default: fusion)",
    )
    sweep.add_argument(
        "--seeds",
        type=seed_list,
        default=seed_list("0-23"),
        metavar="LIST",
        help="seeds as ranges and lists, e.g. 0-23 or 0,4,9; a sim: input's simulator seed "
        "follows the filter's, so each seed is another route noise (default: 0-23)",
    )
    sweep.add_argument(
        "--particles", type=whole_number(1), default=30, metavar="N", help="(default: 30)"
    )
    sweep.add_argument(
        "--set",
        metavar="NAME=V1,V2",
        action="append",
        default=[],
        type=_values,
        help="a SlamConfig field and the values to sweep (repeatable; the grid takes every "
        "combination)",
    )
    sweep.add_argument(
        "--duration", metavar="S", type=float, help="simulated seconds (sim: inputs)"
    )
    sweep.add_argument(
        "--scheduler",
        metavar="ADDRESS",
        help="an existing Dask scheduler, e.g. tcp://10.0.0.5:8786 (its workers must import "
        "fusion_slam and read the inputs at the same paths; default: a local cluster)",
    )
    sweep.add_argument(
        "--workers",
        type=whole_number(1),
        metavar="N",
        help="worker processes of the local cluster (default: one per core)",
    )
    sweep.add_argument(
        "--fail-over",
        type=float,
        default=FAIL_OVER_M,
        metavar="M",
        help=f"a run over this error counts as failed, metres (default: {FAIL_OVER_M})",
    )
    sweep.add_argument("--out", metavar="DIR", default="sweep", help="(default: sweep)")
    sweep.add_argument("-q", "--quiet", action="store_true", help="no line per finished run")
    sweep.set_defaults(handler=command)


def _values(text: str) -> tuple[str, list[Any]]:
    from fusion_slam.cli.options import parse_assignment

    name, _, values = text.partition("=")
    if not values:
        raise argparse.ArgumentTypeError(f"expected NAME=V1,V2,..., got {text!r}")
    parsed = [parse_assignment(f"{name}={v}")[1] for v in values.split(",") if v.strip()]
    if not parsed:
        raise argparse.ArgumentTypeError(f"no value given for {name!r}")
    return name.strip(), parsed


def command(args: argparse.Namespace) -> int:
    """Runs ``fusion-slam sweep`` with the parsed ``args``; returns the exit code."""
    out = Path(args.out)
    check_out_dir(out)
    for spec in args.inputs:
        if not spec.startswith("sim:") and not Path(spec).exists():
            raise InputError(f"input {spec} does not exist")
    try:
        combos = set_grid(args.set)
    except ValueError as exc:
        raise InputError(str(exc)) from None
    variants = [Variant.of(m, c) for m in args.methods for c in combos]
    for v in variants:  # a bad field or value fails here, not in every worker
        build_config(method=v.method, particles=args.particles, overrides=dict(v.overrides))
    options = {} if args.duration is None else {"duration": args.duration}
    runs = expand_grid(args.inputs, variants, args.seeds, args.particles, options)

    def progress(row: dict[str, Any], done: int, total: int) -> None:
        if args.quiet:
            return
        what = f"{row['input']} {row['variant']} seed {row['seed']}"
        status = row.get("error") if row["status"] != "ok" else "ok"
        print(f"[{done}/{total}] {what}: {status}", file=sys.stderr, flush=True)

    try:
        rows = run_sweep(runs, out, scheduler=args.scheduler, workers=args.workers, on_row=progress)
    except ImportError as exc:
        raise InputError(str(exc)) from None
    text, written = write_sweep_report(out, rows, args.fail_over)
    print(text)
    print(f"outputs in {out} ({', '.join(p.name for p in written)}; one folder per run in runs/)")
    return 0
