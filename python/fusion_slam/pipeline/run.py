"""`run_pipeline`: one SLAM run over an input, timed and scored."""

from __future__ import annotations

import os
import resource
import sys
import time
import warnings
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

import numpy as np

from fusion_slam import _core
from fusion_slam.config import SlamConfig
from fusion_slam.eval import MapAccuracy, Relations, read_relations
from fusion_slam.grid import OccupancyGrid
from fusion_slam.io.carmen import monotone_stamps
from fusion_slam.pipeline.config_file import build_config_with_file
from fusion_slam.pipeline.diagnostics import DiagnosticsLog
from fusion_slam.pipeline.errors import InputError
from fusion_slam.pipeline.latency import LatencyEstimate, estimate_scan_latency
from fusion_slam.pipeline.metrics import (
    TrajectoryMetrics,
    evaluate_map,
    evaluate_trajectory,
    odometry_from,
    overlapping_relations,
)
from fusion_slam.pipeline.resume import continuation
from fusion_slam.pipeline.sources import Source, open_source
from fusion_slam.slam import FusionSlam, LoopClosure

__all__ = [
    "PipelineResult",
    "run_pipeline",
    "run_filter",
    "load_state",
    "load_relations",
    "peak_rss_mb",
    "resolve_scan_latency",
]


def peak_rss_mb() -> float:
    """Peak resident set size of this process so far, MB (``ru_maxrss``; KiB on Linux)."""
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    return peak / (1024.0 * 1024.0) if sys.platform == "darwin" else peak / 1024.0


@dataclass
class PipelineResult:
    """Everything one run produced.

    Attributes:
        source: the input.
        method: the method name asked for (a key of ``METHOD_PRESETS``).
        config: the filter's full configuration.
        poses: estimated robot pose of every scan, (n, 3): x m, y m, theta rad (map frame).
        odometry: the raw odometry of every scan in the map frame (same start), (n, 3).
        grid: the best particle's map.
        diagnostics: the filter's per-step diagnostics.
        wall_time_s: compute time of the filter over all scans, seconds (reading the input
            and simulating are not included).
        processed_scans: scans that passed the update gate.
        peak_rss_mb: peak resident memory of the process at the end of the run (reading and
            SLAM; before any output, e.g. the matplotlib figure, is written), MB.
        map_memory_mb: map memory held by all particles at the end, MB (shared tiles once).
        metrics: the estimate's scores (empty without ground truth).
        odometry_metrics: the raw odometry's scores, for comparison.
        map_accuracy: the map's accuracy against the true geometry (simulator), or ``None``.
        true_grid: the true occupancy grid at the map's resolution (simulator), or ``None``.
        latency_estimate: the scan latency estimate the run used (``config.scan_latency``),
            or ``None`` when the latency was given or known.
        loop_closures: the loop closures the filter accepted (``config.loop_closure``); their
            steps count from the filter's first step (a resumed filter's include the saved
            run's steps).
        loop_closure_links: each closure's two positions ((x, y), (x, y)) metres, from the
            filter's whole trajectory (for a resumed run the older one may lie in the saved
            part).
    """

    source: Source
    method: str
    config: SlamConfig
    poses: np.ndarray
    odometry: np.ndarray
    grid: OccupancyGrid
    diagnostics: DiagnosticsLog
    wall_time_s: float
    processed_scans: int
    peak_rss_mb: float
    map_memory_mb: float
    metrics: TrajectoryMetrics
    odometry_metrics: TrajectoryMetrics
    map_accuracy: MapAccuracy | None = None
    true_grid: OccupancyGrid | None = None
    latency_estimate: LatencyEstimate | None = None
    loop_closures: tuple[LoopClosure, ...] = ()
    loop_closure_links: tuple[tuple[tuple[float, float], tuple[float, float]], ...] = ()

    @property
    def scans(self) -> int:
        """Number of scans fed to the filter."""
        return int(self.poses.shape[0])

    @property
    def stamps(self) -> np.ndarray:
        """The scans' stamps as recorded (seconds), (n,)."""
        return self.source.stamps

    @property
    def trajectory(self) -> np.ndarray:
        """(n, 4): recorded stamp s, x m, y m, theta rad of every scan."""
        return np.column_stack([self.stamps, self.poses])

    @property
    def ms_per_processed_scan(self) -> float | None:
        """Wall time divided by the processed scans, milliseconds (``None`` if none)."""
        if self.processed_scans == 0:
            return None
        return 1e3 * self.wall_time_s / self.processed_scans


