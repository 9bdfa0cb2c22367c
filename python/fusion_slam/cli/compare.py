"""``fusion-slam compare``: several methods on the same input, side by side."""

from __future__ import annotations

import argparse
from typing import Any

from fusion_slam.cli.options import (
    add_run_options,
    input_help,
    open_input,
    out_dir,
    pipeline_kwargs,
    progress_wanted,
)
from fusion_slam.cli.output import Notes, check_out_dir, write
from fusion_slam.pipeline import METHODS, InputError, build_config, load_relations, run_pipeline
from fusion_slam.pipeline.report import format_table, latency_line


def add_parser(commands: Any) -> None:
    """Adds the command to the ``fusion-slam`` subcommands."""
    compare = commands.add_parser(
        "compare",
        help="run several methods on the same input and compare them",
        description="Runs each method on the same INPUT (a simulated run is simulated once), "
        "writes each method's outputs into --out/METHOD/, a table into compare.md and "
        "compare.json, and the maps side by side into compare.png.",
    )
    compare.add_argument("input", metavar="INPUT", help=input_help())
    compare.add_argument(
        "--methods",
        type=method_list,
        default=["rbpf", "gmapping", "fusion"],
        metavar="LIST",
        help=f"comma-separated methods from {', '.join(METHODS)} (default: rbpf,gmapping,fusion)",
    )
    add_run_options(compare, particles_default=None, takes_input=True)
    compare.set_defaults(handler=command)


def method_list(text: str) -> list[str]:
    methods = [m.strip() for m in text.split(",") if m.strip()]
    unknown = [m for m in methods if m not in METHODS]
    if not methods:
        raise argparse.ArgumentTypeError(f"no method given; choose from {', '.join(METHODS)}")
    if unknown:
        raise argparse.ArgumentTypeError(
            f"unknown method(s) {unknown}; choose from {', '.join(METHODS)}"
        )
    if len(set(methods)) != len(methods):
        raise argparse.ArgumentTypeError(f"a method is listed twice: {text!r}")
    return methods


def command(args: argparse.Namespace) -> int:
    """Runs ``fusion-slam compare`` with the parsed ``args``; returns the exit code."""
    out = out_dir(args, f"{args.input}-compare")
    check_out_dir(out)
    for method in args.methods:  # each method's outputs go to OUT/METHOD
        check_out_dir(out / method)
    from fusion_slam.pipeline.compare import COMPARISON_NOTE, comparison_rows, write_comparison

    note = Notes(not progress_wanted(args))
    kwargs = pipeline_kwargs(args)
    # Fail on a bad method/config/relations file before the (possibly long) input read.
    for method in args.methods:
        build_config(
            config_file=args.config,
            method=method,
            particles=args.particles,
            overrides=kwargs["overrides"],
        )
    relations = load_relations(args.relations) if args.relations else None
    note(f"reading {args.input} ..." if not args.input.startswith("sim:") else "simulating ...")
    source = open_input(args.input, args)
    note(source.description)
    results = []
    for method in args.methods:
        result = run_pipeline(source, method=method, relations=relations, **kwargs)
        write(result, out / method, figure=not args.no_figure)
        note(f"{method}: {result.wall_time_s:.2f} s, {result.processed_scans} processed scans")
        results.append(result)
    try:
        written = write_comparison(out, results, figure=not args.no_figure)
    except OSError as exc:
        raise InputError(f"cannot write the comparison into {out}: {exc.strerror or exc}") from None
    table = format_table(*comparison_rows(results))
    print(f"scan latency {latency_line(results[0])}")
    print(table)
    print(COMPARISON_NOTE)
    print()
    names = ", ".join(p.name for p in written.values())
    print(f"outputs in {out} ({names}, one directory per method)")
    return 0
