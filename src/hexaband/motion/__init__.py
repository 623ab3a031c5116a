"""Trajectories for the controller: pose paths sampled at the controller cycle."""

from .circle import QUINTIC_PEAK_RATE, circle_duration, circle_poses, quintic

__all__ = ["QUINTIC_PEAK_RATE", "circle_duration", "circle_poses", "quintic"]