def load_relations(path: str | os.PathLike[str]) -> Relations:
    """Read a relations file, turning every problem into :class:`InputError`."""
    try:
        return read_relations(path)
    except FileNotFoundError:
        raise InputError(f"relations file not found: {path}") from None
    except (OSError, UnicodeDecodeError, ValueError) as exc:
        raise InputError(f"cannot read relations file {path}: {exc}") from None


_LIKELY_LATENCY_S = 1.0
"""A given scan latency above this (seconds) draws a warning."""


def resolve_scan_latency(
    source: Source,
    config: SlamConfig,
    scan_latency: float | str = "auto",
    *,
    config_gives_it: bool = False,
) -> tuple[float, LatencyEstimate | None]:
    """The scan latency (seconds) to run ``source`` with, and the estimate it came from.

    A number is used as given. ``"auto"`` takes ``config.scan_latency`` when
    ``config_gives_it`` (the configuration set it explicitly, 0 included), else the latency
    the source knows (the simulator's is 0), else estimates it from the scans with
    :func:`~fusion_slam.pipeline.latency.estimate_scan_latency` (once per source and settings).
    """
    if not isinstance(scan_latency, str):
        value = float(scan_latency)
        most = float(_core.LIMITS["scan_latency"])
        if not (np.isfinite(value) and 0.0 <= value <= most):
            raise InputError(
                f"scan latency must be a number of seconds in [0, {most:g}], got {value}"
            )
        if value > _LIKELY_LATENCY_S:
            warnings.warn(
                f"a scan latency of {value:g} s is far above a laser's usual 0-0.2 s; the "
                "odometry used for each scan is that much older",
                stacklevel=2,
            )
        return value, None
    if scan_latency != "auto":
        raise InputError(
            f"scan latency must be 'auto' or a number of seconds, got {scan_latency!r}"
        )
    if config_gives_it:
        return config.scan_latency, None
    if source.scan_latency is not None:
        return source.scan_latency, None
    settings = config.replace(method="gmapping", particles=1, seed=0, threads=1)
    key = tuple(sorted(settings.to_dict().items()))
    estimate = source.latency_estimates.get(key)
    if estimate is None:
        try:
            estimate = estimate_scan_latency(source.scans, source.laser, config=config)
        except ValueError as exc:
            raise InputError(f"{source.name}: estimating the scan latency: {exc}") from None
        source.latency_estimates[key] = estimate
    return estimate.seconds, estimate


StepObserver = Callable[[FusionSlam, np.ndarray, Sequence[float], float], None]
"""Called after each step with the filter and the step's ranges (m), odometry and stamp (s)."""

ProgressMode = Literal["bar", "lines", "none"]
"""How a run shows its progress on stderr: a tqdm bar, a plain line every
:data:`PROGRESS_LINE_EVERY_S` seconds (for a log file or a pipe), or nothing."""

PROGRESS_LINE_EVERY_S = 15.0
"""Seconds between two progress lines (``progress="lines"``)."""


def progress_mode(progress: bool | ProgressMode) -> ProgressMode:
    """``True`` is ``"bar"``, ``False`` is ``"none"``; a mode is itself."""
    if progress is True:
        return "bar"
    if progress is False:
        return "none"
    if progress not in ("bar", "lines", "none"):
        raise ValueError(
            f"progress must be True, False, 'bar', 'lines' or 'none', got {progress!r}"
        )
    return progress


class ProgressLines:
    """A plain progress line on stderr every :data:`PROGRESS_LINE_EVERY_S` seconds:
    ``fusion: 1200/5000 scans (24 %), 140 processed, 31 s``."""

    def __init__(self, label: str, total: int, every_s: float | None = None) -> None:
        self.label, self.total = label, total
        self.every_s = PROGRESS_LINE_EVERY_S if every_s is None else every_s
        self.start = time.perf_counter()
        self.next_at = self.start + self.every_s

    def step(self, done: int, processed: int) -> None:
        """Prints a line when the time has come since the last."""
        now = time.perf_counter()
        if now < self.next_at:
            return
        self.next_at = now + self.every_s
        share = 100.0 * done / self.total if self.total else 100.0
        print(
            f"{self.label}: {done}/{self.total} scans ({share:.0f} %), {processed} processed, "
            f"{now - self.start:.0f} s",
            file=sys.stderr,
            flush=True,
        )


