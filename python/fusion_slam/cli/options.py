"""The options the ``fusion-slam`` commands share: argument types, option groups, what the
parsed options mean for the pipeline, and the parser that reports a mistake in one line."""

from __future__ import annotations

import argparse
import math
import re
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any, NoReturn

from fusion_slam.io.carmen import ODOMETRY_MODES
from fusion_slam.pipeline import METHODS, Source, open_source

PROG = "fusion-slam"


class UsageError(Exception):
    """Bad command-line syntax (raised instead of argparse's multi-line exit)."""


class Parser(argparse.ArgumentParser):
    def error(self, message: str) -> NoReturn:
        raise UsageError(f"{message} (see '{self.prog} --help')")


def seed_list(text: str) -> list[int]:
    """``"0-3,7"`` → ``[0, 1, 2, 3, 7]``, for ``--seeds``."""
    from fusion_slam.pipeline.sweep import iter_seeds

    try:
        seeds = list(iter_seeds(text))
    except ValueError as exc:
        raise argparse.ArgumentTypeError(f"bad seed list {text!r}: {exc}") from None
    if not seeds:
        raise argparse.ArgumentTypeError("no seed given")
    if min(seeds) < 0:
        raise argparse.ArgumentTypeError(f"seeds must be >= 0, got {text!r}")
    return seeds


def whole_number(minimum: int) -> Callable[[str], int]:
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


def pose_triple(text: str) -> tuple[float, float, float]:
    """An argparse type: X,Y,YAW (metres, metres, radians)."""
    parts = text.split(",")
    try:
        values = [float(v) for v in parts]
    except ValueError:
        values = []
    if len(values) != 3 or not all(math.isfinite(v) for v in values):
        raise argparse.ArgumentTypeError(
            f"expected three numbers X,Y,ANGLE (metres, metres, radians), got {text!r}"
        )
    return (values[0], values[1], values[2])


def _yes_no(value: str | None) -> bool | None:
    return None if value is None else value == "yes"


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


def parse_assignment(text: str) -> tuple[str, Any]:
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


RUNS_DIR = "runs"
"""Where a command's outputs go without ``--out``: ``runs/NAME-YYYYmmdd-HHMMSS/``."""


def _add_output_options(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--out",
        metavar="DIR",
        default=None,
        help=f"output directory, created if needed (default: a new {RUNS_DIR}/NAME-DATE-TIME/ "
        "folder, NAME the input's)",
    )
    shown = p.add_mutually_exclusive_group()
    shown.add_argument(
        "--progress",
        dest="progress",
        action="store_true",
        default=None,
        help="show a progress bar (default: a bar when stdout and stderr are terminals, "
        "else a plain progress line every 15 s)",
    )
    shown.add_argument(
        "-q",
        "--quiet",
        action="store_true",
        help="no progress bar or lines and no notes on stderr; warnings and results are still "
        "printed",
    )


def _add_filter_options(p: argparse.ArgumentParser, *, particles_default: int | None) -> None:
    default = "the config file's, else 30" if particles_default is None else particles_default
    p.add_argument(
        "--loop-closure",
        action=argparse.BooleanOptionalAction,
        default=None,
        help="the pose-graph loop closure (docs/LOOP_CLOSURE.md); --no-loop-closure runs the "
        "paper's filter exactly (default: the config file's loop_closure, else the "
        "SlamConfig default); --set loop_closure=... wins over it",
    )
    p.add_argument(
        "--particles",
        metavar="N",
        type=whole_number(1),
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
        type=whole_number(0),
        default=None,
        help="random seed (default: the config file's, else 0)",
    )
    p.add_argument(
        "--threads",
        metavar="N",
        type=whole_number(0),
        default=None,
        help="worker threads, 0 = one per core (default); results do not depend on it",
    )


def add_truth_options(p: argparse.ArgumentParser) -> None:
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
        type=parse_assignment,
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
        type=whole_number(0),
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
            type=pose_triple,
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


def add_carmen_options(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--skip-bad-lines",
        action="store_true",
        help="skip a CARMEN log's malformed lines, with a warning counting them, instead of "
        "stopping at the first (a cut-off last line with no newline is always skipped)",
    )


