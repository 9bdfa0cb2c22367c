"""Type stub of the compiled module ``fusion_slam._core`` (Rust, pyo3)."""

from typing import Any

import numpy as np
import numpy.typing as npt

__version__: str

class Filter:
    """The particle filter behind :class:`fusion_slam.FusionSlam`."""

    def __init__(
        self,
        config: dict[str, Any],
        laser: tuple[float, float, int, float, float, float, float, float],
        initial_pose: tuple[float, float, float] | None = None,
    ) -> None:
        """config: SlamConfig fields; laser: (angle_min rad, angle_increment rad, count,
        range_min m, range_max m, offset_x m, offset_y m, offset_yaw rad)."""
    def step(
        self, ranges: npt.NDArray[np.float64], odom: tuple[float, float, float], stamp: float
    ) -> tuple[float, float, float]:
        """Processes one scan; returns the best pose (x m, y m, theta rad). Releases the GIL."""
    def validate_step(self, count: int, odom: tuple[float, float, float], stamp: float) -> None: ...
    def trajectory(self, particle: int | None) -> npt.NDArray[np.float64]:
        """(n, 4): stamp s, x m, y m, theta rad."""
    def map(
        self,
    ) -> tuple[npt.NDArray[np.int8], npt.NDArray[np.float32], float, float, float]:
        """(ROS values (h, w), probabilities (h, w), resolution m, origin_x m, origin_y m)."""
    def particles(self) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]:
        """(poses (n, 3), normalised weights (n,))."""
    def diagnostics(self) -> dict[str, Any]: ...
    def map_memory_bytes(self) -> int: ...
    @property
    def step_count(self) -> int: ...
    @property
    def processed_count(self) -> int: ...
