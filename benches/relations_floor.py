"""Benchmark: how much of a log's relations error no filter can remove.

Scores a trajectory file (TUM or a corrected CARMEN log; by default the log's own raw
odometry) on the relations under 5 s apart, which measure the motion over a few scans. It
splits their error into the component along the true motion and the one across it, and bins
the along-track error by the true relation's length.

If the reference relations were exact and the odometry had no speed-dependent error, the
along-track error would not depend on the true length. Noise in the *reference* lengths makes
it fall with the length instead ("regression to the mean": the relations that came out short
are short partly through their own error, so the estimate looks too long there and too short on
the long ones). An odometry error that grows with speed does the same, so the pattern alone
does not say which of the two it is; comparing trajectories (the odometry as logged, the
odometry interpolated at the scan stamps, a filter's output) shows what each of them adds.

Usage (from the repository root; a few seconds):

    python benches/relations_floor.py --log aces
    python benches/relations_floor.py --log aces \\
        --trajectory bench_out/spread/aces/fusion-s0/trajectory.tum

Not a test: nothing is asserted.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from radish_logs import add_log_options, bench_parser, log_files  # benches/ is on sys.path

from fusion_slam.eval import LOCAL_GAP_S, evaluate_relations, read_relations
from fusion_slam.io import read_carmen
from fusion_slam.io.tum import read_tum

LENGTH_BINS_M = (0.0, 0.05, 0.15, 0.25, 0.35, 0.5, 1.0, np.inf)


def _trajectory(path: Path | None, log: Path) -> tuple[np.ndarray, np.ndarray, str]:
    """(stamps (n,), poses (n, 3), label) of the trajectory to score."""
    if path is None:
        carmen = read_carmen(log, odometry="as_logged")
        return carmen.scan_stamps(), carmen.scan_odometry(), "raw odometry (as logged)"
    if path.suffix == ".tum":
        stamps, poses = read_tum(path)
        return stamps, poses, str(path)
    carmen = read_carmen(path, odometry="as_logged")
    return carmen.scan_stamps(), carmen.scan_odometry(), str(path)


def main(argv: list[str] | None = None) -> int:
    """Prints the local error, its along/across split and the along-track error by length."""
    parser = bench_parser(__doc__)
    add_log_options(parser)
    parser.add_argument(
        "--trajectory",
        type=Path,
        help="a trajectory.tum or corrected.clf to score (default: the log's raw odometry)",
    )
    args = parser.parse_args(argv)
    log, relations_file = log_files(parser, args)
    if args.trajectory is not None and not args.trajectory.is_file():
        parser.error(f"not found: {args.trajectory}")
    stamps, poses, label = _trajectory(args.trajectory, log)
    relations = read_relations(relations_file)
    result = evaluate_relations(relations, stamps, poses)
    local = result.time_gaps < LOCAL_GAP_S
    true_xy = relations.poses[local, :2]
    length = np.hypot(true_xy[:, 0], true_xy[:, 1])
    direction = true_xy / np.maximum(length, 1e-9)[:, None]
    error_xy = result.errors[local, :2]
    along = np.sum(error_xy * direction, axis=1)
    across = error_xy[:, 1] * direction[:, 0] - error_xy[:, 0] * direction[:, 1]
    print(f"{args.log}: {label}")
    print(
        f"relations under {LOCAL_GAP_S:g} s apart: {int(local.sum())} of {len(relations)}; "
        f"abs trans {np.hypot(along, across).mean():.4f} m, |along| {np.abs(along).mean():.4f} "
        f"m, |across| {np.abs(across).mean():.4f} m; true length median {np.median(length):.3f} m"
    )
    print()
    print("| true length [m] | relations | mean along-track error [m] | mean abs along [m] |")
    print("|---|---|---|---|")
    for lo, hi in zip(LENGTH_BINS_M[:-1], LENGTH_BINS_M[1:], strict=True):
        chosen = (length >= lo) & (length < hi)
        if not np.any(chosen):
            continue
        name = f"{lo:g}–{hi:g}" if np.isfinite(hi) else f"≥ {lo:g}"
        print(
            f"| {name} | {int(chosen.sum())} | {along[chosen].mean():+.4f} | "
            f"{np.abs(along[chosen]).mean():.4f} |"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
