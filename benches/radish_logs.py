"""Benchmark: the three filters on the full Intel and ACES logs, scored with the relations metric.

Each (log, method) pair runs in its own ``fusion-slam run`` subprocess, so the peak resident
memory (``ru_maxrss``) is that run's alone; the numbers are read back from its
``summary.json``. Wall time is the filter's compute time over all scans (reading the log is not
included), ms per processed scan is that time divided by the scans that passed the update
gate, as for the C++ GMapping reference row.

Usage (from the repository root; several minutes per log):

    python benches/radish_logs.py --out bench_out/radish --markdown bench_out/radish.md

Not a test: nothing is asserted.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

DEFAULT_DATA = Path(__file__).resolve().parents[2] / "shared" / "data" / "radish"
LOGS = ("intel", "aces")
METHODS = ("rbpf", "gmapping", "fusion")

REFERENCE = {
    # C++ GMapping, 30 particles, default parameters, single thread (data README / issue).
    "intel": {
        "trans": "0.0465 ± 0.0419",
        "rot": "1.91 ± 1.68",
        "processed": 911,
        "wall": 56.0,
        "ms": 62.0,
        "rss": 136.0,
    },
    "aces": {
        "trans": "0.0507 ± 0.0474",
        "rot": "1.09 ± 1.52",
        "processed": 441,
        "wall": 28.0,
        "ms": 28.0 / 441 * 1e3,
        "rss": 208.0,
    },
}


def bench_parser(doc: str) -> argparse.ArgumentParser:
    """A bench script's parser: its docstring's first paragraph as the description and its
    "Usage ..." paragraph (up to "Not a test") as the epilog."""
    return argparse.ArgumentParser(
        description=doc.split("\n\n")[0],
        epilog=doc[doc.index("Usage") : doc.index("Not a test")].strip(),
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )


def add_log_options(parser: argparse.ArgumentParser) -> None:
    """``--data DIR`` and ``--log NAME`` (one radish log, aces by default)."""
    parser.add_argument(
        "--data",
        type=Path,
        default=DEFAULT_DATA,
        help="radish data directory (default: ../shared/data/radish beside the clone)",
    )
    parser.add_argument("--log", default="aces", help="log name: LOG.clf.bz2 (default: aces)")


def log_files(parser: argparse.ArgumentParser, args: argparse.Namespace) -> tuple[Path, Path]:
    """The chosen log and its relations file; a parser error if either is missing."""
    log = args.data / f"{args.log}.clf.bz2"
    relations = args.data / f"{args.log}.relations"
    for path in (log, relations):
        if not path.is_file():
            parser.error(f"not found: {path}")
    return log, relations


def run_cli(args: Sequence[str]) -> None:
    """Runs ``python -m fusion_slam ARGS`` in a subprocess; exits with its stderr on failure."""
    command = [sys.executable, "-m", "fusion_slam", *args]
    done = subprocess.run(command, capture_output=True, text=True)
    if done.returncode != 0:
        raise SystemExit(f"{' '.join(command)} failed:\n{done.stderr}")


def publish(text: str, markdown: Path | None) -> None:
    """Prints a bench's table and, when asked, writes it to the ``markdown`` file."""
    print(text)
    if markdown:
        markdown.parent.mkdir(parents=True, exist_ok=True)
        markdown.write_text(text + "\n")


def run_one(
    log: Path,
    relations: Path,
    method: str,
    particles: int,
    threads: int,
    out: Path,
    seed: int,
    extra: Sequence[str] = (),
) -> dict[str, Any]:
    """Runs ``fusion-slam run`` in a subprocess (``extra``: further options); returns its
    summary.json."""
    command = [
        "run",
        str(log),
        "--method",
        method,
        "--particles",
        str(particles),
        "--threads",
        str(threads),
        "--seed",
        str(seed),
        "--relations",
        str(relations),
        "--out",
        str(out),
        "--quiet",
        *extra,
    ]
    started = time.perf_counter()
    run_cli(command)
    summary = json.loads((out / "summary.json").read_text())
    summary["process_time_s"] = time.perf_counter() - started
    return summary


