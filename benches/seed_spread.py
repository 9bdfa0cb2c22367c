"""Benchmark: how a filter's relations error on a real log spreads over many seeds.

On a log with long loops (aces) one run's error depends on which lineage survives until the
loops close, so a single seed is a draw, not a measurement. This is ``fusion-slam sweep`` on
one radish log: every (method, seed) runs on Dask, one filter thread each, and the report
gives per method the mean, median and worst of the runs' mean translational relation error,
the runs over 0.1 m, and each method against the first over the same seeds (mean paired
difference and its standard error). Every run's figures (the relations under 5 s and 60 s or
more apart, the particle spread, the time) are in OUT/runs.csv; the runs' own outputs in
OUT/runs/. Run again with the same arguments, it skips the runs already done.

Usage (from the repository root; about 30 s per aces run and 60 s per intel run on one core):

    python benches/seed_spread.py --log aces --seeds 0-23 --methods fusion,gmapping \\
        --out bench_out/spread/aces --markdown bench_out/spread.md
    python benches/seed_spread.py --log aces --seeds 0-23 --set observation_gain=1

Not a test: nothing is asserted.
"""

from __future__ import annotations

import shutil
from pathlib import Path

# benches/ is on sys.path when this script runs
from radish_logs import add_log_options, bench_parser, log_files

from fusion_slam.cli import main as fusion_slam


def main(argv: list[str] | None = None) -> int:
    """Runs the sweep; prints (and optionally copies) its markdown report."""
    parser = bench_parser(__doc__)
    add_log_options(parser)
    parser.add_argument("--methods", default="fusion", help="comma-separated (default: fusion)")
    parser.add_argument("--seeds", default="0-11", help="e.g. 0-23 or 0,4,9 (default: 0-11)")
    parser.add_argument("--particles", default="30", help="per filter (default: 30)")
    parser.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="NAME=VALUE",
        help="a SlamConfig field, passed to every run; repeatable",
    )
    parser.add_argument("--workers", default=None, help="runs at a time (default: one per core)")
    parser.add_argument(
        "--out", type=Path, help="the sweep's folder (default: bench_out/spread/LOG)"
    )
    parser.add_argument("--markdown", type=Path, help="also copy the report (sweep.md) here")
    args = parser.parse_args(argv)
    log, _ = log_files(parser, args)  # the sweep finds the relations beside the log
    out = args.out or Path("bench_out/spread") / args.log
    command = ["sweep", str(log), "--methods", args.methods, "--seeds", args.seeds]
    command += ["--particles", args.particles, "--out", str(out)]
    command += [a for s in args.set for a in ("--set", s)]
    if args.workers:
        command += ["--workers", args.workers]
    code = fusion_slam(command)
    if code == 0 and args.markdown:
        args.markdown.parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(out / "sweep.md", args.markdown)
    return code


if __name__ == "__main__":
    raise SystemExit(main())