def run_filter(
    source: Source,
    config: SlamConfig,
    *,
    progress: bool | ProgressMode = False,
    label: str | None = None,
    slam: FusionSlam | None = None,
    observer: StepObserver | None = None,
) -> tuple[FusionSlam, DiagnosticsLog, float]:
    """Feed every scan of ``source`` to a new filter, or to ``slam`` (a resumed one).

    The filter gets the stamps made non-decreasing (:func:`~fusion_slam.io.carmen.
    monotone_stamps`); a new one starts at the first true pose when the source has ground
    truth, else at the first odometry pose. A resumed one gets the stamps and odometry moved
    onto its own clock and frame where they do not go on from its last step
    (:mod:`~fusion_slam.pipeline.resume`), with a warning saying so.

    ``observer(slam, ranges, odom, stamp)``, when given, is called after every step with what
    the filter was given (a live view, :class:`fusion_slam.viz.RerunLogger`'s ``log_step``);
    its time is part of the wall time.

    Returns:
        ``(slam, diagnostics, wall_time_s)``.
    """
    from tqdm import tqdm

    if slam is None:
        initial = tuple(source.truth[0]) if source.truth is not None else None
        try:
            slam = FusionSlam(config, source.laser, initial_pose=initial)
        except ValueError as exc:
            raise InputError(f"{source.name}: {exc}") from None
    stamps = monotone_stamps(source.stamps)
    onto = continuation(slam, float(stamps[0]), source.scans[0].odom) if source.scans else None
    if onto is not None:
        stamps = onto.stamps(stamps)
        for note in onto.notes():
            warnings.warn(f"{source.name}: {note}", stacklevel=2)
    log = DiagnosticsLog()
    mode = progress_mode(progress)
    bar = tqdm(
        total=len(source.scans),
        unit="scan",
        desc=label or config.method,
        disable=mode != "bar",
        dynamic_ncols=True,
        leave=False,
    )
    lines = ProgressLines(label or config.method, len(source.scans)) if mode == "lines" else None
    start = time.perf_counter()
    with bar:
        for i, (scan, stamp) in enumerate(zip(source.scans, stamps, strict=True)):
            try:
                odom = scan.odom if onto is None else onto.odometry(scan.odom)
                slam.step(scan.ranges, odom, float(stamp), laser=scan.laser)
            except ValueError as exc:
                raise InputError(f"{source.name}: scan {i} (stamp {stamp:.3f} s): {exc}") from None
            log.append(slam.diagnostics())
            if observer is not None:
                observer(slam, scan.ranges, odom, float(stamp))
            if mode == "bar" and i % 50 == 49:
                bar.set_postfix(processed=slam.processed_scans, refresh=False)
                bar.update(50)
            elif lines is not None:
                lines.step(i + 1, slam.processed_scans)
        # The bar's last figures are the result's.
        bar.set_postfix(processed=slam.processed_scans, refresh=False)
        bar.update(len(source.scans) - bar.n)
    wall = time.perf_counter() - start
    return slam, log, wall


def load_state(path: str | os.PathLike[str], threads: int | None = None) -> FusionSlam:
    """:meth:`FusionSlam.load`, turning every problem into :class:`InputError`."""
    try:
        return FusionSlam.load(path, threads=threads)
    except FileNotFoundError:
        raise InputError(f"state file not found: {path}") from None
    except OSError as exc:
        raise InputError(f"cannot read the state file {path}: {exc}") from None
    except ValueError as exc:
        raise InputError(str(exc)) from None


