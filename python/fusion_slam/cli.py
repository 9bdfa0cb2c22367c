"""The ``fusion-slam`` command line: ``demo``, ``run``, ``eval`` and ``compare``.

Results go to stdout, progress and notes to stderr. A user mistake (missing file, wrong format,
bad parameter, unknown world) prints one line ``fusion-slam: error: ...`` on stderr and exits
with a non-zero code (2 for bad command-line syntax, 1 otherwise), never a traceback.
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import time
import warnings
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any, NoReturn, TextIO

import numpy as np

from fusion_slam.io.carmen import ODOMETRY_MODES
from fusion_slam.pipeline import (
    METHODS,
    InputError,
    PipelineResult,
    Source,
    build_config,
    load_relations,
    open_source,
    run_pipeline,
)
from fusion_slam.pipeline.report import (
    format_table,
    latency_line,
    metric_rows,
    number,
    result_table,
    run_rows,
)
from fusion_slam.pipeline.sources import is_bag_path

__all__ = ["main", "DEMO_WORLD"]

PROG = "fusion-slam"
DEMO_WORLD = "turtlebot3_house"
"""The simulator world ``fusion-slam demo`` maps."""
DEMO_FILES = ("trajectory", "truth", "map", "map_yaml", "figure", "summary")
"""Output roles ``fusion-slam demo`` writes (see :mod:`fusion_slam.pipeline.outputs`)."""


class _UsageError(Exception):
    """Bad command-line syntax (raised instead of argparse's multi-line exit)."""


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> NoReturn:
        raise _UsageError(f"{message} (see '{self.prog} --help')")


def _whole_number(minimum: int) -> Callable[[str], int]:
    """An argparse type: an int >= ``minimum``."""

    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected a whole number, got {text!r}") from None
        if value < minimum:
            raise argparse.ArgumentTypeError(f"must be >= {minimum}, got {value}")
        return value

    return parse


def _latency(text: str) -> float | str:
    """An argparse type: ``auto`` or a number of seconds >= 0."""
    if text == "auto":
        return text
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"expected 'auto' or a number of seconds, got {text!r}"
        ) from None
    if not (math.isfinite(value) and value >= 0):
        raise argparse.ArgumentTypeError(f"must be a number of seconds >= 0, got {text}")
    return value


def _positive_float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not (math.isfinite(value) and value > 0):
        raise argparse.ArgumentTypeError(f"must be a positive number, got {text}")
    return value


def _laser_offset(text: str) -> tuple[float, float, float]:
    parts = text.split(",")
    try:
        values = [float(v) for v in parts]
    except ValueError:
        values = []
    if len(values) != 3 or not all(math.isfinite(v) for v in values):
        raise argparse.ArgumentTypeError(
            f"expected X,Y,YAW (three numbers: metres, metres, radians), got {text!r}"
        )
    return (values[0], values[1], values[2])


def _yes_no(value: str | None) -> bool | None:
    return None if value is None else value == "yes"


def _method_list(text: str) -> list[str]:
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


def _route(text: str) -> str | list[tuple[float, float]]:
    """``explore`` or waypoints ``x,y;x,y;...`` (metres)."""
    if text.strip() == "explore":
        return "explore"
    points = []
    for part in text.split(";"):
        xy = part.split(",")
        try:
            x, y = (float(v) for v in xy)
        except ValueError:
            raise argparse.ArgumentTypeError(
                f"expected 'explore' or waypoints 'x,y;x,y;...' in metres, got {text!r}"
            ) from None
        if not (math.isfinite(x) and math.isfinite(y)):
            raise argparse.ArgumentTypeError(f"waypoints must be finite, got {part!r}")
        points.append((x, y))
    return points


def _assignment(text: str) -> tuple[str, Any]:
    import yaml

    from fusion_slam.yaml_numbers import load_yaml

    name, sep, value = text.partition("=")
    if not sep or not name.strip():
        raise argparse.ArgumentTypeError(f"expected NAME=VALUE, got {text!r}")
    try:
        parsed = load_yaml(value)
    except yaml.YAMLError:
        parsed = value
    return name.strip(), parsed


# -- parser ----------------------------------------------------------------------------------


def _add_output_options(p: argparse.ArgumentParser, default_out: str) -> None:
    p.add_argument(
        "--out",
        metavar="DIR",
        default=default_out,
        help=f"output directory, created if needed (default: {default_out})",
    )
    shown = p.add_mutually_exclusive_group()
    shown.add_argument(
        "--progress",
        dest="progress",
        action="store_true",
        default=None,
        help="show a progress bar (default: only when stdout and stderr are terminals)",
    )
    shown.add_argument(
        "-q",
        "--quiet",
        action="store_true",
        help="no progress bar and no notes on stderr; warnings and results are still printed",
    )


