"""Accuracy of the compensation levels: from the model, and measured on the twin.

Modules: ``levels`` (the pose error each transmission level leaves, from the model), ``map`` (the accuracy
map: true against commanded pose on the twin over a workspace grid, per level), ``plots`` (PNG, on demand).
"""

from .levels import LevelComparison, compare_levels
from .map import AccuracyMap, LevelAccuracy, accuracy_map, accuracy_poses, measure_pose, pose_error, twin_levels

__all__ = ["LevelComparison", "compare_levels", "AccuracyMap", "LevelAccuracy", "accuracy_map", "accuracy_poses",
           "measure_pose", "pose_error", "twin_levels"]