def _refuse_with_resume(**given: object) -> None:
    """A resumed filter keeps its configuration: options that would change it are refused."""
    names = {
        "method": "--method",
        "particles": "--particles",
        "config_file": "--config",
        "overrides": "--set / --loop-closure",
        "scan_latency": "--scan-latency",
        "seed": "--seed (the saved filter keeps its seed; --sim-seed sets the simulator's)",
    }
    clash = [
        names[k]
        for k, v in given.items()
        if v is not None and not (k == "scan_latency" and v == "auto")
    ]
    if clash:
        raise InputError(
            f"--resume goes on with the saved filter's own configuration; drop {', '.join(clash)} "
            "(only --threads may change), or start a new run without --resume"
        )


def run_pipeline(
    source: str | Source,
    *,
    method: str | None = None,
    particles: int | None = None,
    config_file: str | os.PathLike[str] | None = None,
    seed: int = 0,
    threads: int | None = None,
    overrides: dict[str, Any] | None = None,
    relations: str | os.PathLike[str] | Relations | None = None,
    align: bool = False,
    duration: float | None = None,
    route: str | Sequence[tuple[float, float]] = "explore",
    sim_seed: int | None = None,
    scan_topic: str | None = None,
    odom_topic: str | None = None,
    carmen_odometry: str = "auto",
    carmen_on_error: str = "raise",
    base_frame: str | None = None,
    odom_frame: str | None = None,
    tf_topic: str | None = None,
    laser_offset: tuple[float, float, float] | None = None,
    laser_upside_down: bool | None = None,
    scan_latency: float | str = "auto",
    progress: bool | ProgressMode = False,
    resume: str | os.PathLike[str] | None = None,
    save: str | os.PathLike[str] | None = None,
    observer: StepObserver | None = None,
) -> PipelineResult:
    """Run SLAM over an input and score it against whatever ground truth it has.

    Args:
        source: a CARMEN log path, a bag path, ``sim:WORLD``, or an opened :class:`Source`
            (to run several methods on the same simulated frames).
        method: ``rbpf``, ``gmapping``, ``fusion`` or ``improved`` (``None``: the config
            file's, else ``fusion``).
        particles: number of particles (``None``: the config file's, else 30).
        config_file: YAML with SlamConfig or slam_gmapping names (see
            :mod:`fusion_slam.pipeline.config_file`).
        seed: the filter's seed.
        threads: worker threads (0 = one per core); results do not depend on it.
        overrides: further SlamConfig fields.
        relations: a relations file or :class:`~fusion_slam.eval.Relations` to score with.
        align: SE(2)-align the estimate to the truth before the ATE.
        duration: simulated seconds (``sim:`` only; ``None`` = the whole route).
        route: simulator route, ``explore`` or (x, y) waypoints (``sim:`` only).
        sim_seed: the simulator's seed (``None`` = ``seed``, else 0).
        scan_topic, odom_topic: a bag's LaserScan and Odometry topics (``None``: the only one).
        base_frame: a bag's robot frame for odometry from ``/tf`` (``None``: the only one).
        odom_frame, tf_topic, laser_offset, laser_upside_down: a bag's odometry frame on
            tf, its tf topic, the laser's pose on the robot and whether it is upside down
            (see :func:`~fusion_slam.pipeline.open_source`).
        carmen_odometry: a CARMEN log's scan odometry: ``auto``, ``interpolate`` or
            ``as_logged`` (see :func:`fusion_slam.io.read_carmen`).
        carmen_on_error: ``raise`` (a malformed line of a CARMEN log is an error) or
            ``skip`` (such lines are skipped, and counted in a warning and in the source's
            description).
        scan_latency: seconds between a scan's acquisition and its stamp, or ``"auto"``
            (the config file's value if it has one, else :func:`resolve_scan_latency`); an
            ``overrides`` entry wins over both. The run's ``config.scan_latency``.
        progress: ``True`` or ``"bar"`` shows a progress bar (tqdm, on stderr); ``"lines"``
            prints a plain line every 15 s instead (for a log file or a pipe).
        resume: a state file (:meth:`FusionSlam.save`) to go on from: its filter, with its
            own configuration, takes the input's scans after its own. ``method``,
            ``particles``, ``config_file``, ``overrides`` and ``scan_latency`` must then be
            left unset; ``threads`` may change. The result's poses are the input's scans'
            only; the map is the whole map.
        save: write the filter's state here at the end (a state file).
        observer: called after each step (see :func:`run_filter`), e.g. a live view.

    Raises:
        InputError: any user mistake (missing file, wrong format, bad parameter, unknown
            world, relations outside the log).
    """
    resumed = None
    if resume is not None:
        _refuse_with_resume(
            method=method,
            particles=particles,
            config_file=config_file,
            overrides=overrides,
            scan_latency=scan_latency,
            seed=seed or None,
        )
        resumed = load_state(resume, threads)
        method = resumed.config.method
    # the file is read once: the configuration and the latency rule must see the same file
    config, contents = build_config_with_file(
        config_file=config_file,
        method=method,
        particles=particles,
        seed=seed,
        threads=threads,
        overrides=overrides,
    )
    label = method or config.method
    if isinstance(relations, (str, os.PathLike)):
        relations = load_relations(relations)
    if isinstance(source, str):
        source = open_source(
            source,
            sim_seed=(seed or 0) if sim_seed is None else sim_seed,
            duration=duration,
            route=route,
            scan_topic=scan_topic,
            odom_topic=odom_topic,
            carmen_odometry=carmen_odometry,
            base_frame=base_frame,
            carmen_on_error=carmen_on_error,
            odom_frame=odom_frame,
            tf_topic=tf_topic,
            laser_offset=laser_offset,
            laser_upside_down=laser_upside_down,
        )
    if relations is not None:
        overlapping_relations(relations, source.stamps)  # fail before the long part
    if resumed is not None:
        config, latency_estimate = resumed.config, None
    else:
        if overrides and "scan_latency" in overrides:  # overrides win over everything
            scan_latency = config.scan_latency
        latency, latency_estimate = resolve_scan_latency(
            source,
            config,
            scan_latency,
            config_gives_it=contents is not None
            and contents[0] == "slam"
            and "scan_latency" in contents[1],
        )
        try:
            config = config.replace(scan_latency=latency)
        except ValueError as exc:
            raise InputError(str(exc)) from None
    earlier_steps = 0 if resumed is None else resumed.steps
    slam, log, wall = run_filter(
        source, config, progress=progress, label=label, slam=resumed, observer=observer
    )
    if save is not None:
        try:
            Path(save).parent.mkdir(parents=True, exist_ok=True)
            slam.save(save)
        except OSError as exc:
            raise InputError(f"cannot write the state file {save}: {exc}") from None
    whole = slam.trajectory()
    poses = np.ascontiguousarray(whole[earlier_steps:, 1:4])
    closures = tuple(slam.loop_closures())
    links = tuple(
        (
            (float(whole[c.from_step, 1]), float(whole[c.from_step, 2])),
            (float(whole[c.to_step, 1]), float(whole[c.to_step, 2])),
        )
        for c in closures
    )
    start = source.truth[0] if source.truth is not None else source.scan_odometry[0]
    odometry = odometry_from(start, source.scan_odometry)
    metrics, odometry_metrics = (
        evaluate_trajectory(
            source.stamps,
            trajectory,
            relations=relations,
            odometry=source.odometry,
            truth=source.truth,
            align=align,
        )
        for trajectory in (poses, odometry)
    )
    grid = slam.map()
    true_grid = None
    if source.true_grid_at is not None:
        try:
            true_grid = source.true_grid_at(config.resolution)
        except ValueError as exc:  # e.g. a resolution over 1 m, or a world too large
            warnings.warn(f"map recall not computed: no true grid ({exc})", stacklevel=2)
    accuracy = evaluate_map(
        grid,
        true_grid=true_grid,
        surface_distance=source.surface_distance,
        occupied_threshold=config.occ_threshold,
    )
    return PipelineResult(
        source=source,
        method=label,
        config=config,
        poses=poses,
        odometry=odometry,
        grid=grid,
        diagnostics=log,
        wall_time_s=wall,
        processed_scans=slam.processed_scans,
        peak_rss_mb=peak_rss_mb(),
        map_memory_mb=slam.map_memory_bytes() / 1e6,
        metrics=metrics,
        odometry_metrics=odometry_metrics,
        map_accuracy=accuracy,
        true_grid=true_grid,
        latency_estimate=latency_estimate,
        loop_closures=closures,
        loop_closure_links=links,
    )
