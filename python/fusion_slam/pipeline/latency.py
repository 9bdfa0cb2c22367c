"""Estimating a laser's scan latency from the log itself.

A scan stamped ``t`` may have been taken earlier: a SICK LMS on a 38.4 kbaud serial line
needs about 0.1 s to send 180 readings, and a driver that stamps the scan when the message is
complete stamps it that late. The odometry read at the stamp is then ahead of the scan, by up
to a few degrees while the robot turns. :attr:`SlamConfig.scan_latency
<fusion_slam.SlamConfig.scan_latency>` makes the filter use the odometry at ``t − latency``.

:func:`estimate_scan_latency` finds the latency without ground truth. It runs a cheap
scan-matching pass (``gmapping`` with one particle, no loop closure), takes the heading change
between consecutive processed scans as the scans measure it, and compares it with the
odometry's heading change between ``t₁ − L`` and ``t₂ − L`` for candidate lags ``L``. The lag
with the smallest disagreement is the estimate. The scan matcher starts from the odometry, so
a pass run with a wrong latency pulls the estimate towards that latency; a second pass, run
with the first estimate, removes most of that pull.

A wrong latency makes a map worse than none (issue 17: 0.13 s estimated on a log whose
laser was not late doubled its error), so an estimate is used only when the log shows it
clearly; otherwise it is 0 s. Three checks, each on the per-pair disagreements:

- the best lag lowers the RMS disagreement at 0 s by a clear fraction;
- the lowering is significant: the mean of the per-pair differences (0 s minus the best
  lag) is several of its standard errors, so a curve that dips by chance is not taken;
- the first and the second half of the log, each on its own, find best lags close to each
  other, so a latency one part of the log shows and the other does not is not taken.

The thresholds are the constants below.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from fusion_slam.config import SlamConfig
from fusion_slam.geometry import interpolate_poses, wrap_angle
from fusion_slam.io.carmen import monotone_stamps
from fusion_slam.io.records import LaserScanRecord
from fusion_slam.laser import LaserSpec
from fusion_slam.slam import FusionSlam

__all__ = ["LatencyEstimate", "estimate_scan_latency"]

_OUTLIER_RAD = 0.05
"""Heading disagreements are capped at this (rad) in the cost, so a failed match between two
scans counts as one bounded outlier."""
_MIN_PAIRS = 20
"""Fewer consecutive processed pairs than this give no estimate (0 s)."""
_MIN_GAIN = 0.05
"""The best lag must lower the disagreement at 0 s by this fraction, or the estimate is 0 s."""
_MIN_Z = 3.0
"""The lowering must be at least this many standard errors of the per-pair differences."""
_HALVES_AGREE_S = 0.04
"""The two halves of the log must find best lags within this of each other, seconds."""


@dataclass(frozen=True)
class LatencyEstimate:
    """What :func:`estimate_scan_latency` found.

    Attributes:
        seconds: the estimated latency, seconds (>= 0); 0 when the log shows none clearly.
        lags: the candidate lags of the last pass, seconds.
        disagreement: for each lag, the RMS heading disagreement between the scan-matched and
            the odometry heading changes, radians (each capped at 0.05 rad).
        pairs: consecutive processed scan pairs compared.
        reason: why the estimate is 0 s when it had to be (``""`` otherwise).
    """

    seconds: float
    lags: np.ndarray
    disagreement: np.ndarray
    pairs: int
    reason: str = ""

    def describe(self) -> str:
        """The evidence in words: the heading disagreement at 0 s and at the estimate."""
        if self.reason:
            return self.reason
        at0 = float(self.disagreement[0]) if self.disagreement.size else float("nan")
        best = float(np.min(self.disagreement)) if self.disagreement.size else float("nan")
        return (
            f"heading disagreement {math.degrees(at0):.2f}° at 0 s, {math.degrees(best):.2f}° "
            f"at the estimate; {self.pairs} scan pairs"
        )

    def __str__(self) -> str:
        return f"scan latency {self.seconds:.3f} s ({self.describe()})"


def estimate_scan_latency(
    scans: Sequence[LaserScanRecord],
    laser: LaserSpec,
    *,
    config: SlamConfig | None = None,
    max_latency: float = 0.5,
    resolution: float = 0.005,
    passes: int = 1,
) -> LatencyEstimate:
    """Estimate how long before its stamp each scan was taken (see the module docstring).

    Args:
        scans: the scans in recorded order (stamps are made non-decreasing, as the filter
            gets them).
        laser: the first scan's laser geometry (each scan is taken with its own).
        config: the filter settings for the scan-matching pass (map resolution, ranges,
            matcher, update gate); the method, particles and latency are set here.
        max_latency: the largest lag tried, seconds (> 0).
        resolution: the lag grid's step, seconds (> 0); the minimum is refined by a parabola.
        passes: scan-matching passes (>= 1), each run with the previous estimate.

    Returns:
        The estimate; 0 s when there are too few processed scans, or the best lag does not
        clearly beat 0 s.
    """
    if not (math.isfinite(max_latency) and max_latency > 0.0):
        raise ValueError(f"max_latency must be a positive number of seconds, got {max_latency}")
    if not (math.isfinite(resolution) and 0.0 < resolution <= max_latency):
        raise ValueError(f"resolution must be in (0, max_latency], got {resolution}")
    if passes < 1:
        raise ValueError(f"passes must be >= 1, got {passes}")
    # The pass needs only consecutive matched headings: loop closure would take 6-7 times
    # the pass's own time there (intel 7.4 s against 1.0 s) and moves the estimate by less
    # than 0.1 ms (aces: 0.08700 against 0.08698 s).
    base = (config or SlamConfig()).replace(
        method="gmapping", particles=1, threads=1, seed=0, scan_latency=0.0, loop_closure=False
    )
    stamps = monotone_stamps([s.stamp for s in scans])
    odom = np.array([s.odom for s in scans], dtype=np.float64).reshape(-1, 3)
    lags = np.arange(0.0, max_latency + 0.5 * resolution, resolution)
    estimate = LatencyEstimate(0.0, lags, np.zeros(0), 0, "no scans")
    latency = 0.0
    for _ in range(passes):
        matched, processed = _scan_matched_headings(scans, stamps, laser, base, latency)
        if processed.size - 1 < _MIN_PAIRS:
            return LatencyEstimate(
                0.0, lags, np.zeros(0), max(processed.size - 1, 0), "too few processed scans"
            )
        pair_cost = _pair_disagreement(stamps, odom, stamps[processed], matched, lags)
        cost = np.sqrt(pair_cost.mean(axis=1))
        best = int(np.argmin(cost))
        doubt = _doubt(lags, pair_cost, cost, best)
        if doubt:
            return LatencyEstimate(0.0, lags, cost, processed.size - 1, doubt)
        latency = _refine(lags, cost, best)
        estimate = LatencyEstimate(latency, lags, cost, processed.size - 1)
    return estimate


def _scan_matched_headings(
    scans: Sequence[LaserScanRecord],
    stamps: np.ndarray,
    laser: LaserSpec,
    config: SlamConfig,
    latency: float,
) -> tuple[np.ndarray, np.ndarray]:
    """Headings (rad) of the processed scans of a one-particle pass, and their indices."""
    slam = FusionSlam(config.replace(scan_latency=latency), laser)
    processed: list[int] = []
    count = 0
    for i, (scan, stamp) in enumerate(zip(scans, stamps, strict=True)):
        slam.step(scan.ranges, scan.odom, float(stamp), laser=scan.laser)
        if slam.processed_scans > count:
            processed.append(i)
            count = slam.processed_scans
    index = np.asarray(processed, dtype=np.int64)
    headings = slam.trajectory(between="forward")[index, 3]
    return headings, index


def _pair_disagreement(
    stamps: np.ndarray,
    odom: np.ndarray,
    at: np.ndarray,
    matched: np.ndarray,
    lags: np.ndarray,
) -> np.ndarray:
    """Squared, capped difference between matched and odometry heading changes (rad²), one
    row per lag and one column per consecutive pair."""
    d_matched = wrap_angle(np.diff(matched))
    out = np.empty((lags.size, d_matched.size))
    for j, lag in enumerate(lags):
        theta = interpolate_poses(stamps, odom, at - lag)[:, 2]
        r = wrap_angle(d_matched - wrap_angle(np.diff(theta)))
        out[j] = np.minimum(r * r, _OUTLIER_RAD**2)
    return out


def _doubt(lags: np.ndarray, pair_cost: np.ndarray, cost: np.ndarray, best: int) -> str:
    """Why the best lag is not clear enough to use (see the module docstring), or ``""``."""
    if cost[best] > (1.0 - _MIN_GAIN) * cost[0]:
        return "no clear latency"
    gain = pair_cost[0] - pair_cost[best]
    spread = float(np.std(gain, ddof=1))
    z = float(np.mean(gain)) / spread * math.sqrt(gain.size) if spread > 0.0 else math.inf
    if z < _MIN_Z:
        return (
            f"no significant latency ({lags[best]:.3f} s lowers the disagreement by "
            f"{z:.1f} standard errors)"
        )
    half = gain.size // 2
    first, second = (
        float(lags[int(np.argmin(pair_cost[:, part].mean(axis=1)))])
        for part in (slice(0, half), slice(half, None))
    )
    if abs(first - second) > _HALVES_AGREE_S:
        return f"the log's halves disagree ({first:.3f} s and {second:.3f} s)"
    return ""


def _refine(lags: np.ndarray, cost: np.ndarray, best: int) -> float:
    """The minimum of the parabola through the best grid lag and its neighbours."""
    if best == 0 or best == lags.size - 1:
        return float(lags[best])
    c0, c1, c2 = cost[best - 1], cost[best], cost[best + 1]
    curvature = c0 - 2.0 * c1 + c2
    if curvature <= 0.0:
        return float(lags[best])
    step = lags[1] - lags[0]
    return float(lags[best] + 0.5 * step * (c0 - c2) / curvature)
