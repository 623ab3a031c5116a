"""The planner's result (``Plan``), its refusal error, and the check-then-scale loop shared by all planners.

A planner is a function ``generate(scale) -> Samples`` that samples the motion with its pose limits
scaled by ``scale`` (velocity·s, acceleration·s², jerk·s³, i.e. the same path 1/s times slower).
``resolve`` runs it at scale 1, checks the samples (``check_motion``) and, on a violation, either
refuses (``on_violation="refuse"``) or re-plans at the largest scale that passes (``"scale"``).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable, Literal

import numpy as np
from numpy.typing import NDArray

from ..errors import InputError, UnreachablePoseError
from ..robot import Robot
from .feasibility import Feasibility, Violation, check_motion
from .limits import BandLimits, PoseLimits

__all__ = ["Samples", "Plan", "InfeasibleMotionError", "resolve", "require_feasible_poses", "stream_feasibility",
           "require_feasible", "shape_plan", "OnViolation",
           "ON_VIOLATION", "STREAM_FORCE_MARGIN"]

OnViolation = Literal["scale", "refuse"]
ON_VIOLATION = ("scale", "refuse")
_RETRIES = 8
STREAM_FORCE_MARGIN = 0.0   # N kept inside [f_min, f_max] by a stream's check (see require_feasible_poses)


class InfeasibleMotionError(UnreachablePoseError):
    """A planned motion breaks a limit; ``violations`` says which, where, when and by how much."""

    def __init__(self, message: str, violations: tuple[Violation, ...]):
        self.violations = tuple(violations)
        super().__init__(message, [str(v) for v in self.violations])


@dataclass(frozen=True)
class Samples:
    """A pose trajectory sampled every controller cycle: times (n,) s; poses (n, 6) m, rad; rates (n, 6)
    m/s, rad/s; accelerations (n, 6) m/s², rad/s². ``motion.profile.jerk_limited`` also returns any k
    coordinates (n, k) in their own units in the same record."""

    times: NDArray[np.float64]
    poses: NDArray[np.float64]
    rates: NDArray[np.float64]
    accelerations: NDArray[np.float64]

    @classmethod
    def from_poses(cls, poses: NDArray[np.float64], cycle_time: float) -> "Samples":
        """Samples of poses every ``cycle_time`` s, rates and accelerations by central differences."""
        poses = np.asarray(poses, dtype=np.float64)
        times = np.arange(len(poses)) * cycle_time
        rates = np.gradient(poses, cycle_time, axis=0)
        return cls(times, poses, rates, np.gradient(rates, cycle_time, axis=0))

    def then(self, other: "Samples") -> "Samples":
        """This trajectory followed by ``other`` (whose first sample repeats this one's last)."""
        shift = self.times[-1] - other.times[0]
        return Samples(np.concatenate([self.times, other.times[1:] + shift]),
                       np.vstack([self.poses, other.poses[1:]]), np.vstack([self.rates, other.rates[1:]]),
                       np.vstack([self.accelerations, other.accelerations[1:]]))


@dataclass(frozen=True)
class Plan:
    """A checked pose trajectory, ready to run.

    Attributes
    ----------
    kind : str
        ``ptp``, ``path``, ``curve`` or ``shaped``.
    times : ndarray (n,)
        s from the start, one sample per controller cycle.
    poses : ndarray (n, 6)
        m, rad; ``poses[0]`` is the start, ``poses[-1]`` the end.
    rates, accelerations : ndarray (n, 6)
        m/s, rad/s and m/s², rad/s².
    ok : bool
        True: every sample passes every check; False: refused (see ``violations``).
    violations : tuple of Violation
        Why it was refused (empty when ok); for a scaled plan none remain.
    scale : float
        Time scaling applied to the asked limits (1: as asked; 0.5: twice as slow).
    cycle_time : float
        s between samples.
    limits : PoseLimits or None
        The pose limits asked for (before scaling); None for ``plan_pose_ptp`` (per-coordinate limits
        that hold by construction).
    feasibility : Feasibility
        The check of the returned samples (band speeds, torques, forces per sample).
    """

    kind: str
    times: NDArray[np.float64]
    poses: NDArray[np.float64]
    rates: NDArray[np.float64]
    accelerations: NDArray[np.float64]
    ok: bool
    violations: tuple[Violation, ...]
    scale: float
    cycle_time: float
    limits: PoseLimits | None
    feasibility: Feasibility = field(repr=False)

    @property
    def duration(self) -> float:
        """s."""
        return float(self.times[-1] - self.times[0])

    @property
    def start(self) -> NDArray[np.float64]:
        return self.poses[0]

    @property
    def end(self) -> NDArray[np.float64]:
        return self.poses[-1]

    def require(self, what: str = "motion") -> "Plan":
        """Return the plan if ok, else raise InfeasibleMotionError naming each violation."""
        if not self.ok:
            raise InfeasibleMotionError(f"{what} refused: {len(self.violations)} limit(s) broken", self.violations)
        return self


def check_on_violation(on_violation: str) -> None:
    if on_violation not in ON_VIOLATION:
        raise InputError(f"on_violation: {on_violation!r}; allowed: {', '.join(ON_VIOLATION)}")


def resolve(kind: str, robot: Robot, generate: Callable[[float], Samples], cycle_time: float,
            limits: PoseLimits | None, band_limits: BandLimits | None, on_violation: str,
            reachability: bool = True) -> Plan:
    """Sample, check and (if asked) time-scale a motion; see the module docstring. ``reachability``
    as for ``check_motion``."""
    check_on_violation(on_violation)
    band_limits = band_limits or BandLimits.from_robot(robot)

    def attempt(scale: float) -> tuple[Samples, Feasibility]:
        samples = generate(scale)
        return samples, check_motion(robot, samples.times, samples.poses, samples.rates, samples.accelerations,
                                     limits, band_limits, reachability=reachability)

    def plan(samples: Samples, feasibility: Feasibility, scale: float) -> Plan:
        return Plan(kind, samples.times, samples.poses, samples.rates, samples.accelerations, feasibility.ok,
                    feasibility.violations, scale, cycle_time, limits, feasibility)

    samples, feasibility = attempt(1.0)
    if feasibility.ok or on_violation == "refuse" or feasibility.max_scale <= 0:
        return plan(samples, feasibility, 1.0)
    first = (samples, feasibility)
    scale = feasibility.max_scale * 0.999
    for _ in range(_RETRIES):
        samples, checked = attempt(scale)
        if checked.ok:
            return plan(samples, checked, scale)
        # Sampling at another rate moves the peaks a little: step down by what the new check says.
        scale *= min(0.98, checked.max_scale if checked.max_scale > 0 else 0.98)
    return plan(*first, 1.0)


def stream_feasibility(robot: Robot, poses: NDArray[np.float64], cycle_time: float,
                       band_limits: BandLimits | None = None, reachability: bool = True,
                       evaluation: tuple[NDArray[np.float64], ...] | None = None) -> Feasibility:
    """The check of ``require_feasible_poses`` without the refusal: its Feasibility, whose
    ``reachability`` holds ``robot.check`` of the samples unless ``reachability`` is False."""
    samples = Samples.from_poses(poses, cycle_time)
    return check_motion(robot, samples.times, samples.poses, samples.rates, samples.accelerations, None,
                        band_limits or BandLimits.from_robot(robot, force_margin=STREAM_FORCE_MARGIN),
                        reachability=reachability, evaluation=evaluation)


def require_feasible(feasibility: Feasibility, what: str) -> Feasibility:
    """``feasibility`` if it passed, else InfeasibleMotionError naming each broken limit of ``what``."""
    if not feasibility.ok:
        raise InfeasibleMotionError(f"{what} refused: {len(feasibility.violations)} limit(s) broken",
                                    feasibility.violations)
    return feasibility


def require_feasible_poses(robot: Robot, poses: NDArray[np.float64], cycle_time: float, what: str,
                           band_limits: BandLimits | None = None, reachability: bool = True,
                           evaluation: tuple[NDArray[np.float64], ...] | None = None) -> Feasibility:
    """Check a pose trajectory streamed one sample per cycle, as the servo will see it; refuse it if it fails.

    Rates and accelerations are the central differences of the samples (what the controller's
    feed-forward takes from them), so a stream that jumps or turns sharply shows its real peaks.
    A stream cannot be slowed down without changing what was asked, so a violation is a refusal.
    A stream is its sender's plan: its tensions are held to the robot file's [f_min, f_max] itself
    (``STREAM_FORCE_MARGIN``), not to the planner's ``FORCE_MARGIN``, which is kept for the plans the
    planner and the twin make themselves. The twin follows a checked stream's tensions within about
    0.02 N (measured); a stream planned closer than that to a limit may still latch a tension fault.

    Parameters
    ----------
    robot : Robot
    poses : ndarray (n, 6)
        m and rad, the first sample the present command.
    cycle_time : float
        s between samples.
    what : str
        The command, for the message (``move_along``).
    band_limits : BandLimits, optional
        Default ``BandLimits.from_robot(robot, force_margin=STREAM_FORCE_MARGIN)``.
    reachability : bool
        False: the caller has checked every sample's reachability already (as ``check_motion``).
    evaluation : tuple, optional
        The full band model along the samples, as ``check_motion`` takes it.

    Raises
    ------
    InfeasibleMotionError
        Naming each broken limit with its value, limit and the first time it breaks.
    """
    return require_feasible(stream_feasibility(robot, poses, cycle_time, band_limits, reachability, evaluation), what)


def shape_plan(robot: Robot, plan: Plan, amplitudes: NDArray[np.float64], times_s: NDArray[np.float64],
               band_limits: BandLimits | None = None) -> Plan:
    """A plan's poses convolved with an input shaper (``shaping.shaper``), sampled at the same cycle and
    checked again; ``kind = "shaped"``. Shaping is a convex combination of delayed copies, so pose
    speeds, accelerations and jerks do not grow and a straight line stays on its line; the move is
    the shaper's duration longer.
    """
    from .shaping import apply_shaper

    plan.require("shaping")
    poses = apply_shaper(plan.poses, plan.cycle_time, amplitudes, times_s)
    samples = Samples.from_poses(poses, plan.cycle_time)
    rates, accelerations = samples.rates, samples.accelerations
    rates[[0, -1]] = 0.0
    accelerations[[0, -1]] = 0.0
    feasibility = check_motion(robot, samples.times, poses, rates, accelerations, plan.limits,
                               band_limits or BandLimits.from_robot(robot))
    return Plan("shaped", samples.times, poses, rates, accelerations, feasibility.ok, feasibility.violations,
                plan.scale, plan.cycle_time, plan.limits, feasibility)
