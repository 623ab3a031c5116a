"""Accuracy of the compensation levels: the model's comparison of levels.

Modules: ``levels`` (the pose error each transmission level leaves, from the model).
"""

from .levels import LevelComparison, compare_levels

__all__ = ["LevelComparison", "compare_levels"]
