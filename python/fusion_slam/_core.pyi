"""Type stub of the compiled module ``fusion_slam._core`` (Rust, pyo3)."""

from typing import Any, TypedDict, final

import numpy as np
import numpy.typing as npt

__all__ = [
    "__version__",
    "LIMITS",
    "CONFIG_DEFAULTS",
    "DIAGNOSTICS_FIELDS",
    "validate_config",
    "validate_laser",
    "Filter",
    "LOCALIZER_DEFAULTS",
    "Localizer",
    "Simulator",
]

__version__: str
LIMITS: dict[str, int | float]
"""The core's upper bounds (src/config.rs, FIELDS): every config field that has one (particles,
seed, threads, kernel_size, beam_skip, iterations, scan_latency in s), a laser's beams, a
dense map's most cells (``map_cells``) and a laser's farthest offset (``laser_offset``, m)."""
CONFIG_DEFAULTS: dict[str, bool | int | float | str]
"""Every config field's default, in the core's order (the fields of ``SlamConfig``)."""
DIAGNOSTICS_FIELDS: list[str]
"""The keys of ``Filter.diagnostics()`` in order: the core's list (src/diagnostics.rs,
``StepDiagnostics::FIELD_NAMES``), then ``best_particle``."""

class _StepDiagnostics(TypedDict):
    """``Filter.diagnostics()``: the last step's figures (checked against
    ``DIAGNOSTICS_FIELDS`` by tests/test_stub.py). A name of the stub only."""

    processed: bool
    n_eff: float
    sample_variance: float
    resampled: bool
    match_score: float
    matched_fraction: float
    failed_matches: int
    proposal_n_eff: float
    position_spread_m: float
    heading_spread_rad: float
    step_time_s: float
    loop_closures: int
    loop_rejections: int
    best_particle: int

def validate_config(config: dict[str, Any]) -> None:
    """Raises what ``Filter(config, ...)`` would for the config (dict of SlamConfig fields):
    ``ValueError`` naming the field out of bounds, ``TypeError`` for a value of the wrong type."""

def validate_laser(
    angle_min: float,
    angle_increment: float,
    count: int,
    range_min: float,
    range_max: float,
    offset: tuple[float, float, float],
) -> None:
    """Raises ``ValueError`` for a laser geometry ``Filter`` would refuse (angles rad, ranges m,
    offset (x m, y m, yaw rad)), naming the field."""

@final
class Filter:
    """The particle filter behind :class:`fusion_slam.FusionSlam`. It may be shared between
    threads: a step holds the filter's lock (with the GIL released) and every other method
    waits for it, so a reader sees the state after the last finished step."""

    def __new__(
        cls,
        config: dict[str, Any],
        laser: tuple[float, float, int, float, float, float, float, float],
        initial_pose: tuple[float, float, float] | None = None,
    ) -> Filter:
        """config: SlamConfig fields; laser: (angle_min rad, angle_increment rad, count,
        range_min m, range_max m, offset_x m, offset_y m, offset_yaw rad)."""
    def __copy__(self) -> Filter:
        """An independent copy in the current state (its own worker pool)."""
    def __deepcopy__(self, memo: Any) -> Filter: ...
    def save_state(self) -> bytes:
        """The state as a state file's bytes (magic, format version, payload, CRC-32)."""
    @staticmethod
    def load_state(data: bytes, threads: int | None = None) -> Filter:
        """The filter a state file holds; ValueError for a damaged file or another format
        version. ``threads`` replaces the saved thread count."""
    def config(self) -> dict[str, Any]:
        """The configuration, as SlamConfig fields."""
    def laser(self) -> tuple[float, float, int, float, float, float, float, float]:
        """The laser as last given (the tuple of ``Filter``)."""
    def initial_pose(self) -> tuple[float, float, float] | None: ...
    def last_reading(self) -> tuple[float, tuple[float, float, float]] | None:
        """(stamp s, odometry (x m, y m, theta rad)) of the last accepted step, as given."""
    def step(
        self,
        ranges: npt.NDArray[np.float64],
        odom: tuple[float, float, float],
        stamp: float,
        laser: tuple[float, float, int, float, float, float, float, float] | None = None,
    ) -> tuple[float, float, float]:
        """Processes one scan; returns the best pose (x m, y m, theta rad). Releases the GIL.
        ``laser`` (the tuple of ``Filter``) is this scan's geometry when it differs; it
        becomes the filter's, and a refused step keeps the old one."""
    def validate_step(
        self, ranges: npt.NDArray[np.float64], odom: tuple[float, float, float], stamp: float
    ) -> None: ...
    def trajectory(
        self, particle: int | None, between: str = "smoothed"
    ) -> npt.NDArray[np.float64]:
        """(n, 4): stamp s, x m, y m, theta rad; ``between``: "smoothed", "interpolated" or
        "forward"."""
    def map(
        self,
    ) -> tuple[npt.NDArray[np.int8], npt.NDArray[np.float32], float, float, float]:
        """(ROS values (h, w), probabilities (h, w), resolution m, origin_x m, origin_y m)."""
    def particles(self) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]:
        """(poses (n, 3), normalised weights (n,))."""
    def diagnostics(self) -> _StepDiagnostics: ...
    def current_pose(self) -> tuple[float, float, float] | None:
        """The best particle's pose now (x m, y m, theta rad); None before the first step."""
    def loop_closures(
        self,
    ) -> list[tuple[int, int, float, float, tuple[float, float, float], float]]:
        """(from_step, to_step, from_stamp s, to_stamp s, (x m, y m, theta rad) of the newer
        pose seen from the older, score) of every accepted loop closure."""
    def loop_rejections(self) -> int: ...
    def map_memory_bytes(self) -> int: ...
    @property
    def step_count(self) -> int: ...
    @property
    def processed_count(self) -> int: ...

