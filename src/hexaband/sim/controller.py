"""SimController: the digital twin behind the Controller API (``hexaband.connect("sim")``).

It owns the engine's arrays, plans PTP motion with ruckig, plugs CONNECT formulas into axes, injects
faults and records data; simulated time runs as fast as it can unless ``realtime`` is set.

The API is split by concern into base classes, each in its own module beside this one: motion
(:mod:`.motion_api`), stops and faults (:mod:`.safety_api`), data collection (:mod:`.recording_api`),
controller variables and CONNECT (:mod:`.variables_api`) and program buffers (:mod:`.programs.api`).
This module keeps what they share: construction, time stepping, enable and disable, the state
snapshot, the terminal and close.
"""

from __future__ import annotations

import time as wallclock
import warnings
from pathlib import Path
from typing import TYPE_CHECKING, Callable, Sequence

import numpy as np
from numpy.typing import NDArray

from ..control.api import ALL_CHANNELS, FAULT_KINDS as FAULT_KIND_NAMES, Capabilities
from ..control.codes import error_of
from ..control.recording import Recording
from ..control.state import ControllerState
from ..errors import InputError, UnreachablePoseError
from ..robot import Robot
from ..robot.kernels import AUX_SIZE
from ..robot.reachability import static_band_forces
from ..control import codes as B
from . import engine as E
from .motion_api import MotionAPI
from .plan_cache import PlanCache
from .plant import GEO_CORE, GEO_THICK, initial_body
from ..units import counts_from_lengths, pose_from_user, user_from_pose
from .programs.api import ProgramAPI
from .recording_api import RecordingAPI
from .refusal import ControllerError
from .safety_api import SafetyAPI
from .settings import CHUNK_CYCLES, FAST_CHUNK_CYCLES, ROTATION_PROFILE, TRANSLATION_PROFILE
from .sides import Belief, Machine
from .tables import MotionTables
from .thermal import Temperature
from .variables_api import VariablesAPI

if TYPE_CHECKING:
    from .programs import ProgramManager

__all__ = ["SimController", "ControllerError"]


def _plant_robot(robot: Robot, plant: Robot | str | Path | None) -> Robot:
    """The machine as built: ``robot`` itself, a Robot, or a robot file loaded; its bands must drive
    the same controller axes."""
    if plant is None or plant is robot:
        return robot
    if isinstance(plant, (str, Path)):
        from ..robot import load_robot

        plant = load_robot(plant)
    if not isinstance(plant, Robot):
        raise InputError(f"plant {plant!r}: give a Robot or a robot file's path")
    if not np.array_equal(plant.axes, robot.axes):
        raise InputError(f"plant {plant.source!r}: its bands drive axes {plant.axes.tolist()}, the robot file's "
                         f"{robot.axes.tolist()}; an as-built machine keeps its wiring")
    return plant


CAPABILITIES = Capabilities(backend="sim", channels=ALL_CHANNELS, max_channels=None,
                            fault_injection=FAULT_KIND_NAMES, band_forces=True, true_pose=True,
                            planned_duration=True, simulated_time=True, motion_tables=True, index_pulses=True)


