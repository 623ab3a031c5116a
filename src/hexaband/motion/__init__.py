"""Motion: jerk-limited pose trajectories checked in band space, paths, input shaping, execution, programs.

``plan_ptp``, ``plan_path`` and ``plan_curve`` return a ``Plan`` sampled at the controller cycle and
checked at every sample after inverse kinematics (band speed and acceleration, motor speed and
torque, band forces under the motion's accelerations, reachability); curves and blended paths are
timed time-optimally under every limit, jerk-limited (``hexaband.motion.timing``), a PTP is ruckig's
line, re-timed where a band limit binds, and a violation left is time-scaled or refused;
``shaper`` / ``residual_vibration`` / ``shape_plan`` shape it; ``execute`` runs it on a controller,
controller-side or host-side. ``jerk_limited`` (``hexaband.motion.profile``) is the one ruckig
wrapper the planner and the twin share; ``quintic`` the rest-to-rest time scaling. Programs of steps
(TOML) are in ``hexaband.motion.program``.
"""

from .execution import MODES, Execution, ExecutionError, execute
from .feasibility import Feasibility, Violation, check_motion
from .limits import BandLimits, PoseLimits
from .pathplan import plan_curve, plan_path
from .paths import Curve, arc, circle, line, pivot_rotation
from .plan import InfeasibleMotionError, Plan, Samples, require_feasible_poses, shape_plan
from .profile import QUINTIC_PEAK_RATE, jerk_limited, quintic
from .ptp import plan_pose_ptp, plan_ptp, plan_ptp_lasting
from .shaping import SHAPER_KINDS, apply_shaper, residual_vibration, shaper, shaper_duration

__all__ = ["QUINTIC_PEAK_RATE", "quintic", "jerk_limited",
           "shaper", "residual_vibration", "apply_shaper", "shaper_duration", "SHAPER_KINDS",
           "PoseLimits", "BandLimits", "Violation", "Feasibility", "check_motion",
           "Plan", "Samples", "InfeasibleMotionError", "require_feasible_poses", "plan_ptp", "plan_pose_ptp",
           "plan_ptp_lasting", "plan_path", "plan_curve",
           "shape_plan",
           "Curve", "line", "arc", "circle", "pivot_rotation",
           "MODES", "Execution", "ExecutionError", "execute"]
