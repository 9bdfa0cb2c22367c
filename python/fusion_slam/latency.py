"""The public name of :mod:`fusion_slam.pipeline.latency`: estimating a laser's scan latency
from the log itself (it runs the filter over a log's scans, so it lives in the pipeline)."""

from fusion_slam.pipeline.latency import LatencyEstimate, estimate_scan_latency

__all__ = ["LatencyEstimate", "estimate_scan_latency"]
