"""Benchmark: Monte Carlo localization against the simulator's ground truth, over seeds.

For each simulator seed, on WORLD's explore route in its true grid at 0.05 m:

- *global*: from an unknown start, the first time the estimate is within 0.1 m and 5 degrees;
- *kidnap*: tracked for 30 s, then carried 50 s along the route (the scans come from there,
  the odometry goes on as if nothing happened); the time until found again;
- *tracking*: from the true start, the position RMSE after the first 5 s.

Usage (from the repository root; about 20 s per seed):

    python benches/localization.py --world turtlebot3_house --seeds 12
    python benches/localization.py --world office_loop --seeds 12 --set gain=20

Not a test: tests/test_localization.py checks the three targets on one seed.
"""

from __future__ import annotations

import argparse
import math
import time

import numpy as np

from fusion_slam import Localizer, LocalizerConfig, Simulator
from fusion_slam.geometry import compose, relative, wrap_angle

FOUND = (0.1, math.radians(5.0))


def _found(pose, truth) -> bool:
    d = math.hypot(pose[0] - truth[0], pose[1] - truth[1])
    return d < FOUND[0] and abs(wrap_angle(pose[2] - truth[2])) < FOUND[1]


def one_seed(
    world: str, seed: int, settings: dict
) -> tuple[float | None, float | None, float, float]:
    """(global found after s, kidnap found after s, tracking RMSE m, ms per scan)."""
    sim = Simulator(world, seed=seed)
    grid = sim.true_grid(0.05)
    frames = list(sim.run(duration=130))
    config = LocalizerConfig(seed=seed, **settings)
    loc = Localizer(grid, sim.laser, config)
    first = [f for f in frames if f.stamp <= 60.0]
    start = time.perf_counter()
    found_global = None
    for f in first:
        pose = loc.step(f.ranges, tuple(f.odom), f.stamp)
        if found_global is None and _found(pose, f.truth):
            found_global = f.stamp
    ms = 1e3 * (time.perf_counter() - start) / len(first)
    loc = Localizer(grid, sim.laser, config, initial_pose=tuple(frames[0].truth))
    errors = [
        math.hypot(*(np.array(loc.step(f.ranges, tuple(f.odom), f.stamp))[:2] - f.truth[:2]))
        for f in frames
    ]
    rmse = math.sqrt(np.mean(np.square(errors[25:])))
    loc = Localizer(grid, sim.laser, config, initial_pose=tuple(frames[0].truth))
    before = [f for f in frames if f.stamp <= 30.0]
    after = [f for f in frames if f.stamp >= 80.0]
    for f in before:
        loc.step(f.ranges, tuple(f.odom), f.stamp)
    last, b0 = np.array(before[-1].odom), np.array(after[0].odom)
    found_kidnap = None
    for f in after:
        odom = compose(last, relative(b0, np.array(f.odom)))
        stamp = before[-1].stamp + 0.2 + f.stamp - after[0].stamp
        if _found(loc.step(f.ranges, tuple(odom), stamp), f.truth):
            found_kidnap = f.stamp - after[0].stamp
            break
    return found_global, found_kidnap, rmse, ms


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    p.add_argument("--world", default="turtlebot3_house")
    p.add_argument("--seeds", type=int, default=12, help="simulator seeds 0..N-1 (default 12)")
    p.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="NAME=VALUE",
        help="a LocalizerConfig field (repeatable)",
    )
    args = p.parse_args()
    settings = {
        k: float(v) if "." in v or "e" in v else int(v)
        for k, v in (s.split("=", 1) for s in args.set)
    }
    runs = [one_seed(args.world, seed, settings) for seed in range(args.seeds)]

    def times(name: str, xs: list[float | None]) -> str:
        seen = [x for x in xs if x is not None]
        within = sum(1 for x in seen if x <= 30.0)
        worst = f"{max(seen):.1f}" if seen else "-"
        mean = f"{np.mean(seen):.1f}" if seen else "-"
        return (
            f"{name}: {within}/{len(xs)} within 30 s; mean {mean} s, worst {worst} s, "
            f"never {len(xs) - len(seen)}; per seed "
            + " / ".join("-" if x is None else f"{x:.1f}" for x in xs)
        )

    print(f"{args.world}, simulator seeds 0-{args.seeds - 1}, settings {settings or 'defaults'}")
    print(times("global", [r[0] for r in runs]))
    print(times("kidnap", [r[1] for r in runs]))
    rmse = [r[2] for r in runs]
    print(
        f"tracking RMSE: mean {np.mean(rmse):.4f} m, worst {max(rmse):.4f} m, over 0.05 m "
        f"{sum(x > 0.05 for x in rmse)}; per seed " + " / ".join(f"{x:.4f}" for x in rmse)
    )
    print(f"global run: {np.mean([r[3] for r in runs]):.2f} ms per scan")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
