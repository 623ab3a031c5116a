"""Analyses on the robot model: transmission-model comparison (more to come: workspace, modes, calibration)."""

from .compensation import LevelComparison, compare_levels

__all__ = ["LevelComparison", "compare_levels"]