def _add_filter_options(p: argparse.ArgumentParser, *, particles_default: int | None) -> None:
    default = "the config file's, else 30" if particles_default is None else particles_default
    p.add_argument(
        "--particles",
        metavar="N",
        type=_whole_number(1),
        default=particles_default,
        help=f"number of particles (default: {default})",
    )
    p.add_argument(
        "--config",
        metavar="FILE",
        help="YAML file of SlamConfig field names or of slam_gmapping parameter names (one "
        "kind only, or under a top-level 'fusion_slam:' / 'slam_gmapping:' key); the options "
        "given here override it",
    )
    p.add_argument(
        "--seed",
        metavar="N",
        type=_whole_number(0),
        default=None,
        help="random seed (default: the config file's, else 0)",
    )
    p.add_argument(
        "--threads",
        metavar="N",
        type=_whole_number(0),
        default=None,
        help="worker threads, 0 = one per core (default); results do not depend on it",
    )


def _add_truth_options(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--relations",
        metavar="FILE",
        help="score with a relations file (Kümmerle et al. 2009; only the relations within "
        "the input's time span are used)",
    )
    p.add_argument(
        "--align",
        action="store_true",
        help="SE(2)-align the estimate to the ground truth before the ATE (default: no "
        "alignment; runs start at the true pose)",
    )


def _add_advanced_options(p: argparse.ArgumentParser, *, bag_options: bool) -> None:
    g = p.add_argument_group("advanced")
    g.add_argument(
        "--set",
        metavar="NAME=VALUE",
        type=_assignment,
        action="append",
        default=[],
        help="set a SlamConfig field, e.g. --set linear_update=0.5 (repeatable; overrides all)",
    )
    g.add_argument(
        "--duration",
        metavar="S",
        type=_positive_float,
        help="simulated seconds (sim: inputs; default: the whole route)",
    )
    g.add_argument(
        "--route",
        default="explore",
        type=_route,
        metavar="ROUTE",
        help="simulator route (sim: inputs): 'explore', the world's built-in route (default), "
        "or waypoints in metres as 'x,y;x,y;...' (a world JSON without a 'route' needs them)",
    )
    g.add_argument(
        "--sim-seed",
        metavar="N",
        type=_whole_number(0),
        help="simulator seed (sim: inputs; default: --seed, else 0)",
    )
    if bag_options:
        g.add_argument(
            "--scan-topic", metavar="TOPIC", help="a bag's LaserScan topic (default: the only one)"
        )
        g.add_argument(
            "--odom-topic",
            metavar="TOPIC",
            help="a bag's Odometry topic (default: the only one, else odom -> base on /tf)",
        )
        g.add_argument(
            "--base-frame",
            metavar="FRAME",
            help="a bag's robot frame for odometry from /tf (default: the only child of odom)",
        )
        g.add_argument(
            "--odom-frame",
            metavar="FRAME",
            help="a bag's odometry frame on /tf (default: the parent of --base-frame, else odom)",
        )
        g.add_argument(
            "--tf-topic",
            metavar="TOPIC",
            help="a bag's tf topic, e.g. /robot1/tf; its static transforms are on TOPIC_static "
            "(default: /tf)",
        )
        g.add_argument(
            "--laser-offset",
            metavar="X,Y,YAW",
            type=_laser_offset,
            help="a bag's laser pose on the robot in metres and radians, instead of the one tf "
            "gives (whether it is upside down still comes from tf; see --laser-upside-down)",
        )
        g.add_argument(
            "--laser-upside-down",
            choices=("yes", "no"),
            default=None,
            help="whether a bag's laser is mounted upside down (its beams sweep clockwise), "
            "instead of what tf says (default: tf's; upright without tf)",
        )
        g.add_argument(
            "--carmen-odometry",
            choices=ODOMETRY_MODES,
            default="auto",
            help="a CARMEN log's scan odometry: interpolated at each scan's stamp between the ODOM "
            "readings around it, or as the scan line carries it (the last ODOM reading); auto "
            "interpolates when the log's stamps never go backwards (default: auto)",
        )
        g.add_argument(
            "--scan-latency",
            metavar="SECONDS|auto",
            type=_latency,
            default="auto",
            help="seconds between a scan's acquisition and its stamp (odometry is taken that much "
            "earlier); auto: the config file's scan_latency if it sets one, else estimated from "
            "the log by comparing scan-matched and odometry heading changes (the simulator's is "
            "0); --set scan_latency=S wins over both (default: auto)",
        )
    g.add_argument("--no-figure", action="store_true", help="do not draw the PNG figure(s)")