def _pm(stats: dict[str, Any], digits: int) -> str:
    return f"{stats['mean']:.{digits}f} ± {stats['std']:.{digits}f}"


def table(rows: list[tuple[str, dict[str, Any]]]) -> str:
    """Markdown table of the runs with the C++ GMapping reference row under each log."""
    head = (
        "| log | method | particles | abs trans [m] | abs rot [deg] | relations | processed "
        "scans | wall [s] | ms / processed scan | peak RSS [MB] |\n"
        "|---|---|---|---|---|---|---|---|---|---|"
    )
    lines = [head]
    logs_seen: list[str] = []
    for log, s in rows:
        if log not in logs_seen:
            if logs_seen:
                lines.append(_reference_row(logs_seen[-1]))
            logs_seen.append(log)
        rel = s["relations"]
        lines.append(
            f"| {log} | {s['method']} | {s['particles']} | {_pm(rel['translational_m'], 4)} | "
            f"{_pm(rel['rotational_deg'], 2)} | {rel['used']} | {s['processed_scans']} | "
            f"{s['wall_time_s']:.1f} | {s['ms_per_processed_scan']:.1f} | "
            f"{s['peak_rss_mb']:.0f} |"
        )
    if logs_seen:
        lines.append(_reference_row(logs_seen[-1]))
    return "\n".join(lines)


def _reference_row(log: str) -> str:
    r = REFERENCE[log]
    return (
        f"| {log} | C++ GMapping (reference) | 30 | {r['trans']} | {r['rot']} | all | "
        f"{r['processed']} | {r['wall']:.0f} | {r['ms']:.0f} | {r['rss']:.0f} |"
    )


def main(argv: list[str] | None = None) -> int:
    """Runs the benchmark; prints (and optionally writes) the markdown table."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--data", type=Path, default=DEFAULT_DATA, help="radish data directory")
    parser.add_argument("--logs", default=",".join(LOGS), help="comma-separated log names")
    parser.add_argument("--methods", default=",".join(METHODS), help="comma-separated methods")
    parser.add_argument("--particles", type=int, default=30)
    parser.add_argument(
        "--threads", type=int, default=1, help="filter threads (default 1, like the reference)"
    )
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", type=Path, default=Path("bench_out/radish"))
    parser.add_argument("--markdown", type=Path, help="also write the table here")
    args = parser.parse_args(argv)

    rows: list[tuple[str, dict[str, Any]]] = []
    for log in args.logs.split(","):
        clf = args.data / f"{log}.clf.bz2"
        relations = args.data / f"{log}.relations"
        for method in args.methods.split(","):
            summary = run_one(
                clf,
                relations,
                method,
                args.particles,
                args.threads,
                args.out / log / method,
                args.seed,
            )
            rows.append((log, summary))
            rel = summary["relations"]
            print(
                f"{log} {method}: trans {_pm(rel['translational_m'], 4)} m, rot "
                f"{_pm(rel['rotational_deg'], 2)} deg, {summary['wall_time_s']:.1f} s, "
                f"{summary['ms_per_processed_scan']:.1f} ms/scan, "
                f"{summary['peak_rss_mb']:.0f} MB",
                flush=True,
            )
    text = table(rows)
    machine = (
        f"{platform.processor() or platform.machine()}, {os.cpu_count()} cores, "
        f"Python {platform.python_version()}"
    )
    print()
    print(text)
    print(f"\nmachine: {machine}; threads per run: {args.threads}")
    if args.markdown:
        args.markdown.parent.mkdir(parents=True, exist_ok=True)
        args.markdown.write_text(f"{text}\n\nmachine: {machine}; threads: {args.threads}\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