def add_run_options(
    p: argparse.ArgumentParser, *, particles_default: int | None, takes_input: bool
) -> None:
    """The options of the commands that run filters (demo; run and compare take an INPUT)."""
    _add_filter_options(p, particles_default=particles_default)
    if takes_input:
        add_truth_options(p)
        add_carmen_options(p)
    _add_output_options(p)
    _add_advanced_options(p, bag_options=takes_input)


def add_method_option(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--method",
        choices=METHODS,
        default=None,
        help="filter (default: the config file's, else fusion); 'improved' is fusion with "
        "the fused weight and resampling off (Grisetti et al. 2007)",
    )


def input_help() -> str:
    from fusion_slam.sim import Simulator

    return (
        "a CARMEN log (.clf, .clf.gz, .clf.bz2), a ROS bag (.bag file or ROS 2 directory; "
        "needs the 'bags' extra) or sim:WORLD (the simulator, with ground truth; WORLD is "
        f"one of {', '.join(Simulator.worlds())} or a world JSON file)"
    )


def out_dir(args: argparse.Namespace, name: str) -> Path:
    """``--out``, or a new ``runs/NAME-YYYYmmdd-HHMMSS`` (``-2``, ``-3``... when taken), which
    ``args.out`` then holds. ``name`` is the input's (``sim:WORLD`` gives ``WORLD``)."""
    if args.out is not None:
        return Path(args.out)
    stem = name.removeprefix("sim:")
    stem = Path(stem).name
    for suffix in (".bz2", ".gz", ".clf", ".log", ".bag", ".json", ".yaml"):
        stem = stem.removesuffix(suffix)
    stem = re.sub(r"[^A-Za-z0-9._-]+", "_", stem).strip("_") or "run"
    base = Path(RUNS_DIR) / f"{stem}-{time.strftime('%Y%m%d-%H%M%S')}"
    out, n = base, 1
    while out.exists():
        n += 1
        out = base.with_name(f"{base.name}-{n}")
    args.out = str(out)
    return out


def progress_wanted(args: argparse.Namespace) -> bool:
    """Whether a bar is shown: ``--progress``, or stdout and stderr both terminals."""
    if getattr(args, "quiet", False):
        return False
    if getattr(args, "progress", None):
        return True
    return sys.stdout.isatty() and sys.stderr.isatty()


def progress_mode(args: argparse.Namespace) -> str:
    """``"bar"`` (see :func:`progress_wanted`), ``"none"`` with ``--quiet``, else ``"lines"``:
    a plain line every few seconds, so that a piped or logged run is not silent."""
    if getattr(args, "quiet", False):
        return "none"
    return "bar" if progress_wanted(args) else "lines"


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
        "carmen_on_error": carmen_on_error(args),
    }


def pipeline_kwargs(args: argparse.Namespace) -> dict[str, Any]:
    return {
        "particles": args.particles,
        "config_file": getattr(args, "config", None),
        "seed": args.seed,
        "threads": args.threads,
        "overrides": _overrides(args),
        "align": getattr(args, "align", False),
        "sim_seed": args.sim_seed,
        "scan_latency": getattr(args, "scan_latency", "auto"),
        "progress": progress_mode(args),
        **_input_kwargs(args),
    }


def _overrides(args: argparse.Namespace) -> dict[str, Any] | None:
    """``--set`` assignments, over ``--loop-closure`` / ``--no-loop-closure``."""
    out: dict[str, Any] = {}
    if getattr(args, "loop_closure", None) is not None:
        out["loop_closure"] = args.loop_closure
    out.update(dict(args.set))
    return out or None


def open_input(spec: str, args: argparse.Namespace) -> Source:
    sim_seed = (args.seed or 0) if args.sim_seed is None else args.sim_seed
    return open_source(spec, sim_seed=sim_seed, **_input_kwargs(args))


def carmen_on_error(args: argparse.Namespace) -> str:
    """``read_carmen``'s ``on_error`` for ``--skip-bad-lines``."""
    return "skip" if getattr(args, "skip_bad_lines", False) else "raise"


_NUMBER_LIST_OPTIONS = ("--route", "--laser-offset", "--initial-pose")
"""Options whose value is a list of numbers, which may start with a minus sign."""


def attach_negative_values(argv: list[str]) -> list[str]:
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