def _add_carmen_options(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--skip-bad-lines",
        action="store_true",
        help="skip a CARMEN log's malformed lines, with a warning counting them, instead of "
        "stopping at the first (a cut-off last line with no newline is always skipped)",
    )


def _add_run_options(
    p: argparse.ArgumentParser, *, particles_default: int | None, takes_input: bool
) -> None:
    """The options of the commands that run filters (demo; run and compare take an INPUT)."""
    _add_filter_options(p, particles_default=particles_default)
    if takes_input:
        _add_truth_options(p)
        _add_carmen_options(p)
    _add_output_options(p, ".")
    _add_advanced_options(p, bag_options=takes_input)


def _add_method_option(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--method",
        choices=METHODS,
        default=None,
        help="filter (default: the config file's, else fusion); 'improved' is fusion with "
        "the fused weight and resampling off (Grisetti et al. 2007)",
    )


def _input_help() -> str:
    from fusion_slam.sim import Simulator

    return (
        "a CARMEN log (.clf, .clf.gz, .clf.bz2), a ROS bag (.bag file or ROS 2 directory; "
        "needs the 'bags' extra) or sim:WORLD (the simulator, with ground truth; WORLD is "
        f"one of {', '.join(Simulator.worlds())} or a world JSON file)"
    )


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``fusion-slam``."""
    parser = _Parser(
        prog=PROG,
        description="Particle-filter 2D laser SLAM (rbpf, gmapping, fusion) on logs, bags and "
        "a TurtleBot simulator, with accuracy metrics.",
        epilog="examples:\n"
        "  fusion-slam demo\n"
        "  fusion-slam run intel.clf.bz2 --relations intel.relations --out out/intel\n"
        "  fusion-slam run sim:turtlebot3_house --method gmapping --particles 30\n"
        "  fusion-slam compare sim:turtlebot3_house --methods rbpf,gmapping,fusion --out cmp\n"
        "  fusion-slam eval out/intel/trajectory.tum --relations intel.relations\n\n"
        "Run 'fusion-slam COMMAND --help' for a command's options.",
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    from fusion_slam import __version__

    parser.add_argument("--version", action="version", version=f"%(prog)s {__version__}")
    commands = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    commands.required = True

    demo = commands.add_parser(
        "demo",
        help=f"map the simulated {DEMO_WORLD} with the fusion filter",
        description=f"Maps the simulated {DEMO_WORLD} with the fusion filter and writes "
        "map.pgm + map.yaml (ROS map_server), map.png (with the true and estimated "
        "trajectories), trajectory.tum, truth.tum and summary.json; prints the trajectory "
        "error against ground truth (and raw odometry's) and the compute time.",
    )
    _add_method_option(demo)
    _add_run_options(demo, particles_default=None, takes_input=False)
    demo.set_defaults(handler=_cmd_demo)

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
    run.add_argument("input", metavar="INPUT", help=_input_help())
    _add_method_option(run)
    _add_run_options(run, particles_default=None, takes_input=True)
    run.set_defaults(handler=_cmd_run)

    compare = commands.add_parser(
        "compare",
        help="run several methods on the same input and compare them",
        description="Runs each method on the same INPUT (a simulated run is simulated once), "
        "writes each method's outputs into --out/METHOD/, a table into compare.md and "
        "compare.json, and the maps side by side into compare.png.",
    )
    compare.add_argument("input", metavar="INPUT", help=_input_help())
    compare.add_argument(
        "--methods",
        type=_method_list,
        default=["rbpf", "gmapping", "fusion"],
        metavar="LIST",
        help=f"comma-separated methods from {', '.join(METHODS)} (default: rbpf,gmapping,fusion)",
    )
    _add_run_options(compare, particles_default=None, takes_input=True)
    compare.set_defaults(handler=_cmd_compare)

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
    _add_carmen_options(ev)
    ev.add_argument("--json", metavar="FILE", help="also write the metrics as JSON")
    ev.add_argument(
        "-q", "--quiet", action="store_true", help="accepted for symmetry; eval prints no notes"
    )
    _add_truth_options(ev)
    ev.set_defaults(handler=_cmd_eval)
    return parser


# -- helpers ---------------------------------------------------------------------------------


class _Notes:
    """Notes on stderr, only next to a progress bar (so errors stay alone on stderr)."""

    def __init__(self, quiet: bool, stream: TextIO | None = None) -> None:
        self.quiet = quiet
        self.stream = stream

    def __call__(self, message: str) -> None:
        if not self.quiet:
            print(message, file=self.stream or sys.stderr, flush=True)


def _progress_wanted(args: argparse.Namespace) -> bool:
    if getattr(args, "quiet", False):
        return False
    if getattr(args, "progress", None):
        return True
    return sys.stdout.isatty() and sys.stderr.isatty()


def _input_kwargs(args: argparse.Namespace) -> dict[str, Any]:
    """How to read the input (a bag's topics, frames and mount, a CARMEN log's odometry and bad
    lines, the simulator's run): the options ``open_source`` and ``run_pipeline`` share."""
    return {
        "duration": args.duration,
        "route": args.route,
        "scan_topic": getattr(args, "scan_topic", None),
        "odom_topic": getattr(args, "odom_topic", None),
        "base_frame": getattr(args, "base_frame", None),
        "odom_frame": getattr(args, "odom_frame", None),
        "tf_topic": getattr(args, "tf_topic", None),
        "laser_offset": getattr(args, "laser_offset", None),
        "laser_upside_down": _yes_no(getattr(args, "laser_upside_down", None)),
        "carmen_odometry": getattr(args, "carmen_odometry", "auto"),
        "carmen_on_error": _carmen_on_error(args),
    }


def _pipeline_kwargs(args: argparse.Namespace) -> dict[str, Any]:
    return {
        "particles": args.particles,
        "config_file": getattr(args, "config", None),
        "seed": args.seed,
        "threads": args.threads,
        "overrides": dict(args.set) or None,
        "align": getattr(args, "align", False),
        "sim_seed": args.sim_seed,
        "scan_latency": getattr(args, "scan_latency", "auto"),
        "progress": _progress_wanted(args),
        **_input_kwargs(args),
    }


def _print_run(result: PipelineResult) -> None:
    print(format_table(("run", ""), run_rows(result)))
    print()
    print(result_table(result))
    print()


def _open_input(spec: str, args: argparse.Namespace) -> Source:
    sim_seed = (args.seed or 0) if args.sim_seed is None else args.sim_seed
    return open_source(spec, sim_seed=sim_seed, **_input_kwargs(args))


def _carmen_on_error(args: argparse.Namespace) -> str:
    """``read_carmen``'s ``on_error`` for ``--skip-bad-lines``."""
    return "skip" if getattr(args, "skip_bad_lines", False) else "raise"


def _check_out_dir(out: Path) -> None:
    """Refuses, before any long work, an output path that is a file or lies under one, and
    one whose nearest existing directory cannot be written to (nothing is created here)."""
    if out.exists() and not out.is_dir():
        raise InputError(f"--out {out} is a file; give a directory (it is created if missing)")
    if out.is_symlink() and not out.exists():
        raise InputError(f"--out {out} is a symbolic link to nothing (or a loop)")
    existing = out.absolute()
    while not existing.exists():
        existing = existing.parent
    if not existing.is_dir():
        raise InputError(f"--out {out} lies under {existing}, which is a file")
    if not os.access(existing, os.W_OK | os.X_OK):
        raise InputError(f"--out {out}: cannot write into {existing}")


def _write(
    result: PipelineResult, out: Path, *, figure: bool, files: Sequence[str] | None = None
) -> dict[str, Path]:
    from fusion_slam.pipeline.outputs import write_outputs

    _check_out_dir(out)
    try:
        return write_outputs(result, out, figure=figure, files=files)
    except OSError as exc:
        raise InputError(f"cannot write the outputs into {out}: {exc.strerror or exc}") from None


def _write_before_printing(
    result: PipelineResult, out: Path, *, figure: bool, files: Sequence[str] | None = None
) -> tuple[dict[str, Path], InputError | None]:
    """:func:`_write`, for a command that prints its results afterwards: the files come first,
    so that a reader that stops early (``| head -1``, a broken stdout) cannot stop them being
    written; a failed write is returned, to be raised once the results are printed, so that a
    full disk does not hide them either."""
    try:
        return _write(result, out, figure=figure, files=files), None
    except InputError as exc:
        return {}, exc


# -- commands --------------------------------------------------------------------------------


def _cmd_demo(args: argparse.Namespace) -> int:
    _check_out_dir(Path(args.out))
    note = _Notes(not _progress_wanted(args))
    note(f"simulating {DEMO_WORLD} ...")
    start = time.perf_counter()
    source = _open_input(f"sim:{DEMO_WORLD}", args)
    simulated = time.perf_counter() - start
    note(f"{source.description} (simulated in {simulated:.1f} s); mapping ...")
    kwargs = _pipeline_kwargs(args)
    result = run_pipeline(source, method=args.method, **kwargs)
    out = Path(args.out)
    files, write_error = _write_before_printing(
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


def _cmd_run(args: argparse.Namespace) -> int:
    _check_out_dir(Path(args.out))
    note = _Notes(not _progress_wanted(args))
    note(f"reading {args.input} ..." if not args.input.startswith("sim:") else "simulating ...")
    result = run_pipeline(
        args.input, method=args.method, relations=args.relations, **_pipeline_kwargs(args)
    )
    out = Path(args.out)
    _, write_error = _write_before_printing(result, out, figure=not args.no_figure)
    _print_run(result)
    if write_error is not None:
        raise write_error
    print(f"outputs in {out}")
    return 0


def _cmd_compare(args: argparse.Namespace) -> int:
    _check_out_dir(Path(args.out))
    for method in args.methods:  # each method's outputs go to OUT/METHOD
        _check_out_dir(Path(args.out) / method)
    from fusion_slam.pipeline.compare import COMPARISON_NOTE, comparison_rows, write_comparison

    note = _Notes(not _progress_wanted(args))
    kwargs = _pipeline_kwargs(args)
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
    source = _open_input(args.input, args)
    note(source.description)
    out = Path(args.out)
    results = []
    for method in args.methods:
        result = run_pipeline(source, method=method, relations=relations, **kwargs)
        _write(result, out / method, figure=not args.no_figure)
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


def _cmd_eval(args: argparse.Namespace) -> int:
    import json

    from fusion_slam.pipeline import evaluate_trajectory
    from fusion_slam.pipeline.report import jsonable, metrics_dict
    from fusion_slam.pipeline.trajectory_file import read_trajectory_file, read_tum_file

    if not args.relations and not args.truth:
        raise InputError("eval needs --relations FILE and/or --truth FILE.tum")
    relations = load_relations(args.relations) if args.relations else None
    on_error = _carmen_on_error(args)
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


# -- entry point -----------------------------------------------------------------------------


def _one_line(message: object) -> str:
    text = " ".join(str(message).split())
    return text or "unknown error"


_NUMBER_LIST_OPTIONS = ("--route", "--laser-offset")
"""Options whose value is a list of numbers, which may start with a minus sign."""


def _attach_negative_values(argv: list[str]) -> list[str]:
    """``--route -2,-0.5;0,1`` → ``--route=-2,-0.5;0,1``: argparse takes a value that starts
    with ``-`` and is not a single number for an option of its own."""
    out: list[str] = []
    i = 0
    while i < len(argv):
        arg = argv[i]
        value = argv[i + 1] if i + 1 < len(argv) else ""
        if (
            arg in _NUMBER_LIST_OPTIONS
            and len(value) > 1
            and value[0] == "-"
            and value[1] in "0123456789."
        ):
            out.append(f"{arg}={value}")
            i += 2
            continue
        if arg == "--":
            out.extend(argv[i:])
            break
        out.append(arg)
        i += 1
    return out


def main(argv: Sequence[str] | None = None) -> int:
    """Runs ``fusion-slam`` with ``argv`` (default: ``sys.argv[1:]``); returns the exit code."""
    parser = build_parser()
    argv = _attach_negative_values(list(sys.argv[1:] if argv is None else argv))
    try:
        args = parser.parse_args(argv)
    except _UsageError as exc:
        print(f"{PROG}: error: {_one_line(exc)}", file=sys.stderr)
        return 2
    except SystemExit as exc:  # --help, --version
        return exc.code if isinstance(exc.code, int) else 0

    def show_warning(message: Warning | str, category: type[Warning], *_: object) -> None:
        # Even with --quiet: a warning says that data was dropped or an option ignored.
        print(f"{PROG}: warning: {_one_line(message)}", file=sys.stderr)

    with warnings.catch_warnings():
        warnings.showwarning = show_warning  # type: ignore[assignment]
        try:
            return int(args.handler(args))
        except InputError as exc:
            print(f"{PROG}: error: {_one_line(exc)}", file=sys.stderr)
            return 1
        except KeyboardInterrupt:
            print(f"{PROG}: interrupted", file=sys.stderr)
            return 130
        except BrokenPipeError:
            # The reader went away (e.g. `| head`): stop quietly, and keep Python's exit-time
            # flush of stdout from failing again. The commands write their files before they
            # print, so what is lost is only the rest of stdout (hence the exit code 1).
            devnull = os.open(os.devnull, os.O_WRONLY)
            os.dup2(devnull, sys.stdout.fileno())
            return 1
