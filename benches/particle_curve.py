"""Benchmark: how time and memory grow with the number of particles on a real log.

One ``fusion-slam run`` subprocess per particle count (its peak RSS is that run's alone), on
the whole log with the defaults (loop closure on) and one seed. The table gives per count the
ms per processed scan, that figure per particle, the peak RSS of the whole process, the
particles' maps in memory (shared tiles counted once) and the relations error; the figure
plots time and memory against the count on log-log axes with the line a linear cost would
follow from the smallest count.

Usage (from the repository root; about 6 minutes for intel on 2 cores):

    python benches/particle_curve.py --log intel --counts 10,30,100,300 --threads 2 \\
        --out bench_out/particles --markdown bench_out/particles.md \\
        --figure docs/images/particle_curve.png

Not a test: nothing is asserted.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

# benches/ is on sys.path when this script runs
from radish_logs import add_log_options, bench_parser, log_files, publish, run_one


def table(log: str, method: str, threads: int, rows: list[dict[str, Any]]) -> str:
    """Markdown table of the runs, smallest count first."""
    lines = [
        f"{log}, `{method}`, {threads} thread(s), seed {rows[0]['seed']}:",
        "",
        "| particles | processed scans | filter [s] | ms / processed scan | "
        "µs / scan / particle | peak RSS [MB] | maps [MB] | relations error [m] |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for s in rows:
        n = s["particles"]
        ms = s["ms_per_processed_scan"]
        lines.append(
            f"| {n} | {s['processed_scans']} | {s['wall_time_s']:.1f} | {ms:.1f} | "
            f"{1000.0 * ms / n:.0f} | {s['peak_rss_mb']:.0f} | {s['map_memory_mb']:.1f} | "
            f"{s['relations']['translational_m']['mean']:.4f} |"
        )
    return "\n".join(lines)


def figure(rows: list[dict[str, Any]], path: Path) -> None:
    """Time and memory against the particle count, with the linear line from the first."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    counts = [s["particles"] for s in rows]
    series = [
        ("ms per processed scan", [s["ms_per_processed_scan"] for s in rows]),
        ("particles' maps [MB]", [s["map_memory_mb"] for s in rows]),
        ("peak RSS [MB]", [s["peak_rss_mb"] for s in rows]),
    ]
    fig, axes = plt.subplots(1, len(series), figsize=(12, 3.6))
    for ax, (label, values) in zip(axes, series, strict=True):
        ax.loglog(counts, values, "o-", label="measured")
        linear = [values[0] * n / counts[0] for n in counts]
        ax.loglog(counts, linear, "--", color="grey", label=f"linear from {counts[0]}")
        ax.set_xlabel("particles")
        ax.set_title(label)
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=8)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main(argv: list[str] | None = None) -> int:
    """Runs the counts; prints (and optionally writes) the table and the figure."""
    parser = bench_parser(__doc__)
    add_log_options(parser)
    parser.set_defaults(log="intel")
    parser.add_argument("--counts", default="10,30,100,300", help="particle counts")
    parser.add_argument("--method", default="fusion")
    parser.add_argument("--threads", type=int, default=2)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", type=Path, default=Path("bench_out/particles"))
    parser.add_argument("--markdown", type=Path, help="also write the table here")
    parser.add_argument("--figure", type=Path, help="write the plot here (PNG)")
    args = parser.parse_args(argv)
    log, relations = log_files(parser, args)
    counts = sorted(int(c) for c in args.counts.split(","))
    if not counts or counts[0] < 1:
        parser.error("--counts must be positive integers, e.g. 10,30,100,300")
    rows = []
    for n in counts:
        out = args.out / f"{args.log}-{args.method}-{n}"
        summary = run_one(
            log, relations, args.method, n, args.threads, out, args.seed, ["--no-figure"]
        )
        summary["seed"] = args.seed
        rows.append(summary)
        print(f"{n} particles: {summary['ms_per_processed_scan']:.1f} ms per processed scan")
    publish(table(args.log, args.method, args.threads, rows), args.markdown)
    if args.figure:
        figure(rows, args.figure)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
