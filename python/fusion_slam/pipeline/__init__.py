"""The SLAM pipeline: read or simulate an input, run a filter over it, score the result.

- :func:`run_pipeline` → :class:`PipelineResult` (trajectory, map, diagnostics, timing, memory,
  metrics);
- :mod:`~fusion_slam.pipeline.sources`: CARMEN logs, ROS bags, ``sim:WORLD``;
- :mod:`~fusion_slam.pipeline.config_file`: YAML configuration (SlamConfig or slam_gmapping
  names);
- :mod:`~fusion_slam.pipeline.metrics`: relations, ATE/RPE, map accuracy;
- :mod:`~fusion_slam.pipeline.report`: the metric tables the CLI prints;
- :mod:`~fusion_slam.pipeline.outputs`: the files a run leaves in its output directory
  (:func:`~fusion_slam.pipeline.outputs.write_outputs`);
- :mod:`~fusion_slam.pipeline.latency`: estimating a laser's scan latency from the log.
"""

from fusion_slam.pipeline.config_file import METHODS, build_config, load_config_file
from fusion_slam.pipeline.errors import InputError
from fusion_slam.pipeline.metrics import TrajectoryMetrics, evaluate_map, evaluate_trajectory
from fusion_slam.pipeline.run import PipelineResult, load_relations, run_pipeline
from fusion_slam.pipeline.sources import Source, open_source

__all__ = [
    "METHODS",
    "InputError",
    "PipelineResult",
    "Source",
    "TrajectoryMetrics",
    "build_config",
    "evaluate_map",
    "evaluate_trajectory",
    "load_config_file",
    "load_relations",
    "open_source",
    "run_pipeline",
]
