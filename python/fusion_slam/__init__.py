"""fusion_slam: particle-filter 2D laser SLAM with a Rust core."""

from fusion_slam._core import __version__

__all__ = ["__version__"]