class SimController(MotionAPI, SafetyAPI, RecordingAPI, VariablesAPI, ProgramAPI):
    """The digital twin: a SPiiPlus-style controller driving a dynamic model of the robot.

    Parameters
    ----------
    robot : Robot
    realtime : bool
        Pace simulated time to the wall clock.
    servo_rate : float, optional
        Hz; default the robot file's ``[controller] servo_rate``.
    cycle_time : float, optional
        s; default the robot file's ``[controller] cycle_time``.
    compensation : str, optional
        Transmission level of the built-in CONNECT (and of the feedback pose): ``ideal``,
        ``winding``, ``full``, ``elastic`` (full, with each band's stretch under the static tensions
        of the pose wound in) or ``thermal`` (elastic on the bands and drums expanded to the
        temperature channel's reading); default the robot file's ``[controller] compensation``, else
        ``full`` (``compensation_levels``). A level other than the one the file was calibrated for warns.
    plant : Robot or path, optional
        The machine as built: mechanics, bands, drums, friction, encoders and displacement sensors
        (``state().pose_true``) come from it, everything the controller knows from ``robot``; the two
        meet only in encoder counts and sensor channels. Default ``robot`` (a twin that is its file).
    temperature : float, callable or path, optional
        The plant's temperature, °C: a number, a function of controller time (s) or a CSV schedule
        (``time_s,temperature_c``); default the plant file's reference temperature. The controller
        reads it from its temperature channel (``state().temperature``).
    """

    compensation_levels: tuple[str, ...] = tuple(E.COMPENSATION)

    def __init__(self, robot: Robot, realtime: bool = False, servo_rate: float | None = None,
                 cycle_time: float | None = None, compensation: str | None = None,
                 plant: Robot | str | Path | None = None, temperature: Temperature | None = None):
        fitted = robot.config.controller.compensation
        if compensation is None:
            compensation = fitted or E.DEFAULT_COMPENSATION
        if compensation not in E.COMPENSATION:
            raise InputError(f"compensation {compensation!r} not known; allowed: {', '.join(E.COMPENSATION)}")
        if fitted is not None and compensation != fitted:
            warnings.warn(f"robot file {robot.source or robot.config.name!r} was calibrated for the {fitted} level; "
                          f"running it at {compensation} leaves the error its fit did not see", stacklevel=2)
        self.compensation = compensation
        self.robot = robot
        self.machine = Machine(_plant_robot(robot, plant), temperature)
        self.belief = Belief(robot, compensation, self.machine.temperature_at(0.0), self.machine)
        self.drive = self.belief.drive
        self.realtime = realtime
        cfg = robot.config.controller
        self.cycle_time = float(cycle_time or cfg.cycle_time)
        self.servo_rate = float(servo_rate or cfg.servo_rate)
        ticks = self.cycle_time * self.servo_rate
        if abs(ticks - round(ticks)) > 1e-9 or round(ticks) < 1:
            raise InputError(f"cycle_time {self.cycle_time} s × servo_rate {self.servo_rate} Hz = {ticks:g} ticks; "
                             "it must be a whole number ≥ 1")
        self._thermal_time = 0.0
        self._formulas: dict[int, Callable[[NDArray[np.float64]], float]] = {}
        self._depends: dict[int, list[int]] = {}
        self.connect_errors: dict[int, str] = {}
        self._path: dict | None = None     # a PATH being collected: axes, cycles per point, points
        self._programs: ProgramManager | None = None
        self._recordings: list[Recording] = []
        self._homed = False
        self._homing = False
        self._settings: dict[tuple[str, int], float] = {}
        self._last_feedback = robot.home_pose.copy()
        self._feedback_solved = True
        self._plans = PlanCache()
        self._build_arrays(int(round(ticks)))

    # ----- set-up -------------------------------------------------------------------------------
    def _build_arrays(self, ticks: int) -> None:
        robot, drive, machine = self.robot, self.drive, self.machine
        plant = machine.robot
        self.axr = np.zeros((8, E.AXR_SIZE))
        self.axi = np.zeros((8, E.AXI_SIZE), dtype=np.int64)
        self.axi[:, E.MOTOR] = -1
        self.axi[:, E.FMASK] = -1   # every fault enabled
        self.axi[:, E.FDEF] = -1    # every fault's default response on
        self.pose_axes = np.array(B.POSE_AXES, dtype=np.int64)
        for k, a in enumerate(B.POSE_AXES):
            profile = TRANSLATION_PROFILE if k < 3 else ROTATION_PROFILE
            for name, value in profile.items():
                self.axr[a, getattr(E, name)] = value
        for a in (3, 7):
            for name, value in TRANSLATION_PROFILE.items():
                self.axr[a, getattr(E, name)] = value
        home_user = user_from_pose(robot.home_pose)
        self.axr[self.pose_axes, E.APOS] = home_user
        self.tables = np.zeros((8, 3, 2))
        self.mot = np.zeros((6, E.MOT_SIZE))
        tx = robot.transmission("full")
        # The platform hangs at the home pose of the machine as built, at the plant's temperature.
        warm = plant.at_temperature(machine.temperature_at(0.0))
        state = warm.transmission("full").bands(plant.home_pose)
        for i in range(6):
            a = int(robot.axes[i])
            self.axi[a, E.MOTOR] = i
            self.axi[a, E.CONNECT_MODE] = E.CONNECT_TRANSMISSION
            lo, hi = robot.free_length_limits[i] * 1e3
            self.axr[a, E.SLLIMIT], self.axr[a, E.SRLIMIT] = lo, hi
            # Limit switches sit 10 mm beyond the software limits (a setting of the twin).
            self.axr[a, E.LEFT_SWITCH], self.axr[a, E.RIGHT_SWITCH] = lo - 10.0, hi + 10.0
            self.axr[a, E.CERRV] = robot.config.bands[i].critical_position_error * 1e3
            self.axr[a, E.TARGRAD] = 0.02
        m = self.mot
        m[:, E.KP], m[:, E.KV] = drive.position_gain, drive.velocity_gain
        m[:, E.KI], m[:, E.KA] = drive.velocity_integrator, drive.acceleration_feedforward
        m[:, E.TORQUE_LIMIT] = drive.torque_limit
        m[:, E.MPC], m[:, E.ZERO], m[:, E.DIRECTION] = tx.metres_per_count, robot.zero_offset, robot.direction
        m[:, E.MREF], m[:, E.RNOM] = robot.motor_reference, robot.nominal_radius
        m[:, E.FORCE_MIN], m[:, E.FORCE_MAX] = robot.force_limits[:, 0], robot.force_limits[:, 1]
        # The platform starts at home, at rest and in equilibrium: each drum wound past taut by the
        # stretch that carries the static tension. Brakes hold the drums.
        f0 = static_band_forces(plant, plant.home_pose, state.direction, state.joint)
        slope = state.radius + warm.thickness * state.wrap_angle / (2 * np.pi)
        self.theta = state.drum_angle + f0 * state.free_length / machine.drive.band_stiffness_ea / slope
        self.theta_dot = np.zeros(6)
        self.brake = np.ones(6, dtype=np.bool_)
        self.body = initial_body(plant, plant.home_pose)
        # Counts from the plant's encoders, read with the controller's count scale.
        counts = machine.counts(self.theta)
        fpos_q = robot.zero_offset + robot.direction * counts * tx.metres_per_count
        m[:, E.FPOS_PREV] = fpos_q
        m[:, E.EST_POS] = fpos_q
        motor_axes = robot.axes
        self.axr[motor_axes, E.FPOS] = fpos_q * 1e3
        self.axr[motor_axes, E.RPOS] = state.motor_length * 1e3
        m[:, E.REF_PREV] = state.motor_length
        self.glob = np.zeros(E.GLOB_SIZE)
        self.glob[E.CYCLE], self.glob[E.TICKS] = self.cycle_time, ticks
        # Observer bandwidth ω_o (rad/s), critically damped: gains 2ω_o and ω_o².
        self.glob[E.VEL_ALPHA] = 2 * np.pi * robot.config.controller.velocity_filter
        self.glob[E.MODEL_FF] = float(robot.config.controller.model_feedforward)
        self.sensors = np.zeros(E.SENSOR_SIZE)
        self.sensors[E.SENSOR_FORCE:E.SENSOR_FORCE + 6] = f0
        self.sensors[E.SENSOR_POSE:E.SENSOR_POSE + 6] = plant.home_pose
        self.dc_spec = np.zeros((1, 3), dtype=np.int64)
        self.dc_buf = np.zeros((1, 1))
        self._work = E.new_work()
        self._follow_temperature()
        self.glob[E.LEVEL] = E.COMPENSATION[self.compensation]
        references = self.motor_references(robot.home_pose)
        self.axr[motor_axes, E.RPOS] = references * 1e3
        m[:, E.REF_PREV] = references

    # ----- temperature --------------------------------------------------------------------------
    def _follow_temperature(self) -> None:
        """The plant's geometry at its temperature now and the temperature channel one step on; at the
        ``thermal`` level also the model's geometry at the channel's reading (between engine calls:
        a temperature changes over seconds, a call spans at most one)."""
        now = self.time
        true = self.machine.temperature_at(now)
        self.sensors[E.SENSOR_TEMPERATURE] = self.belief.channel.update(true, now - self._thermal_time)
        self._thermal_time = now
        if self.machine.warm_to(true):
            self._work.lin[:] = np.nan          # the plant's bands are solved afresh on the new geometry
        if self.belief.follow():
            self._work.conn_pose[:] = np.nan    # CONNECT solves again on the new geometry

    @property
    def plant(self) -> Robot:
        """The robot file of the machine as built (``robot`` unless the twin was given another)."""
        return self.machine.robot

    @property
    def temperature(self) -> float:
        """°C, the plant's true temperature now (the twin's; the controller reads ``state().temperature``)."""
        return self.machine.temperature_at(self.time)

    @property
    def capabilities(self) -> Capabilities:
        """The twin measures every channel and band force, knows the true pose, injects faults."""
        return CAPABILITIES

    # ----- time ---------------------------------------------------------------------------------
    @property
    def time(self) -> float:
        """Simulated controller time, s."""
        return float(self.glob[E.TIME])

    def _run(self, cycles: int, until_idle: bool = False) -> None:
        """Run the engine for up to ``cycles`` cycles (fewer if until_idle and all is still)."""
        remaining = cycles
        while remaining > 0:
            per_cycle = bool(self._formulas) or (self._programs is not None and self._programs.active)
            chunk = 1 if per_cycle else min(remaining, CHUNK_CYCLES if self.realtime else FAST_CHUNK_CYCLES)
            if per_cycle:
                # Each cycle: motion profiles → program buffers (one line each) → CONNECT formulas →
                # servo. The formulas thus see this cycle's APOS and what a BLOCK computed from it.
                E.advance_profiles(self.axr, self.axi, self.tables, self.glob)
                if self._programs is not None:
                    self._programs.cycle()
                self._evaluate_formulas()
            started = wallclock.perf_counter()
            done = E.run_cycles(chunk, until_idle, per_cycle, self.axr, self.axi, self.tables, self.mot,
                                self.glob, self.theta, self.theta_dot, self.brake, self.body, self.machine.geo,
                                self.pose_axes, self.machine.record, self._work, self.sensors, self.dc_spec,
                                self.dc_buf, self.belief.geo, self.belief.record)
            remaining -= done
            self._follow_temperature()
            self._after_chunk()
            if self.realtime:
                lag = done * self.cycle_time - (wallclock.perf_counter() - started)
                if lag > 0:
                    wallclock.sleep(lag)
            if until_idle and not self.moving:
                break

    def sleep(self, seconds: float) -> None:
        """Let the twin run for ``seconds`` of simulated time."""
        if not np.isfinite(seconds) or seconds < 0:
            raise InputError(f"sleep: {seconds} s; give a finite time ≥ 0")
        self._run(int(round(seconds / self.cycle_time)))

    def wait(self, timeout: float = 60.0) -> None:
        """Run until no axis moves (or ``timeout`` s of simulated time pass)."""
        cycles = int(round(timeout / self.cycle_time))
        start = self.glob[E.TIME]
        while self.moving and (self.glob[E.TIME] - start) < timeout - 1e-12:
            self._run(cycles - int(round((self.glob[E.TIME] - start) / self.cycle_time)), until_idle=True)

    @property
    def moving(self) -> bool:
        """True while any axis runs a motion profile or a stop."""
        return bool(self.glob[E.STOPPING] != 0.0 or self.axi[:, E.ACTIVE].any())

    # ----- enable / disable ---------------------------------------------------------------------
    def _motor_axes(self) -> NDArray[np.int64]:
        return self.robot.axes

    def enable(self, axes: Sequence[int] | None = None) -> None:
        """Enable motors (default all six) and release their brakes.

        The drives take over the load they find: each velocity integrator starts at the torque that
        holds the band's present tension, so releasing the brakes does not drop the platform. Enabling
        never steps a reference: each motor's reference starts at its feedback, and what CONNECT
        commands differently (an as-built plant against its robot file, a motor enabled after the
        others) is ramped in at ``engine.ENABLE_RAMP_RATE``. Refused, with the reason, where no ramp
        exists: the counts have no pose in the robot file's band model.

        Parameters
        ----------
        axes : sequence of int, optional
            Controller axes whose motors to enable (ACSPL+ ``ENABLE``); axes without a motor are
            ignored, as the controller ignores axes without a drive.
        """
        self._refuse_if_faulted("enable")
        motors = self._motors_of(axes)
        if self.moving and not np.all(self.enabled[motors]):
            raise ControllerError(B.MOTION_IN_PROGRESS, "enable refused: motion in progress")
        fresh = motors[~self.enabled[motors]]
        if len(fresh) == 0:
            return
        if not np.any(self.enabled):
            self._sync_references()
        self._ramp_in(fresh)
        # The drive's current loop takes over what holds the drum (the plant's winding radius).
        geo = self.machine.geo
        radius = geo[:, GEO_CORE] + geo[:, GEO_THICK] * self.theta / (2 * np.pi)
        holding = -self.sensors[E.SENSOR_FORCE:E.SENSOR_FORCE + 6] * radius / self.machine.drive.belt
        # With model feed-forward the feed-forward carries the load; otherwise the integrator does.
        m = self.mot
        m[fresh, E.INTEG] = 0.0 if self.glob[E.MODEL_FF] else holding[fresh] / self.drive.velocity_gain
        m[fresh, E.TORQUE_FF] = holding[fresh] if self.glob[E.MODEL_FF] else 0.0
        self._work.ff_rates[:] = np.nan    # the next cycle solves the feed-forward afresh
        m[fresh, E.VFILT] = 0.0
        m[fresh, E.EST_POS] = m[fresh, E.FPOS_PREV]
        self.axi[self.robot.axes[fresh], E.MST] |= B.MST_ENABLE

    def disable(self, axes: Sequence[int] | None = None, force: bool = False) -> None:
        """Disable motors (default all six); their brakes hold the drums.

        A band robot cannot simply let go in motion: with the drives off and the drums braked at once
        the moving platform swings on its bands, which go slack and snap taut again. So during motion
        the robot first stops as one along its path, the stop planned inside the band force limits
        (as a fault stops it: KDEC and the tension bound of ``engine._start_stop``), the drives hold
        until every motor stands still (|FVEL| ≤ ``engine.STANDSTILL_VEL`` or ``engine.SETTLE_MAX``),
        and only then are the motors disabled. At rest the motors are disabled at once.

        Parameters
        ----------
        axes : sequence of int, optional
            Controller axes whose motors to disable.
        force : bool
            True: disable at once, motion or not, as the controller's ``DISABLE`` does (ACSPL+
            programs and the text protocol); a band that goes slack latches BAND_SLACK.
        """
        motors = self._motors_of(axes)
        if not force and self.moving and np.any(self.enabled):
            self._stop(E.STOP_KILL)
            self.wait()
            self._settle()
        self.axi[:, E.ACTIVE] = 0
        self.glob[E.STOPPING] = 0.0
        self.axi[:, E.MST] &= ~(B.MST_MOVE | B.MST_ACC)
        self.axi[self.robot.axes[motors], E.MST] &= ~B.MST_ENABLE

    def _settle(self) -> None:
        """Hold position until every enabled motor stands still, at most ``engine.SETTLE_MAX`` s."""
        end = self.time + E.SETTLE_MAX
        while self.time < end - 1e-12 and np.any(self.enabled):
            if np.all(np.abs(self.axr[self.robot.axes, E.FVEL]) <= E.STANDSTILL_VEL):
                return
            self._run(1)

    def _motors_of(self, axes: Sequence[int] | None) -> NDArray[np.int64]:
        """Band indices (0..5) of the motors on the given controller axes (all six for None)."""
        if axes is None:
            return np.arange(6)
        checked = [self._axis_number(a, "axis") for a in axes]
        return np.array(sorted({int(self.axi[a, E.MOTOR]) for a in checked if self.axi[a, E.MOTOR] >= 0}),
                        dtype=np.int64)

    @staticmethod
    def _axis_number(axis: int | str, what: str) -> int:
        """0..7 from an axis number or letter; InputError otherwise."""
        if isinstance(axis, str):
            if len(axis) != 1 or axis.upper() not in B.AXIS_LETTERS:
                raise InputError(f"{what} {axis!r}: give 0..7 or one of {B.AXIS_LETTERS}")
            return B.AXIS_LETTERS.index(axis.upper())
        if isinstance(axis, bool) or not isinstance(axis, (int, float, np.integer, np.floating)) \
                or not float(axis).is_integer() or not 0 <= int(axis) <= 7:
            raise InputError(f"{what} {axis!r}: give 0..7 or one of {B.AXIS_LETTERS}")
        return int(axis)

    @property
    def enabled(self) -> NDArray[np.bool_]:
        """Per band: motor enabled."""
        return (self.axi[self._motor_axes(), E.MST] & B.MST_ENABLE) != 0

    def _ramp_in(self, fresh: NDArray[np.int64]) -> None:
        """Start each fresh motor's reference at its feedback: a connected motor's CONNECT value ramps in
        (``engine.RAMP``); a motor following its own APOS (#DEFCON) starts there, as on enabling an axis."""
        axes = self.robot.axes[fresh]
        fpos = self.mot[fresh, E.FPOS_PREV]
        connected = self.axi[axes, E.CONNECT_MODE] != E.CONNECT_NONE
        model = self.axr[axes, E.RPOS] * 1e-3 - self.mot[fresh, E.RAMP]
        self.mot[fresh, E.RAMP] = np.where(connected, fpos - model, 0.0)
        self.axr[axes[~connected], E.APOS] = fpos[~connected] * 1e3
        self.axr[axes, E.RPOS] = fpos * 1e3
        self.mot[fresh, E.REF_PREV] = fpos
        self.mot[fresh, E.VFF_PREV] = 0.0

    def _sync_references(self) -> None:
        """Set APOS of the pose axes to the feedback pose so that enabling makes no jump.

        Raises ControllerError when the counts have no pose in the robot file's model (forward
        kinematics does not converge from the last pose nor from home): then no ramp exists.
        """
        fb = self._feedback_pose()
        if not self._feedback_solved:
            self._last_feedback = self.robot.home_pose.copy()
            fb = self._feedback_pose()
        if not self._feedback_solved:
            raise ControllerError(B.COMMAND_REFUSED, "enable refused: the encoder counts have no pose in the "
                                  "robot file's band model (forward kinematics does not converge), so no ramp "
                                  "from the feedback to a commanded pose exists; check the robot file against "
                                  "the machine")
        self.axr[self.pose_axes, E.APOS] = user_from_pose(fb)
        self.axi[:, E.ACTIVE] = 0
        motor_lengths = self.motor_references(fb)
        self.mot[:, E.REF_PREV] = motor_lengths
        self.mot[:, E.VFF_PREV] = 0.0
        self.axr[self._motor_axes(), E.RPOS] = motor_lengths * 1e3
        # A motor axis with #DEFCON set follows its own APOS: it starts on its motor length.
        defcon = [int(a) for a in self._motor_axes() if self.axi[a, E.CONNECT_MODE] == E.CONNECT_NONE]
        self.axr[defcon, E.APOS] = self.axr[defcon, E.RPOS]

    # ----- state --------------------------------------------------------------------------------
    def motor_references(self, pose: NDArray[np.float64]) -> NDArray[np.float64]:
        """Motor lengths (m) the built-in CONNECT commands at a pose (m, rad), at the compensation level.

        The engine's own band model (``engine.band_lengths``), so what the cycle commands and what
        the Python side expects agree to the last bit.
        """
        values = np.empty(6)
        aux = np.full((6, AUX_SIZE), np.nan)
        if not E.band_lengths(np.asarray(pose, dtype=np.float64), self.belief.geo, int(self.glob[E.LEVEL]), self.belief.record,
                              np.empty((3, 3)), values, aux):
            raise UnreachablePoseError(f"pose {np.asarray(pose).tolist()}: the band model has no solution",
                                       ["geometry"])
        return values

    def _feedback_pose(self) -> NDArray[np.float64]:
        """Forward kinematics of the encoders at the compensation level, with the robot file's model (at
        the temperature channel's reading for ``thermal``)."""
        counts = self._counts()
        result = self.belief.robot_now().transmission(self.belief.transmission_level).pose_from_counts(
            counts, guess=self._last_feedback)
        self._feedback_solved = bool(result.converged)
        if result.converged:
            self._last_feedback = result.pose
        return self._last_feedback

    def _counts(self) -> NDArray[np.int64]:
        r = self.robot
        fpos = self.axr[r.axes, E.FPOS] * 1e-3
        return counts_from_lengths(fpos, r.zero_offset, r.direction, self.mot[:, E.MPC])

    def state(self) -> ControllerState:
        """A snapshot: commanded and feedback pose, motor lengths and counts, band forces, faults."""
        axes = self.robot.axes
        feedback = self._feedback_pose()
        return ControllerState(
            time=self.time,
            pose_command=pose_from_user(self.axr[self.pose_axes, E.APOS]),
            pose_feedback=feedback.copy(),
            motor_lengths_command=self.axr[axes, E.RPOS] * 1e-3,
            motor_lengths_feedback=self.axr[axes, E.FPOS] * 1e-3,
            following_error=self.axr[axes, E.PE] * 1e-3,
            motor_counts=self._counts(),
            band_lengths=self.robot.transmission("full").bands(feedback).free_length,
            band_force=self.sensors[E.SENSOR_FORCE:E.SENSOR_FORCE + 6].copy(),
            enabled=self.enabled,
            moving=self.moving,
            faults=self.faults,
            pose_true=self.sensors[E.SENSOR_POSE:E.SENSOR_POSE + 6].copy(),
            temperature=float(self.sensors[E.SENSOR_TEMPERATURE]),
        )

    @property
    def motion_tables(self) -> MotionTables:
        """The motion tables the engine plays, by name (``Capabilities.motion_tables``)."""
        return MotionTables(self)

    def accelerometer(self) -> NDArray[np.float64]:
        """The platform accelerometer's specific force (3,), m/s², platform frame."""
        return self.sensors[E.SENSOR_ACCEL:E.SENSOR_ACCEL + 3].copy()

    def close(self, disable: bool = True) -> None:
        """Stop recordings, and motion and motors unless ``disable`` is False (the twin holds no other
        resources)."""
        for recording in list(self._recordings):
            recording.stop()
        if disable:
            self.disable()

    # ----- terminal -----------------------------------------------------------------------------
    def terminal(self, line: str) -> str:
        """One ACSPL+ line as a terminal sends it: ``?expr`` gives the value's text, a command gives
        "" once done (``PTP/e`` after its axes stop), an error gives ``?NNNN``."""
        from ..control.vocabulary import answer

        try:
            reply = answer(self, line)
        except Exception as exc:      # noqa: BLE001 - every failure of a terminal line is a ?NNNN reply
            return f"?{error_of(exc)[0]}"
        for axis in reply.wait_axes:
            while self.axis_moving(axis):
                self._run(1)
        return reply.text

    def __enter__(self) -> "SimController":
        return self

    def __exit__(self, *exc) -> None:
        self.close()
