"""Filter configuration: :class:`SlamConfig`, and :meth:`SlamConfig.from_gmapping` for
slam_gmapping's ROS parameter names."""

from __future__ import annotations

import math
import warnings
from collections.abc import Mapping
from dataclasses import asdict, dataclass, fields, replace
from typing import Any, Literal

import numpy as np

from fusion_slam import _core
from fusion_slam._numbers import as_float

__all__ = ["SlamConfig", "GMAPPING_PARAMETERS", "GMAPPING_NO_EQUIVALENT"]

Method = Literal["rbpf", "gmapping", "fusion"]
ResamplerName = Literal["systematic", "residual", "multinomial"]


@dataclass(frozen=True)
class SlamConfig:
    """Every parameter of the filter, with GMapping's defaults where GMapping has one, except
    the update gate (``linear_update`` 0.5 m, ``angular_update`` 0.25 rad: twice as many
    processed scans as slam_gmapping's 1.0 m / 0.5 rad, which lowers the relation error on the
    intel and aces logs by about a fifth) and ``observation_gain`` (1.5 against 3: flatter
    weights keep more lineages; docs/BENCHMARKS.md).

    The bracketed name in each description is the slam_gmapping parameter it corresponds to.
    All lengths are metres, angles radians, times seconds.
    """

    method: Method = "fusion"
    """Filter: ``"rbpf"`` (motion-model proposal, resampling at every processed scan),
    ``"gmapping"`` (scan-matched proposal, adaptive resampling) or ``"fusion"`` (the fused
    K-sample proposal, fused weight and fused adaptive resampling; see docs/ALGORITHM_NOTES.md)."""
    particles: int = 30
    """Number of particles (>= 1) [particles]."""
    seed: int = 0
    """Seed of every random stream; the same seed gives the same result on any thread count."""
    threads: int = 0
    """Worker threads for the particles; 0 = one per core. Results do not depend on it."""

    resolution: float = 0.05
    """Map cell size, metres (at least 1e-4: 0.1 mm) [delta]."""
    occ_threshold: float = 0.25
    """A cell is occupied when hits/visits exceeds this, in (0, 1) [occ_thresh]."""
    max_range: float = 0.0
    """Readings at or beyond this many metres are "no return"; 0 = the laser's range_max
    [maxRange]."""
    max_usable_range: float = 0.0
    """Beams are cut at this many metres: a longer return only clears free space; 0 = max_range
    [maxUrange]."""
    clear_no_return: bool = False
    """Whether a reading at or beyond the laser's range_max (+inf included) clears free space
    up to max_usable_range; NaN and readings at or below range_min never do."""

    kernel_size: int = 1
    """Half-width of the likelihood's search window, cells [kernelSize]."""
    score_sigma: float = 0.05
    """Width σ_s of the matcher score exp(-d²/σ_s), m² [sigma]."""
    likelihood_sigma: float = 0.075
    """Width σ_l of the log-likelihood -d²/σ_l, m² [lsigma]."""
    unmatched_distance: float = 0.7071
    """Distance counted in the log-likelihood for a beam that matches nothing, metres: it adds
    ``-unmatched_distance² / likelihood_sigma``; 0.7071 m is GMapping's ``nullLikelihood``
    (-0.5 / σ_l)."""
    observation_gain: float = 1.5
    """Weight increments (log-likelihoods) are divided by ``observation_gain × particles``,
    flattening the weights, as slam_gmapping's ``normalize()`` does [ogain; slam_gmapping's
    default is 3]. ``from_gmapping`` passes ``ogain`` through. At 30 particles, 1.5 keeps the
    filter's lineages alive until the loops close on the aces log (0.043 m over 24 seeds,
    against 0.051 m at 1) and on the simulator's office_loop; 2, 3 and sharper lose them on
    more seeds. ``observation_gain × particles`` sets the weights' temperature; 60 particles
    at 0.75 (the same product) give aces 0.050 m over 24 seeds, with a lower median
    (docs/BENCHMARKS.md)."""
    beam_skip: int = 0
    """Beams skipped between two beams used by the likelihood [lskip]."""

    linear_step: float = 0.05
    """Scan matcher's initial translation step, metres [lstep]."""
    angular_step: float = 0.05
    """Scan matcher's initial rotation step, radians [astep]."""
    iterations: int = 5
    """Scan matcher's step halvings before it stops [iterations]."""
    min_score: float = 0.0
    """A scan match scoring at or below this fails; the motion sample is kept [minimumScore]."""
    degenerate_ratio: float = 0.0
    """Beyond the paper: where the scan's surface normals constrain one direction only ``ρ``
    times as much as the other (a corridor), the match's move along the weak direction is
    scaled by ``ρ²/(ρ² + degenerate_ratio²)``, keeping the odometry there. 0 is the paper's
    matcher (docs/ALGORITHM_NOTES.md, "Degenerate scans"). 1.0 improves the simulator's
    loop worlds but makes intel worse (0.0283 against 0.0256 m over 24 seeds), so it is not
    a default (docs/BENCHMARKS.md, "The simulator's loop worlds")."""

    alpha1: float = 0.01
    """Odometry model: rotation noise from rotation, rad²/rad² [(stt/2)²]."""
    alpha2: float = 0.0025
    """Odometry model: rotation noise from translation, rad²/m² [(str/2)²]."""
    alpha3: float = 0.0025
    """Odometry model: translation noise from translation, m²/m² [(srr/2)²]."""
    alpha4: float = 0.01
    """Odometry model: translation noise from rotation, m²/rad² [(srt/2)²]."""
    motion_min_std_xy: float = 0.005
    """Odometry model: standard-deviation floor on translation, metres (> 0)."""
    motion_min_std_theta: float = 0.005
    """Odometry model: standard-deviation floor on rotation, radians (> 0)."""

    linear_update: float = 0.5
    """Process a scan once the robot travelled this many metres [linearUpdate; slam_gmapping's
    default is 1.0, TurtleBot's gmapping launch files use 0.5]."""
    angular_update: float = 0.25
    """... or turned this many radians [angularUpdate; slam_gmapping's default is 0.5]."""
    temporal_update: float = -1.0
    """... or this many seconds passed; negative = never [temporalUpdate]."""

    resample_threshold: float = 0.5
    """Adaptive resampling happens when N_e < resample_threshold · particles
    [resampleThreshold]."""
    resampler: ResamplerName = "systematic"
    """Resampler of the adaptive policies (``gmapping``, ``fusion`` with F3)."""

    sample_range_xy: float = 0.01
    """Fused proposal: ± range of the sample grid in x and y, metres [llsamplerange]."""
    sample_step_xy: float = 0.01
    """Fused proposal: grid step in x and y, metres [llsamplestep]."""
    sample_range_theta: float = 0.005
    """Fused proposal: ± range in heading, radians [lasamplerange]."""
    sample_step_theta: float = 0.005
    """Fused proposal: step in heading, radians [lasamplestep]."""
    fused_proposal: bool = True
    """F1: draw the pose from the Gaussian fitted to the K samples (off: keep the matched pose)."""
    fused_weight: bool = True
    """F2: weight by η/N_e, the τ-weighted mean likelihood (off: by η, Grisetti et al. 2007)."""
    fused_resampling: bool = True
    """F3: adaptive resampling with the low-variance resampler (off: multinomial resampling at
    every processed scan)."""

    scan_latency: float = 0.0
    """Seconds (>= 0) between a scan's acquisition and its stamp: the odometry used for a scan
    is interpolated at ``stamp - scan_latency`` from the readings of this and earlier steps.
    ``fusion-slam run`` estimates it from the log unless told (``--scan-latency``); see
    :func:`fusion_slam.pipeline.latency.estimate_scan_latency`."""
    max_odometry_jump: float = 5.0
    """The farthest the odometry may move between two steps, metres (0: no limit). A step that
    moves farther is refused with a ``ValueError`` giving both poses, and the filter is left as
    it was: a jump that large is a reset or a glitch of the odometry (intel's and aces'
    largest steps are 0.22 and 0.38 m), and taking it would scatter the particles and stretch
    the map by that much."""
    smoother_pose_std_xy: float = 0.01
    """Trajectory smoother (:meth:`FusionSlam.trajectory`): standard deviation of a processed
    pose's x and y, metres (the fused proposal's sample grid half-width)."""
    smoother_pose_std_theta: float = 0.005
    """Trajectory smoother: standard deviation of a processed pose's heading, radians."""
    smoother_odom_std_xy: float = 0.01
    """Trajectory smoother: odometry's translational error, metres per √(metre of motion), motion
    being path length plus rotation at ``linear_update / angular_update`` metres per radian."""
    smoother_odom_std_theta: float = 0.0175
    """Trajectory smoother: odometry's heading error, radians per √(metre of motion)."""

    loop_closure: bool = True
    """Loop closure (beyond the paper): a pose-graph back end matches scans against older
    parts of the map and, when it finds a loop, optimises the trajectory and rebuilds the map
    from it (docs/LOOP_CLOSURE.md). ``False`` is the paper's filter exactly."""
    loop_min_travel: float = 10.0
    """Loop closure: a candidate lies at least this far back along the path, metres."""
    loop_search_radius: float = 4.0
    """Loop closure: the widest search radius around a candidate, metres (the radius grows
    with the path driven since the candidate, up to this; at most 10)."""
    loop_min_score: float = 0.75
    """Loop closure: a match counts only above this score, the mean hit likelihood of the
    scan's points in the submap (0–1)."""

    def __post_init__(self) -> None:
        # Python's part is the types: numpy scalars become plain bool, int and float, and a
        # value of the wrong type is a TypeError. Every bound is the core's
        # (src/config.rs, FIELDS), which refuses the config with a ValueError naming the field.
        for f in fields(self):
            value = getattr(self, f.name)
            expected = f.type if isinstance(f.type, str) else f.type.__name__
            if expected == "bool":
                if not isinstance(value, (bool, np.bool_)):
                    raise TypeError(f"SlamConfig.{f.name} must be a bool, got {value!r}")
                object.__setattr__(self, f.name, bool(value))
            elif expected == "int":
                if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)):
                    raise TypeError(f"SlamConfig.{f.name} must be an int, got {value!r}")
                object.__setattr__(self, f.name, int(value))
            elif expected == "float":
                if isinstance(value, (bool, np.bool_)) or not isinstance(
                    value, (int, float, np.integer, np.floating)
                ):
                    raise TypeError(f"SlamConfig.{f.name} must be a number, got {value!r}")
                object.__setattr__(self, f.name, as_float(value))
        _core.validate_config(self.to_dict())

    def replace(self, **changes: Any) -> SlamConfig:
        """A copy with some fields changed (validated again)."""
        return replace(self, **changes)

    def to_dict(self) -> dict[str, Any]:
        """All fields as a plain dict (what the compiled core receives)."""
        return asdict(self)

    @classmethod
    def from_dict(cls, values: Mapping[str, Any]) -> SlamConfig:
        """Builds a config from a dict of field names; unknown names raise ``ValueError``."""
        known = {f.name for f in fields(cls)}
        unknown = sorted(set(values) - known)
        if unknown:
            raise ValueError(f"unknown SlamConfig parameter(s) {unknown}; known: {sorted(known)}")
        return cls(**dict(values))

    @classmethod
    def from_gmapping(cls, params: Mapping[str, Any], **overrides: Any) -> SlamConfig:
        """Builds a config from slam_gmapping's ROS parameter names.

        See :data:`GMAPPING_PARAMETERS` for what each name maps to. The names in
        :data:`GMAPPING_NO_EQUIVALENT` are accepted and ignored with a warning (the map grows
        on demand, frames and publishing belong to ROS). Any other name raises ``ValueError``.
        ``method`` defaults to ``"gmapping"``; ``overrides`` are SlamConfig field names.

        The odometry noise parameters ``srr, srt, str, stt`` are standard-deviation
        coefficients; the Thrun et al. model takes variance coefficients. GMapping draws its
        motion noise at every odometry reading, so over one update interval of many readings
        the spread is several times smaller than one draw with the same coefficients over the
        whole interval, which is what this filter does. The mapping therefore halves them:
        ``alpha3 = (srr/2)²``, ``alpha4 = (srt/2)²``, ``alpha2 = (str/2)²``,
        ``alpha1 = (stt/2)²`` (docs/ALGORITHM_NOTES.md; measured on the intel and aces logs).
        """
        values: dict[str, Any] = {"method": "gmapping"}
        ignored = []
        for name, value in params.items():
            if name in GMAPPING_NO_EQUIVALENT:
                ignored.append(name)
                continue
            if name not in GMAPPING_PARAMETERS:
                raise ValueError(
                    f"unknown slam_gmapping parameter {name!r}; known: "
                    f"{sorted(GMAPPING_PARAMETERS) + sorted(GMAPPING_NO_EQUIVALENT)}"
                )
            target, squared = GMAPPING_PARAMETERS[name]
            if isinstance(value, (bool, np.bool_)) or not isinstance(
                value, (int, float, np.integer, np.floating)
            ):
                raise TypeError(f"slam_gmapping parameter {name} must be a number, got {value!r}")
            number = as_float(value)
            if not math.isfinite(number):
                raise ValueError(f"slam_gmapping parameter {name} must be finite, got {value}")
            if target in ("particles", "kernel_size", "iterations", "beam_skip"):
                if number != int(number):
                    raise ValueError(
                        f"slam_gmapping parameter {name} must be a whole number, got {value}"
                    )
                value = int(value)
            elif squared and abs(number) > 1e150:  # its square would overflow
                raise ValueError(
                    f"slam_gmapping parameter {name} is too large to square, got {value}"
                )
            if squared and not value >= 0:  # squaring would hide the sign
                raise ValueError(
                    f"slam_gmapping parameter {name} is a standard deviation and must be >= 0, "
                    f"got {value}"
                )
            values[target] = (0.5 * float(value)) ** 2 if squared else value
        if ignored:
            warnings.warn(
                f"slam_gmapping parameters without an equivalent were ignored: {sorted(ignored)}",
                stacklevel=2,
            )
        values.update(overrides)
        return cls.from_dict(values)


