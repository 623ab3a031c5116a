"""Analyses on the robot model and its recordings: transmission-model comparison, tracking figures."""

from .compensation import LevelComparison, compare_levels
from .tracking import TrackingSummary, pose_errors, summarise_recording

__all__ = ["LevelComparison", "compare_levels", "TrackingSummary", "pose_errors", "summarise_recording"]
