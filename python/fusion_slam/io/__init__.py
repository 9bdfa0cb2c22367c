"""Reading and writing robot logs and trajectories.

- :mod:`fusion_slam.io.carmen`: CARMEN ``.clf`` logs (plain, gzip, bzip2), corrected-pose logs.
- :mod:`fusion_slam.io.tum`: trajectories in the TUM text format (readable by ``evo``).
- :mod:`fusion_slam.io.rosbag`: ROS 1 / ROS 2 bags (needs the ``bags`` extra: ``rosbags``).

All readers produce :class:`~fusion_slam.io.records.LaserScanRecord`.
"""

from fusion_slam.io.carmen import (
    CarmenLog,
    iter_carmen_scans,
    monotone_stamps,
    read_carmen,
    write_carmen_corrected,
)
from fusion_slam.io.records import LaserScanRecord
from fusion_slam.io.rosbag import BagLog, read_bag  # rosbags is imported only when reading
from fusion_slam.io.tum import read_tum, write_tum

__all__ = [
    "BagLog",
    "CarmenLog",
    "LaserScanRecord",
    "iter_carmen_scans",
    "monotone_stamps",
    "read_bag",
    "read_carmen",
    "read_tum",
    "write_carmen_corrected",
    "write_tum",
]
