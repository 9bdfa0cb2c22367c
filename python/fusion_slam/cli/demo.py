"""``fusion-slam demo``: map a simulated world and print how well it went."""

from __future__ import annotations

import argparse
import time
from typing import Any

from fusion_slam.cli.options import (
    add_method_option,
    add_run_options,
    open_input,
    out_dir,
    pipeline_kwargs,
    progress_wanted,
)
from fusion_slam.cli.output import Notes, check_out_dir, write_before_printing
from fusion_slam.pipeline import run_pipeline
from fusion_slam.pipeline.report import number

DEMO_WORLD = "turtlebot3_house"
"""The simulator world ``fusion-slam demo`` maps."""
DEMO_FILES = ("trajectory", "truth", "map", "map_yaml", "figure", "summary")
"""Output roles ``fusion-slam demo`` writes (see :mod:`fusion_slam.pipeline.outputs`)."""


def add_parser(commands: Any) -> None:
    """Adds the command to the ``fusion-slam`` subcommands."""
    demo = commands.add_parser(
        "demo",
        help=f"map the simulated {DEMO_WORLD} with the fusion filter",
        description=f"Maps the simulated {DEMO_WORLD} with the fusion filter and writes "
        "map.pgm + map.yaml (ROS map_server), map.png (with the true and estimated "
        "trajectories), trajectory.tum, truth.tum and summary.json; prints the trajectory "
        "error against ground truth (and raw odometry's) and the compute time.",
    )
    add_method_option(demo)
    add_run_options(demo, particles_default=None, takes_input=False)
    demo.set_defaults(handler=command)


def command(args: argparse.Namespace) -> int:
    """Runs ``fusion-slam demo`` with the parsed ``args``; returns the exit code."""
    out = out_dir(args, "demo")
    check_out_dir(out)
    note = Notes(not progress_wanted(args))
    note(f"simulating {DEMO_WORLD} ...")
    start = time.perf_counter()
    source = open_input(f"sim:{DEMO_WORLD}", args)
    simulated = time.perf_counter() - start
    note(f"{source.description} (simulated in {simulated:.1f} s); mapping ...")
    kwargs = pipeline_kwargs(args)
    result = run_pipeline(source, method=args.method, **kwargs)
    files, write_error = write_before_printing(
        result, out, figure=not args.no_figure, files=DEMO_FILES
    )
    ate, odo = result.metrics.ate, result.odometry_metrics.ate
    print(
        f"{DEMO_WORLD}: {result.method} filter, {result.config.particles} particles, "
        f"{result.scans} scans over {source.scans[-1].stamp - source.scans[0].stamp:.0f} s "
        "of simulated driving"
    )
    if ate is not None and odo is not None:
        print(
            f"trajectory error (ATE RMSE) against ground truth: {ate.rmse:.3f} m  "
            f"(raw odometry: {odo.rmse:.3f} m)"
        )
    accuracy = result.map_accuracy
    if accuracy is not None:
        print(
            f"map accuracy within {accuracy.tolerance:g} m: F1 {number(accuracy.f1, 3)} "
            f"(precision {number(accuracy.precision, 3)}, recall {number(accuracy.recall, 3)}), "
            "mean distance to the true walls "
            f"{number(accuracy.distance.mean if accuracy.distance else None, 3)} m"
        )
    print(
        f"compute time: {result.wall_time_s:.1f} s for {result.processed_scans} processed scans "
        f"({number(result.ms_per_processed_scan, 1)} ms each); simulation {simulated:.1f} s"
    )
    if write_error is not None:
        raise write_error
    names = ", ".join(sorted(p.name for p in files.values()))
    print(f"wrote {names} in {out.resolve()}")
    return 0
