"""``fusion-slam eval``: score an existing trajectory."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

import numpy as np

from fusion_slam.cli.options import add_carmen_options, add_truth_options, carmen_on_error
from fusion_slam.pipeline import InputError, load_relations, open_source
from fusion_slam.pipeline.report import format_table, metric_rows
from fusion_slam.pipeline.sources import is_bag_path


def add_parser(commands: Any) -> None:
    """Adds the command to the ``fusion-slam`` subcommands."""
    ev = commands.add_parser(
        "eval",
        help="score an existing trajectory against relations or a true trajectory",
        description="Scores TRAJECTORY (a TUM file or a CARMEN log, e.g. corrected.clf or a "
        "raw log's own odometry) with --relations and/or against a ground-truth TUM file "
        "(--truth, e.g. the truth.tum of a sim: run), and prints the metric table.",
    )
    ev.add_argument("trajectory", metavar="TRAJECTORY", help="TUM trajectory or CARMEN log")
    ev.add_argument(
        "--truth", metavar="FILE", help="ground-truth TUM trajectory (paired by stamp, 10 ms)"
    )
    ev.add_argument(
        "--odometry",
        metavar="LOG",
        help="CARMEN log whose odometry moves a pose to a relation's time when no pose is "
        "within 0.1 s (default: the trajectory's own log, or the trajectory itself for TUM)",
    )
    add_carmen_options(ev)
    ev.add_argument("--json", metavar="FILE", help="also write the metrics as JSON")
    ev.add_argument(
        "-q", "--quiet", action="store_true", help="accepted for symmetry; eval prints no notes"
    )
    add_truth_options(ev)
    ev.set_defaults(handler=command)


def command(args: argparse.Namespace) -> int:
    """Runs ``fusion-slam eval`` with the parsed ``args``; returns the exit code."""
    import json

    from fusion_slam.pipeline import evaluate_trajectory
    from fusion_slam.pipeline.report import jsonable, metrics_dict
    from fusion_slam.pipeline.trajectory_file import read_trajectory_file, read_tum_file

    if not args.relations and not args.truth:
        raise InputError("eval needs --relations FILE and/or --truth FILE.tum")
    relations = load_relations(args.relations) if args.relations else None
    on_error = carmen_on_error(args)
    stamps, poses, odometry = read_trajectory_file(args.trajectory, carmen_on_error=on_error)
    if args.odometry:
        # A CARMEN log's poses as its lines carry them (what the relations metric expects).
        mode = "auto" if is_bag_path(Path(args.odometry)) else "as_logged"
        odometry = open_source(
            args.odometry, carmen_odometry=mode, carmen_on_error=on_error
        ).odometry
    elif odometry is None:
        odometry = np.column_stack([stamps, poses])
    truth = truth_stamps = None
    if args.truth:
        truth_stamps, truth = read_tum_file(args.truth, "truth")
    metrics = evaluate_trajectory(
        stamps,
        poses,
        relations=relations,
        odometry=odometry,
        truth=truth,
        truth_stamps=truth_stamps,
        align=args.align,
    )
    # The file before the table (a reader that stops early must not stop it being written),
    # a failed write raised after it (a full disk must not hide the table).
    write_error = None
    if args.json:
        data = {"trajectory": args.trajectory, "poses": int(stamps.size), **metrics_dict(metrics)}
        try:
            Path(args.json).write_text(
                json.dumps(jsonable(data), indent=2, allow_nan=False) + "\n", encoding="utf-8"
            )
        except OSError as exc:
            write_error = InputError(f"cannot write {args.json}: {exc.strerror or exc}")
    print(f"{args.trajectory}: {stamps.size} poses")
    print(format_table(("metric", "value"), metric_rows(metrics)))
    if write_error is not None:
        raise write_error
    return 0