GMAPPING_PARAMETERS: dict[str, tuple[str, bool]] = {
    "particles": ("particles", False),
    "delta": ("resolution", False),
    "maxRange": ("max_range", False),
    "maxUrange": ("max_usable_range", False),
    "sigma": ("score_sigma", False),
    "kernelSize": ("kernel_size", False),
    "lstep": ("linear_step", False),
    "astep": ("angular_step", False),
    "iterations": ("iterations", False),
    "lsigma": ("likelihood_sigma", False),
    "ogain": ("observation_gain", False),
    "lskip": ("beam_skip", False),
    "minimumScore": ("min_score", False),
    "srr": ("alpha3", True),
    "srt": ("alpha4", True),
    "str": ("alpha2", True),
    "stt": ("alpha1", True),
    "linearUpdate": ("linear_update", False),
    "angularUpdate": ("angular_update", False),
    "temporalUpdate": ("temporal_update", False),
    "resampleThreshold": ("resample_threshold", False),
    "llsamplerange": ("sample_range_xy", False),
    "llsamplestep": ("sample_step_xy", False),
    "lasamplerange": ("sample_range_theta", False),
    "lasamplestep": ("sample_step_theta", False),
    "occ_thresh": ("occ_threshold", False),
}
"""slam_gmapping name → (SlamConfig field, whether the value maps to (value/2)²)."""

GMAPPING_NO_EQUIVALENT: frozenset[str] = frozenset(
    {
        "xmin",
        "xmax",
        "ymin",
        "ymax",
        "map_update_interval",
        "throttle_scans",
        "base_frame",
        "odom_frame",
        "map_frame",
        "transform_publish_period",
        "tf_delay",
        "minRange",
    }
)
"""slam_gmapping parameters with no equivalent here: the grid grows on demand (xmin…ymax),
publishing, throttling and frames are ROS concerns."""
