"""Benchmark: the state file on a real log. Maps the first N scans of a radish log, saves
the filter at scan K, loads it, and goes on; reports the file's size against the maps' memory,
the save and load times, and whether the resumed run's trajectory is the uninterrupted run's
bit for bit (it must be).

Usage (from the repository root):

    python benches/state_file.py --log intel --scans 3000 --split 1500

Not a test: tests/test_state_file.py checks the same property on a small run.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import numpy as np

from fusion_slam import FusionSlam, SlamConfig
from fusion_slam.io import read_carmen
from fusion_slam.io.carmen import monotone_stamps

RADISH = Path(__file__).resolve().parents[1].parent / "shared" / "data" / "radish"


def _feed(slam: FusionSlam, scans, stamps, start: int, stop: int) -> None:
    for i in range(start, stop):
        slam.step(scans[i].ranges, scans[i].odom, float(stamps[i]), laser=scans[i].laser)


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    p.add_argument("--log", default="intel", help="radish log name (intel or aces)")
    p.add_argument("--scans", type=int, default=3000)
    p.add_argument("--split", type=int, default=1500)
    p.add_argument("--particles", type=int, default=30)
    p.add_argument("--threads", type=int, default=2)
    args = p.parse_args()
    log = read_carmen(RADISH / f"{args.log}.clf.bz2")
    scans = log.scans[: args.scans]
    stamps = monotone_stamps([s.stamp for s in scans])
    config = SlamConfig(particles=args.particles, threads=args.threads, scan_latency=0.0)
    laser = scans[0].laser

    whole = FusionSlam(config, laser)
    _feed(whole, scans, stamps, 0, len(scans))

    first = FusionSlam(config, laser)
    _feed(first, scans, stamps, 0, args.split)
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "state.fslam"
        t0 = time.perf_counter()
        first.save(path)
        save_s = time.perf_counter() - t0
        size = path.stat().st_size
        t0 = time.perf_counter()
        resumed = FusionSlam.load(path, threads=1)
        load_s = time.perf_counter() - t0
    _feed(resumed, scans, stamps, args.split, len(scans))
    same = np.array_equal(whole.trajectory(), resumed.trajectory()) and np.array_equal(
        whole.map().data, resumed.map().data
    )
    print(
        f"{args.log}: {len(scans)} scans, saved at scan {args.split} "
        f"({first.processed_scans} processed, {args.particles} particles)"
    )
    print(
        f"state file {size / 1e6:.1f} MB; the particles' maps "
        f"{first.map_memory_bytes() / 1e6:.1f} MB in memory (shared tiles once)"
    )
    print(f"save {save_s:.3f} s, load {load_s:.3f} s")
    print(
        f"resumed on 1 thread (saved on {args.threads}): trajectory and map "
        f"{'bit-identical' if same else 'DIFFERENT'} to the uninterrupted run's"
    )
    return 0 if same else 1


if __name__ == "__main__":
    raise SystemExit(main())
