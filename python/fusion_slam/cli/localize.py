"""``fusion-slam localize``: Monte Carlo localization of an input's scans in a saved map."""

from __future__ import annotations

import argparse
import json
from typing import Any

from fusion_slam.cli.options import (
    _add_advanced_options,
    _add_output_options,
    _input_kwargs,
    add_carmen_options,
    input_help,
    out_dir,
    pose_triple,
)
from fusion_slam.cli.output import check_out_dir
from fusion_slam.pipeline import InputError
from fusion_slam.pipeline.report import format_table


def add_parser(commands: Any) -> None:
    """Adds the command to the ``fusion-slam`` subcommands."""
    p = commands.add_parser(
        "localize",
        help="localize an input's scans in a saved map (Monte Carlo localization)",
        description="Localizes INPUT's scans in MAP (a map_server map.yaml, e.g. from "
        "'fusion-slam run', or a state file from 'run --save') with Monte Carlo localization "
        "(KLD-sampling, recovery by random particles; docs/LOCALIZATION.md). Without "
        "--initial-pose the robot is searched for over the whole free space. Writes "
        "trajectory.tum and summary.json into --out; with ground truth (sim: inputs) it "
        "prints when the robot was found (within 0.1 m and 5 degrees) and the error after.",
    )
    p.add_argument("map", metavar="MAP", help="map.yaml (map_server) or a .fslam state file")
    p.add_argument("input", metavar="INPUT", help=input_help())
    p.add_argument(
        "--initial-pose",
        metavar="X,Y,THETA",
        type=pose_triple,
        help="start around this map-frame pose (metres, radians); default: global localization",
    )
    p.add_argument("--seed", metavar="N", type=int, default=0, help="random seed (default 0)")
    p.add_argument(
        "--threads", metavar="N", type=int, default=0, help="worker threads, 0 = one per core"
    )
    add_carmen_options(p)
    _add_output_options(p)
    _add_advanced_options(p, bag_options=True)
    p.set_defaults(handler=command)


def command(args: argparse.Namespace) -> int:
    """Runs ``fusion-slam localize`` with the parsed ``args``; returns the exit code."""
    from fusion_slam.io.tum import write_tum
    from fusion_slam.localization import LocalizerConfig
    from fusion_slam.pipeline.localize import run_localization
    from fusion_slam.pipeline.sources import open_source

    out = out_dir(args, f"{args.input}-localize")
    check_out_dir(out)
    if args.scan_latency != "auto":
        raise InputError("--scan-latency is not used by localize: the localizer takes no latency")
    from dataclasses import fields

    known = [f.name for f in fields(LocalizerConfig)]
    settings = {"seed": args.seed, "threads": args.threads, **dict(args.set)}
    unknown = sorted(set(settings) - set(known))
    if unknown:
        raise InputError(
            f"--set: unknown LocalizerConfig field(s) {', '.join(unknown)}; known: "
            f"{', '.join(known)}"
        )
    try:
        config = LocalizerConfig(**settings)
    except TypeError as exc:
        raise InputError(f"--set: {exc}") from None
    sim_seed = args.seed if args.sim_seed is None else args.sim_seed
    source = open_source(args.input, sim_seed=sim_seed, **_input_kwargs(args))
    initial = None if args.initial_pose is None else tuple(args.initial_pose)
    result = run_localization(source, args.map, config=config, initial_pose=initial)
    out.mkdir(parents=True, exist_ok=True)
    write_tum(out / "trajectory.tum", source.stamps, result.poses)
    (out / "summary.json").write_text(json.dumps(result.summary(), indent=2) + "\n")
    found = result.found_after_s
    rmse = result.rmse_after_found_m
    rows = [
        ("input", source.name),
        ("map", str(args.map)),
        ("scans", f"{result.poses.shape[0]} ({result.updates} updates)"),
        ("particles at the end", str(result.particles)),
        ("wall time", f"{result.wall_time_s:.2f} s"),
        (
            "found the robot",
            "no ground truth"
            if result.errors_m is None
            else ("never" if found is None else f"after {found:.1f} s"),
        ),
        ("position RMSE after", "-" if rmse is None else f"{rmse:.4f} m"),
    ]
    print(format_table(("localize", ""), rows))
    print(f"outputs in {out}")
    return 0
