"""``fusion-slam run``: one filter over a log, a bag or a simulated world."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

import numpy as np

from fusion_slam.cli.options import (
    add_method_option,
    add_run_options,
    input_help,
    open_input,
    out_dir,
    pipeline_kwargs,
    progress_wanted,
)
from fusion_slam.cli.output import Notes, check_out_dir, write_before_printing
from fusion_slam.pipeline import InputError, PipelineResult, Source, run_pipeline
from fusion_slam.pipeline.report import format_table, result_table, run_rows


def add_parser(commands: Any) -> None:
    """Adds the command to the ``fusion-slam`` subcommands."""
    run = commands.add_parser(
        "run",
        help="run SLAM over a log, a bag or a simulated world",
        description="Runs one filter over INPUT and writes trajectory.tum, odometry.tum, "
        "truth.tum (with ground truth), corrected.clf (for scans in a 180° fan from -90°, "
        "the one FLASER lines carry), map.pgm + "
        "map.yaml, map.png, "
        "diagnostics.csv and summary.json into --out; prints timing, memory and the metrics "
        "the ground truth allows (relations with --relations; ATE, RPE and map accuracy for "
        "sim: inputs).",
    )
    run.add_argument("input", metavar="INPUT", help=input_help())
    add_method_option(run)
    add_run_options(run, particles_default=None, takes_input=True)
    state = run.add_argument_group("save and resume")
    state.add_argument(
        "--save",
        metavar="STATE.fslam",
        help="write the filter's whole state here at the end (maps, particles, trajectory, "
        "loop-closure graph), to go on later with --resume",
    )
    state.add_argument(
        "--resume",
        metavar="STATE.fslam",
        help="go on from a saved state with INPUT's scans: the saved filter keeps its "
        "configuration (--method, --particles, --config, --set and --scan-latency are "
        "refused; --threads may change); a new recording's clock and odometry are moved to "
        "start where the filter left off. The outputs cover INPUT's scans; the map is the "
        "whole map",
    )
    live = run.add_argument_group("live view (the 'viz' extra: rerun-sdk)")
    live.add_argument(
        "--rerun",
        action="store_true",
        help="open a Rerun viewer and show the run in it as it maps: map, particles, scan, "
        "trajectories, N_e, SV and match score, loop closures (docs/VIZ.md)",
    )
    live.add_argument(
        "--rerun-save",
        metavar="FILE.rrd",
        help="write the same to a Rerun recording, to open with 'rerun FILE.rrd'",
    )
    run.set_defaults(handler=command)


def _print_run(result: PipelineResult) -> None:
    print(format_table(("run", ""), run_rows(result)))
    print()
    print(result_table(result))
    print()


def command(args: argparse.Namespace) -> int:
    """Runs ``fusion-slam run`` with the parsed ``args``; returns the exit code."""
    out = out_dir(args, args.input)
    check_out_dir(out)
    if args.save:
        save = Path(args.save)
        if save.is_dir():
            raise InputError(f"--save {save} is a folder; give a file name, e.g. {save}/run.fslam")
        check_out_dir(save.parent)  # created at the end if missing, as --out is
    note = Notes(not progress_wanted(args))
    note(f"reading {args.input} ..." if not args.input.startswith("sim:") else "simulating ...")
    source: str | Source = args.input
    viz = None
    if args.rerun or args.rerun_save:
        from fusion_slam.viz import RerunLogger

        source = open_input(args.input, args)  # the live view draws its true path
        truth = None
        if source.truth is not None:
            truth = np.column_stack([source.stamps, source.truth])
        try:
            viz = RerunLogger(spawn=args.rerun, save=args.rerun_save, truth=truth)
        except (ImportError, OSError) as exc:
            raise InputError(f"--rerun: {exc}") from None
    try:
        result = run_pipeline(
            source,
            method=args.method,
            relations=args.relations,
            resume=args.resume,
            save=args.save,
            observer=None if viz is None else viz.log_step,
            **pipeline_kwargs(args),
        )
    finally:
        if viz is not None:
            viz.close()
    _, write_error = write_before_printing(result, out, figure=not args.no_figure)
    _print_run(result)
    if write_error is not None:
        raise write_error
    print(f"outputs in {out}")
    if args.rerun_save:
        print(f"Rerun recording in {args.rerun_save} (open it with: rerun {args.rerun_save})")
    if args.save:
        print(f"state saved to {args.save}")
    return 0