LOCALIZER_DEFAULTS: dict[str, int | float]

class _LocalizerDiagnostics(TypedDict):
    """``Localizer.diagnostics()`` (the fields of ``fusion_slam.LocalizerDiagnostics``)."""

    updated: bool
    particles: int
    n_eff: float
    position_spread_m: float
    heading_spread_rad: float
    injected: int
    beam_likelihood: float
    w_slow: float
    w_fast: float

@final
class Localizer:
    """Monte Carlo localization behind :class:`fusion_slam.Localizer` (shared like Filter)."""

    def __new__(
        cls,
        map: npt.NDArray[np.int8],
        resolution: float,
        origin: tuple[float, float],
        laser: tuple[float, float, int, float, float, float, float, float],
        params: dict[str, int | float],
        initial_pose: tuple[float, float, float] | None = None,
    ) -> Localizer:
        """map: ROS values (h, w), row 0 at the lowest y; origin: cell (0, 0)'s corner."""
    def step(
        self, ranges: npt.NDArray[np.float64], odom: tuple[float, float, float], stamp: float
    ) -> tuple[float, float, float]: ...
    def pose(self) -> tuple[float, float, float] | None: ...
    def particles(self) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]: ...
    def trajectory(self) -> npt.NDArray[np.float64]: ...
    def diagnostics(self) -> _LocalizerDiagnostics: ...
    def start_global(self) -> None: ...
    def start_at(self, pose: tuple[float, float, float]) -> None: ...

# --- simulator (sim.rs) ---

@final
class Simulator:
    """The simulator core behind :class:`fusion_slam.sim.Simulator` (Rust crate ``sim2d``)."""

    def __new__(
        cls,
        world: str,
        robot: str = "burger",
        lidar: str = "lds01",
        seed: int = 0,
        range_noise: float | None = None,
        odom_noise: float | dict[str, float] | None = None,
        laser_offset: tuple[float, float, float] | None = None,
        controller: dict[str, float] | None = None,
    ) -> Simulator:
        """world: a built-in name or the JSON text of a world; range_noise: σ metres;
        odom_noise: a factor on the preset model or a dict of its terms; laser_offset:
        (x m, y m, yaw rad); controller: follower tuning. Raises ValueError / TypeError."""
    @staticmethod
    def builtin_worlds() -> list[str]: ...
    @staticmethod
    def builtin_world_json(name: str) -> str:
        """The JSON text of a built-in world; ValueError for an unknown name."""
    @property
    def world_name(self) -> str: ...
    @property
    def world_source(self) -> str:
        """The world file's ``source`` attribution, as JSON text."""
    @property
    def spawn(self) -> tuple[float, float, float]: ...
    @property
    def bounds(self) -> tuple[tuple[float, float], tuple[float, float]]: ...
    @property
    def explore_route(self) -> list[tuple[float, float]] | None: ...
    @property
    def lidar(self) -> dict[str, Any]:
        """angle_min, angle_increment (rad), count, range_min, range_max (m), rate_hz,
        range_noise_std (m), offset (x m, y m, yaw rad), name."""
    @property
    def robot(self) -> dict[str, Any]: ...
    @property
    def odom_noise(self) -> dict[str, float]: ...
    @property
    def seed(self) -> int: ...
    @property
    def physics_dt(self) -> float: ...
    @property
    def time(self) -> float: ...
    @property
    def truth(self) -> tuple[float, float, float]: ...
    @property
    def odom(self) -> tuple[float, float, float]: ...
    def start(
        self, waypoints: list[tuple[float, float]] | None = None, duration: float | None = None
    ) -> None:
        """Resets to the spawn pose at time 0 and starts a route (explore if None)."""
    def next_frames(
        self, max_frames: int
    ) -> tuple[
        npt.NDArray[np.int64],
        npt.NDArray[np.float64],
        npt.NDArray[np.float32],
        npt.NDArray[np.float64],
        npt.NDArray[np.float64],
        npt.NDArray[np.float64],
    ]:
        """(index (n,), stamp s (n,), ranges m (n, count), odom (n, 3), truth (n, 3),
        command (n, 2)); n == 0 once finished. Releases the GIL."""
    @property
    def finished(self) -> bool: ...
    @property
    def route_done(self) -> bool: ...
    @property
    def skipped_waypoints(self) -> list[int]: ...
    def scan_at(
        self, pose: tuple[float, float, float], index: int = 0
    ) -> npt.NDArray[np.float32]: ...
    def true_grid(
        self, resolution: float = 0.05, margin: float = 0.5
    ) -> tuple[npt.NDArray[np.int8], float, float, float]:
        """(data (height, width) int8 ROS values, row 0 at the lowest y, resolution m,
        origin x m, origin y m)."""
    def distance_to_surface(self, points: npt.NDArray[np.float64]) -> npt.NDArray[np.float64]: ...
    def inside_obstacle(self, points: npt.NDArray[np.float64]) -> npt.NDArray[np.bool_]: ...
