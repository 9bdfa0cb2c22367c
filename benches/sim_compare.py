"""Benchmark: the three filters on the same simulated TurtleBot runs, against ground truth.

The paper's Table 1 compares the methods on one simulated run by map pictures and time. This
runs ``fusion-slam compare sim:WORLD`` for each world and seed. The simulated run (world,
route, sensor and odometry noise) is the same for every method of a seed. It reports:
- the trajectory error (ATE RMSE, m; the runs start at the true pose, so no alignment);
- the relative error over 1 m of travel (RPE, m);
- the map's F1 against the true geometry (occupied cells within 0.1 m of a true surface);
- the mean distance of the map's occupied cells to the nearest true surface;
- compute time per processed scan.

Each figure is given per seed and as the mean over the seeds. The raw odometry's ATE is
there for scale.

Usage (from the repository root; about 15 s per house seed and 30 s per office_loop seed):

    python benches/sim_compare.py --worlds turtlebot3_house,office_loop --seeds 0-2 \\
        --out bench_out/sim --markdown bench_out/sim.md

Not a test: nothing is asserted.
"""

from __future__ import annotations

import json
import statistics
from pathlib import Path
from typing import Any

# benches/ is on sys.path when this script runs
from radish_logs import bench_parser, publish, run_cli

from fusion_slam.cli.options import seed_list as parse_seeds

METHODS = ("rbpf", "gmapping", "fusion")


def compare_once(world: str, seed: int, particles: int, out: Path) -> dict[str, dict[str, Any]]:
    """One ``fusion-slam compare`` run (one filter thread, no figure); its runs by method."""
    run_cli(
        [
            "compare",
            f"sim:{world}",
            "--methods",
            ",".join(METHODS),
            "--particles",
            str(particles),
            "--seed",
            str(seed),
            "--threads",
            "1",
            "--out",
            str(out),
            "--quiet",
            "--no-figure",
        ]
    )
    runs = json.loads((out / "compare.json").read_text())["runs"]
    return {r["method"]: r for r in runs}


def figures(run: dict[str, Any]) -> dict[str, float]:
    """The figures the table shows, from one method's summary."""
    return {
        "ate": run["ate"]["translational_m"]["rmse"],
        "odometry_ate": run["odometry_ate"]["translational_m"]["rmse"],
        "rpe": run["rpe"]["translational_m"]["mean"],
        "f1": run["map_accuracy"]["f1"],
        "distance": run["map_accuracy"]["mean_distance_m"],
        "ms": run["ms_per_processed_scan"],
    }


def table(results: dict[str, dict[int, dict[str, dict[str, float]]]]) -> str:
    """Markdown: a row per (world, method) with per-seed ATE and the means."""
    lines = [
        "| world | method | ATE per seed [m] | ATE mean [m] | RPE over 1 m, mean [m] "
        "| map F1, mean | map distance, mean [m] | ms / processed scan, mean |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for world, by_seed in results.items():
        seeds = sorted(by_seed)
        for method in (*METHODS, "odometry"):
            key = "odometry_ate" if method == "odometry" else "ate"
            source = "fusion" if method == "odometry" else method
            rows = [by_seed[s][source] for s in seeds]
            ate = [r[key] for r in rows]
            cells = [" / ".join(f"{v:.3f}" for v in ate), f"{statistics.fmean(ate):.3f}"]
            if method == "odometry":
                cells += ["", "", "", ""]
            else:
                cells += [
                    f"{statistics.fmean(r['rpe'] for r in rows):.4f}",
                    f"{statistics.fmean(r['f1'] for r in rows):.3f}",
                    f"{statistics.fmean(r['distance'] for r in rows):.4f}",
                    f"{statistics.fmean(r['ms'] for r in rows):.1f}",
                ]
            name = "raw odometry" if method == "odometry" else method
            lines.append(f"| {world} | {name} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    """Runs the comparisons; prints (and optionally writes) the markdown table."""
    parser = bench_parser(__doc__ or "")
    parser.add_argument(
        "--worlds",
        default="turtlebot3_house,office_loop",
        help="comma-separated simulator worlds (default: turtlebot3_house,office_loop)",
    )
    parser.add_argument("--seeds", type=parse_seeds, default=parse_seeds("0-2"))
    parser.add_argument("--particles", type=int, default=30)
    parser.add_argument("--out", type=Path, default=Path("bench_out/sim"))
    parser.add_argument("--markdown", type=Path, help="also write the table to this file")
    args = parser.parse_args(argv)
    results: dict[str, dict[int, dict[str, dict[str, float]]]] = {}
    for world in args.worlds.split(","):
        results[world] = {}
        for seed in args.seeds:
            runs = compare_once(world, seed, args.particles, args.out / f"{world}-s{seed}")
            results[world][seed] = {m: figures(runs[m]) for m in METHODS}
    seeds = ", ".join(map(str, args.seeds))
    text = f"{args.particles} particles, seeds {seeds}, one filter thread\n\n" + table(results)
    publish(text, args.markdown)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
