"""Accuracy metrics: the relations metric, ATE/RPE, and map accuracy against true geometry."""

from fusion_slam.eval.map_accuracy import MapAccuracy, map_accuracy
from fusion_slam.eval.relations import (
    LOCAL_GAP_S,
    REVISIT_GAP_S,
    Relations,
    RelationsResult,
    evaluate_relations,
    read_relations,
)
from fusion_slam.eval.statistics import ErrorStats
from fusion_slam.eval.trajectory import (
    TrajectoryError,
    absolute_trajectory_error,
    align_se2,
    associate,
    relative_pose_error,
)

__all__ = [
    "LOCAL_GAP_S",
    "REVISIT_GAP_S",
    "ErrorStats",
    "MapAccuracy",
    "Relations",
    "RelationsResult",
    "TrajectoryError",
    "absolute_trajectory_error",
    "align_se2",
    "associate",
    "evaluate_relations",
    "map_accuracy",
    "read_relations",
    "relative_pose_error",
]
