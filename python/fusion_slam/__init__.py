"""fusion_slam: fast particle-filter 2D laser SLAM (GMapping-style RBPF and the fusion particle
filter) with a Rust core, and a TurtleBot lidar simulator to test it against ground truth."""

from fusion_slam._core import __version__
from fusion_slam.config import SlamConfig
from fusion_slam.grid import OccupancyGrid
from fusion_slam.laser import LaserSpec
from fusion_slam.localization import Localizer, LocalizerConfig, LocalizerDiagnostics
from fusion_slam.sim import Simulator
from fusion_slam.slam import Diagnostics, FusionSlam, LoopClosure, ParticleSet, Pose

__all__ = [
    "__version__",
    "Diagnostics",
    "FusionSlam",
    "LaserSpec",
    "Localizer",
    "LocalizerConfig",
    "LocalizerDiagnostics",
    "LoopClosure",
    "OccupancyGrid",
    "ParticleSet",
    "Pose",
    "Simulator",
    "SlamConfig",
]
