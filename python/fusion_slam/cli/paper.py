"""``fusion-slam paper``: the source paper's experiment on the sweep, written as a document."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from fusion_slam.cli.options import seed_list, whole_number
from fusion_slam.cli.output import check_out_dir
from fusion_slam.pipeline import InputError

DEFAULT_DATA = Path("..") / "shared" / "data" / "radish"
"""Where the intel and aces logs are looked for by default (the clone's neighbour)."""

QUICK_SECONDS = 60.0


def add_parser(commands: Any) -> None:
    """Adds the command to the ``fusion-slam`` subcommands."""
    p = commands.add_parser(
        "paper",
        help="redo the source paper's experiment (Table 1, Figures 5-7, the F1-F3 ablation)",
        description="Runs rbpf, gmapping, fusion and fusion with each of F1, F2 and F3 off (all "
        "with loop closure off, the paper's filters; --with-loop-closure adds fusion with it) "
        "on the "
        "simulated turtlebot3_house and office_loop and on the intel and aces logs, on the "
        "sweep (Dask), and writes a markdown document with Table 1 redone, the accuracy, the "
        "ablation, the maps side by side with the true walls, and N_e and SV over time. "
        "Runs already in --out are reused.",
    )
    p.add_argument(
        "--sim-seeds",
        type=seed_list,
        default=seed_list("0-9"),
        metavar="LIST",
        help="simulator seeds (default: 0-9)",
    )
    p.add_argument(
        "--log-seeds",
        type=seed_list,
        default=seed_list("0"),
        metavar="LIST",
        help="seeds on the intel and aces logs (default: 0; a full log run takes about a "
        "minute per filter, so 0-23 takes about 2.5 hours on 2 cores)",
    )
    p.add_argument(
        "--data",
        type=Path,
        default=DEFAULT_DATA,
        metavar="DIR",
        help="folder with intel.clf.bz2, aces.clf.bz2 and their .relations (default: "
        "../shared/data/radish); the logs are left out when it does not hold them",
    )
    p.add_argument("--no-logs", action="store_true", help="the simulator only")
    p.add_argument(
        "--with-loop-closure",
        action="store_true",
        help="one more row: fusion with loop closure (this project's default, beyond the "
        "paper; about a third more time)",
    )
    p.add_argument(
        "--quick",
        action="store_true",
        help=f"a check in about two minutes: simulator seeds 0-1, {QUICK_SECONDS:g} s of "
        "each route, no logs",
    )
    p.add_argument(
        "--particles",
        type=whole_number(1),
        default=30,
        metavar="N",
        help="particles per filter (default: 30, as the paper's filters are benchmarked)",
    )
    p.add_argument("--scheduler", metavar="ADDRESS", help="an existing Dask scheduler")
    p.add_argument("--workers", type=whole_number(1), metavar="N", help="local workers")
    p.add_argument(
        "--out",
        default="paper",
        metavar="DIR",
        help="the sweep's folder: the runs, kept so that running again only redraws "
        "(default: paper)",
    )
    p.add_argument(
        "--doc",
        metavar="FILE.md",
        help="the document to write, its figures in images/ beside it (default: OUT/PAPER.md)",
    )
    p.add_argument("-q", "--quiet", action="store_true", help="no line per finished run")
    p.set_defaults(handler=command)


def _seeds(seeds: list[int]) -> str:
    """``[0, 1, 2]`` → ``0-2``; other lists comma-separated."""
    if len(seeds) > 1 and seeds == list(range(seeds[0], seeds[-1] + 1)):
        return f"{seeds[0]}-{seeds[-1]}"
    return ",".join(map(str, seeds))


def command(args: argparse.Namespace) -> int:
    """Runs ``fusion-slam paper``; returns the exit code."""
    from fusion_slam.pipeline.paper import paper_plan, write_paper

    out = Path(args.out)
    check_out_dir(out)
    doc = Path(args.doc) if args.doc else out / "PAPER.md"
    check_out_dir(doc.parent)
    if args.quick:
        sim_seeds, log_seeds, duration = [0, 1], [], QUICK_SECONDS
    else:
        sim_seeds, log_seeds, duration = args.sim_seeds, args.log_seeds, None
    data = None if args.no_logs else args.data
    plan = paper_plan(
        sim_seeds=sim_seeds,
        log_seeds=log_seeds,
        data=data,
        particles=args.particles,
        duration=duration,
        loop_closure_row=args.with_loop_closure,
    )
    if data is not None and log_seeds and not plan.log_inputs:
        print(
            f"fusion-slam: note: no intel/aces log in {data}; the simulator only", file=sys.stderr
        )

    def progress(row: dict[str, Any], done: int, total: int) -> None:
        if not args.quiet:
            status = row.get("error") if row["status"] != "ok" else "ok"
            print(
                f"[{done}/{total}] {row['input']} {row['variant']} seed {row['seed']}: {status}",
                file=sys.stderr,
                flush=True,
            )

    if args.quick:
        words = ["fusion-slam paper --quick"]
    else:
        words = [f"fusion-slam paper --sim-seeds {_seeds(sim_seeds)}"]
        words.append(f"--log-seeds {_seeds(log_seeds)}" if plan.log_inputs else "--no-logs")
    if args.with_loop_closure:
        words.append("--with-loop-closure")
    if args.particles != 30:
        words.append(f"--particles {args.particles}")
    try:
        written = write_paper(
            plan,
            out,
            doc,
            scheduler=args.scheduler,
            workers=args.workers,
            command=" ".join(words),
            on_row=progress,
        )
    except ImportError as exc:
        raise InputError(str(exc)) from None
    print(f"wrote {written} (runs in {out})")
    return 0
