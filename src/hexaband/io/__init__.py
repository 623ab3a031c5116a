"""Files out of hexaband: plots of recordings (PNG)."""

from .plots import (plot_band_forces, plot_following_errors, plot_motor_positions, plot_pose, plot_pose_error,
                    plot_recording)

__all__ = ["plot_pose", "plot_pose_error", "plot_motor_positions", "plot_band_forces", "plot_following_errors",
           "plot_recording"]
