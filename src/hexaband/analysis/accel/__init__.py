"""The safe acceleration range: force limits, residual vibration of an S-curve move, the twin's confirmation.

Modules: ``profile`` (the jerk-limited S-curve), ``dynamics`` (platform modes and acceleration gain),
``vibration`` (residual amplitude of a move), ``range`` (the model search), ``twin`` (its confirmation on
the twin), ``plots`` (PNG figures, imported on demand: matplotlib).
"""

from .dynamics import PlatformModes, acceleration_gain, platform_modes
from .profile import SCurve, scurve, scurve_samples
from .range import (AXES, SHAPER_CHOICES, AccelProblem, AccelRangeResult, AccelSettings, AxisRange, axis_directions,
                    force_limited_acceleration, move_residual, problem_result, safe_acceleration_range)
from .twin import TwinCheck, check_row, twin_residual, verified_acceleration_range
from .vibration import mode_gains, residual_amplitude

__all__ = ["PlatformModes", "acceleration_gain", "platform_modes", "SCurve", "scurve", "scurve_samples", "AXES",
           "SHAPER_CHOICES", "AccelProblem", "AccelRangeResult", "AccelSettings", "AxisRange", "axis_directions",
           "force_limited_acceleration", "move_residual", "problem_result", "safe_acceleration_range", "TwinCheck",
           "check_row", "twin_residual", "verified_acceleration_range", "mode_gains", "residual_amplitude"]
