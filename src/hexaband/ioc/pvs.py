"""The PV database: six pose positioners with motor-record fields and the platform's PVs beside them.

``<P>X`` … ``<P>C`` are motor records (caproto's ``motor`` record fields) as ophyd's ``EpicsMotor``
uses them: VAL (put: move; with put-callback the put completes when the move is done), RBV and
DRBV (the measured pose), DMOV, MOVN, MSTA, TDIR, LVIO, HLM/LLM (and DHLM/DLLM, the control limits
of VAL: the workspace range), EGU, VELO, VMAX, ACCL, STOP, HOMF/HOMR (the robot's home pose),
TWF/TWR with TWV. The platform: POSE (6 values) with GO, POSE:RBV, DMOV, MOVN, STOP, PIVOT, WORK,
BAND:LEN, BAND:FORCE, FAULT, FAULT:MSG, ENABLE, ESTOP, CLEAR, OVERRIDE, HOMED and MSG.

Every refusal raises the alarm of the positioner's RBV and VAL (SEVR MAJOR, STAT SOFT/WRITE/STATE/
TIMEOUT), writes the reason to ``<P>MSG`` and, for a put to VAL, ends the move at once (DMOV
goes 1 with the alarm set, which ophyd reports as a failed move) with VAL back at the accepted target.
"""

from __future__ import annotations

import asyncio
import sys
import time
from typing import Any

import numpy as np
from caproto import AlarmSeverity, AlarmStatus, ChannelType
from caproto.server import PVGroup, PvpropertyDouble, SubGroup, pvproperty

from .mapping import AXES, UNITS, Refusal, fault_text, msta, settle_error
from .platform import OVERRIDE_RANGE, Platform, Snapshot
from .tracker import MoveTracker, Outcome

__all__ = ["PoseIOC", "Positioner", "POLL_S", "PULSE_S"]

POLL_S = 0.05        # s between polls of the controller
PULSE_S = 0.02       # s a refused move shows DMOV 0 before it ends, so every client sees it start and end
MSG_LENGTH = 1024    # characters <P>MSG and <P>FAULT:MSG hold
PRECISION = 5        # digits after the point: 0.01 µm, 1e-5 deg


def _text_pv(name: str, doc: str) -> pvproperty:
    return pvproperty(name=name, value="", dtype=ChannelType.CHAR, max_length=MSG_LENGTH, read_only=True, doc=doc)


class _Setpoint(PvpropertyDouble):
    """A VAL that reports the workspace range as its control limits (ophyd checks them before a put)
    and leaves enforcing them to its putter, which refuses with the reason in MSG."""

    async def verify_value(self, value: float) -> float | None:
        return await self.putter(self, value)


class Positioner(PVGroup):
    """One pose coordinate as a motor record (mm or deg)."""

    motor = pvproperty(value=0.0, name="", record="motor", dtype=_Setpoint, precision=PRECISION)

    def __init__(self, *args: Any, axis: int, **kwargs: Any):
        super().__init__(*args, **kwargs)
        self.axis = axis

    @property
    def ioc(self) -> "PoseIOC":
        return self.parent

    @motor.putter
    async def motor(self, instance: Any, value: float) -> float:
        return await self.ioc.put_position(self.axis, float(value))

    async def _button(fields: Any, instance: Any, value: int) -> int:
        """STOP, HOMF/HOMR (the robot's home pose) and TWF/TWR (by TWV): a put of 1 runs the command."""
        if value:
            group = fields.parent.group
            commands = {"STOP": group.ioc.stop, "HOMF": group.ioc.home, "HOMR": group.ioc.home,
                        "TWF": lambda: group.tweak(+1), "TWR": lambda: group.tweak(-1)}
            await commands[instance.pvname.rpartition(".")[2]]()
        return 0

    for _field in ("stop", "home_forward", "home_reverse", "tweak_motor_forward", "tweak_motor_reverse"):
        getattr(motor.fields, _field).putter(_button)
    del _field

    @motor.fields.velocity.putter
    async def _velocity(fields: Any, instance: Any, value: float) -> float:
        group = fields.parent.group
        vmax = float(group.ioc.platform.vmax[group.axis])
        if not 0 < value <= vmax:
            await group.ioc.refuse_setting(group.axis, f"{AXES[group.axis]}.VELO {value:g}: give 0 < VELO <= "
                                                       f"VMAX {vmax:g} {UNITS[group.axis]}/s")
        return value

    @motor.fields.seconds_to_velocity.putter
    async def _acceleration_time(fields: Any, instance: Any, value: float) -> float:
        group = fields.parent.group
        if not value > 0:
            await group.ioc.refuse_setting(group.axis, f"{AXES[group.axis]}.ACCL {value:g}: give a time > 0 s")
        return value

    @motor.fields.set_use_switch.putter
    async def _set_use(fields: Any, instance: Any, value: int) -> int:
        if value:
            group = fields.parent.group
            await group.ioc.refuse_setting(group.axis, f"{AXES[group.axis]}.SET: the pose comes from the encoders; "
                                                       "it cannot be redefined")
        return 0

    async def tweak(self, sign: int) -> None:
        fields = self.motor.field_inst
        step = float(fields.tweak_step_size.value)
        await self.motor.write(float(self.ioc.tracker.target[self.axis]) + sign * step)


class PoseIOC(PVGroup):
    """The pose positioners and the platform's PVs for one controller (see the module docstring)."""

    x = SubGroup(Positioner, prefix="X", axis=0)
    y = SubGroup(Positioner, prefix="Y", axis=1)
    z = SubGroup(Positioner, prefix="Z", axis=2)
    a = SubGroup(Positioner, prefix="A", axis=3)
    b = SubGroup(Positioner, prefix="B", axis=4)
    c = SubGroup(Positioner, prefix="C", axis=5)

    pose = pvproperty(name="POSE", value=[0.0] * 6, max_length=6, precision=PRECISION,
                      doc="Coordinated move target [x y z mm, a b c deg] (tool in work frame); GO starts it")
    go = pvproperty(name="GO", value=0, doc="Put 1: move all six positioners to POSE together")
    pose_rbv = pvproperty(name="POSE:RBV", value=[0.0] * 6, max_length=6, precision=PRECISION, read_only=True,
                          doc="Measured pose [x y z mm, a b c deg] (tool in work frame)")
    done = pvproperty(name="DMOV", value=1, read_only=True, doc="1 when no positioner waits for a move")
    moving = pvproperty(name="MOVN", value=0, read_only=True, doc="1 while the platform moves")
    halt = pvproperty(name="STOP", value=0, doc="Put 1: stop the platform (each axis's DEC)")
    pivot = pvproperty(name="PIVOT", value=[0.0] * 3, max_length=3, precision=PRECISION,
                       doc="Pivot point [x y z] in the platform frame, mm")
    work = pvproperty(name="WORK", value=[0.0] * 6, max_length=6, precision=PRECISION,
                      doc="Work frame [x y z mm, a b c deg] in the base frame")
    band_length = pvproperty(name="BAND:LEN", value=[0.0] * 6, max_length=6, precision=4, read_only=True,
                             units="mm", doc="Free band lengths 1..6 at the measured pose, mm")
    band_force = pvproperty(name="BAND:FORCE", value=[0.0] * 6, max_length=6, precision=2, read_only=True,
                            units="N", doc="Measured band tensions 1..6, N (NaN where not measured)")
    fault = pvproperty(name="FAULT", value=0, read_only=True, doc="Number of axes with latched faults")
    fault_msg = _text_pv("FAULT:MSG", "The latched faults: axis, band, FAULT bits, MERR code and text")
    enable = pvproperty(name="ENABLE", value=0, doc="1: the six motors are enabled; put 1/0 to enable/disable")
    estop = pvproperty(name="ESTOP", value=0, doc="Put 1: emergency stop (latched until CLEAR); reads the latch")
    clear = pvproperty(name="CLEAR", value=0, doc="Put 1: clear latched faults whose cause has gone")
    override = pvproperty(name="OVERRIDE", value=100.0, precision=1, units="%",
                          lower_disp_limit=OVERRIDE_RANGE[0], upper_disp_limit=OVERRIDE_RANGE[1],
                          doc="Feed override of the moves started from now on, %")
    homed = pvproperty(name="HOMED", value=0, read_only=True, doc="1 once the controller has homed")
    msg = _text_pv("MSG", "The reason of the last refusal ('' once a move is accepted)")

    def __init__(self, platform: Platform, *args: Any, **kwargs: Any):
        super().__init__(*args, **kwargs)
        self.platform = platform
        self.positioners = (self.x, self.y, self.z, self.a, self.b, self.c)
        self.tracker: MoveTracker | None = None
        self._waiters: dict[int, list[asyncio.Future]] = {i: [] for i in range(6)}
        self._alarm: list[tuple[AlarmStatus, AlarmSeverity]] = [(AlarmStatus.NO_ALARM, AlarmSeverity.NO_ALARM)] * 6
        self._ranges = np.zeros((6, 2))
        self._last: Snapshot | None = None
        self._direction = [True] * 6
        self._comm_lost = False

    # ----- start-up and the poll -----------------------------------------------------------------
    async def start(self) -> None:
        """Read the controller, set the positioners at its commanded pose, then poll it for ever."""
        snap = await asyncio.to_thread(self.platform.snapshot)
        target = self.platform.values(snap.state.pose_command)
        self.tracker = MoveTracker(target)
        for i, pos in enumerate(self.positioners):
            f = pos.motor.field_inst
            await pos.motor.write(float(target[i]), verify_value=False, units=UNITS[i])
            await f.engineering_units.write(UNITS[i])
            await f.max_velocity.write(float(self.platform.vmax[i]))
            await f.velocity.write(float(self.platform.vmax[i]), verify_value=False)
            await f.seconds_to_velocity.write(float(self.platform.vmax[i] / self.platform.amax[i]),
                                              verify_value=False)
            await f.tweak_step_size.write(1.0)
            await f.motor_step_size.write(10.0 ** -PRECISION)
            await f.retry_deadband.write(1e-3 if i < 3 else 1e-4)
        await self._update_ranges(snap.state.pose_command)
        await self._publish(snap)
        while True:
            await asyncio.sleep(POLL_S)
            try:
                await self.poll()
            except Exception as exc:     # noqa: BLE001 - a lost link or a bug must not stop the IOC serving
                await self._lost(exc)

    async def _lost(self, exc: Exception) -> None:
        """A poll failed (the controller went away, or an error): every positioner in COMM alarm, the
        reason in MSG, waiting moves ended; the next poll that works clears the alarm."""
        if self._comm_lost:
            return
        text = f"controller poll failed: {type(exc).__name__}: {' '.join(str(exc).split())}"
        print(text, file=sys.stderr, flush=True)
        await self.msg.write(text[:MSG_LENGTH])
        for i, pos in enumerate(self.positioners):
            self._alarm[i] = (AlarmStatus.COMM, AlarmSeverity.INVALID_ALARM)
            await _set_alarm(pos, *self._alarm[i])
        pending = frozenset(self.tracker.pending)
        if pending:
            self.tracker.active = None
            await self._finish(self.tracker.refused(pending, Refusal(text, "COMM")), None)
        self._comm_lost = True

    async def poll(self) -> None:
        """Read the controller once, publish what changed, end and start moves."""
        snap = await asyncio.to_thread(self.platform.snapshot)
        if self._comm_lost:
            self._comm_lost = False
            self._alarm = [(AlarmStatus.NO_ALARM, AlarmSeverity.NO_ALARM)] * 6
        tracker, state = self.tracker, snap.state
        move = tracker.active
        error = settle_error(self.platform.robot, state.pose_feedback, move.goal) if move is not None else 0.0
        here = self.platform.values(state.pose_command)
        outcome = tracker.update(bool(state.moving), error, fault_text(state), bool(np.all(state.enabled)),
                                 time.monotonic(), here)
        await self._publish(snap)
        if outcome is not None:
            await self._finish(outcome, state.pose_command)
        nxt = tracker.next_move()
        if nxt is not None:
            await self._start(*nxt)

    async def _start(self, values: np.ndarray, axes: frozenset[int]) -> None:
        limits = self.platform.profile(axes, self._field_values("velocity"), self._field_values("seconds_to_velocity"))
        try:
            goal = await asyncio.to_thread(self.platform.move, values, limits)
        except Refusal as refusal:
            await self._finish(self.tracker.refused(axes, refusal), None)
            return
        for i in axes:
            self._direction[i] = bool(values[i] >= self.tracker.target[i])
        self.tracker.started(values, axes, goal)
        await self.msg.write("")
        for i in axes:
            self._alarm[i] = (AlarmStatus.NO_ALARM, AlarmSeverity.NO_ALARM)
            await self.positioners[i].motor.field_inst.limit_violation.write(0)
            await _set_alarm(self.positioners[i], AlarmStatus.NO_ALARM, AlarmSeverity.NO_ALARM)

    async def _finish(self, outcome: Outcome, pose_command: np.ndarray | None) -> None:
        """Positioners whose move ended: alarm and MSG for a refusal, VAL where they stand, DMOV 1."""
        if outcome.refusal is not None:
            await self.msg.write(outcome.refusal.text)
            status = getattr(AlarmStatus, outcome.refusal.status)
            for i in outcome.axes:
                self._alarm[i] = (status, AlarmSeverity.MAJOR_ALARM)
        if outcome.refusal is not None or outcome.retarget:
            for i in outcome.axes:
                pos = self.positioners[i].motor
                await pos.write(float(self.tracker.target[i]), verify_value=False)
        if pose_command is not None and outcome.refusal is None:
            await self._update_ranges(pose_command)   # the new target's limits, before DMOV says done
        if self._last is not None:
            await self._publish(self._last)          # RBV carries the alarm before DMOV says done
        if outcome.refusal is not None:
            await asyncio.sleep(PULSE_S)
        for i in outcome.axes:
            await self.positioners[i].motor.field_inst.done_moving_to_value.write(1)
            for future in self._waiters[i]:
                if not future.done():
                    future.set_result(outcome.refusal)
            self._waiters[i].clear()

    async def _update_ranges(self, pose_command: np.ndarray) -> None:
        ranges = await asyncio.to_thread(self.platform.ranges, self.tracker.target, pose_command)
        self._ranges = ranges
        for i, pos in enumerate(self.positioners):
            lo, hi = (float(v) for v in ranges[i])
            f = pos.motor.field_inst
            await pos.motor.write_metadata(lower_ctrl_limit=lo, upper_ctrl_limit=hi)
            for name, value in (("user_low_limit", lo), ("user_high_limit", hi), ("dial_low_limit", lo),
                                ("dial_high_limit", hi)):
                await getattr(f, name).write(value, verify_value=False)

    def _field_values(self, name: str) -> np.ndarray:
        return np.array([float(getattr(p.motor.field_inst, name).value) for p in self.positioners])

    async def _publish(self, snap: Snapshot) -> None:
        """Write the poll's values; a PV is written only when its value or alarm changed."""
        self._last = snap
        state = snap.state
        values = self.platform.values(state.pose_feedback)
        enabled = bool(np.all(state.enabled))
        faults = fault_text(state)
        tracker = self.tracker
        for i, pos in enumerate(self.positioners):
            f = pos.motor.field_inst
            status, severity = self._alarm[i]
            if faults or snap.estop:
                status, severity = AlarmStatus.STATE, AlarmSeverity.MAJOR_ALARM
            await _set_alarm(pos, status, severity)
            waiting = i in tracker.pending
            moving = waiting and tracker.active is not None and i in tracker.active.axes and bool(state.moving)
            await _put(f.user_readback_value, float(values[i]))
            await _put(f.dial_readback_value, float(values[i]))
            await _put(f.motor_is_moving, int(moving))
            await _put(f.direction_of_travel, int(self._direction[i]))
            await _put(f.motor_status, msta(not waiting, moving, self._direction[i], enabled, snap.homed,
                                            severity != AlarmSeverity.NO_ALARM))
            await _put(f.at_home, int(bool(np.all(np.abs(state.pose_command - self.platform.robot.home_pose) < 1e-9))))
        await _put(self.pose_rbv, [float(v) for v in values])
        await _put(self.done, int(not tracker.pending))
        await _put(self.moving, int(bool(state.moving)))
        await _put(self.band_length, [float(v) for v in np.asarray(state.band_lengths) * 1e3])
        await _put(self.band_force, [float(v) for v in state.band_force])
        await _put(self.fault, len(state.faults), (AlarmStatus.STATE, AlarmSeverity.MAJOR_ALARM) if faults
                   else (AlarmStatus.NO_ALARM, AlarmSeverity.NO_ALARM))
        await _put(self.fault_msg, faults)
        await _put(self.enable, int(enabled))
        await _put(self.estop, int(snap.estop))
        await _put(self.homed, int(snap.homed))

    # ----- puts ----------------------------------------------------------------------------------
    async def put_position(self, axis: int, value: float) -> float:
        """A put to a positioner's VAL: ask for the value and wait until its move is done."""
        pos = self.positioners[axis].motor
        lo, hi = self._ranges[axis]
        old = float(self.tracker.target[axis])
        if not np.isfinite(value) or not lo <= value <= hi:
            await pos.field_inst.limit_violation.write(1)
            await self._refuse_put(axis, old, Refusal(
                f"{AXES[axis]} {value:g} {UNITS[axis]} is outside its workspace range {lo:.4f} .. {hi:.4f} "
                f"{UNITS[axis]} (the other five held at their targets)", "SOFT"))
        await pos.write(value, verify_value=False)
        return await self._ask({axis: value})

    async def _ask(self, values: dict[int, float]) -> Any:
        loop = asyncio.get_running_loop()
        futures = []
        for i in values:
            future = loop.create_future()
            self._waiters[i].append(future)
            futures.append(future)
            await self.positioners[i].motor.field_inst.done_moving_to_value.write(0)
        self.tracker.ask(values)
        await _put(self.done, 0)
        refusals = [r for r in await asyncio.gather(*futures) if r is not None]
        if refusals:
            raise refusals[0]
        return next(iter(values.values())) if len(values) == 1 else None

    async def _refuse_put(self, axis: int, old: float, refusal: Refusal) -> None:
        """Refuse a put to VAL before any move: alarm, MSG, VAL unchanged, DMOV 0 then 1; raises."""
        pos = self.positioners[axis].motor
        await self.msg.write(refusal.text)
        self._alarm[axis] = (getattr(AlarmStatus, refusal.status), AlarmSeverity.MAJOR_ALARM)
        if self._last is not None:
            await self._publish(self._last)
        await pos.field_inst.done_moving_to_value.write(0)
        await asyncio.sleep(PULSE_S)
        await pos.field_inst.done_moving_to_value.write(1)
        await pos.write(old, verify_value=False)
        raise refusal

    async def refuse_setting(self, axis: int, text: str) -> None:
        """Refuse a put to a positioner's setting: the record in WRITE alarm until its next accepted
        move, the reason in MSG; raises (the field keeps its value)."""
        await self.msg.write(text)
        self._alarm[axis] = (AlarmStatus.WRITE, AlarmSeverity.MAJOR_ALARM)
        await _set_alarm(self.positioners[axis], *self._alarm[axis])
        raise Refusal(text, "WRITE")

    async def _command(self, call: Any, *args: Any) -> None:
        """A platform command in a worker thread; a refusal goes to MSG and is raised."""
        try:
            await asyncio.to_thread(call, *args)
        except Refusal as refusal:
            await self.msg.write(refusal.text)
            raise

    async def stop(self) -> None:
        self.tracker.stop()
        await self._command(self.platform.halt)

    async def home(self) -> None:
        home = self.platform.values(self.platform.robot.home_pose)
        await self._ask_all(home)

    async def _ask_all(self, values: np.ndarray) -> None:
        for i, pos in enumerate(self.positioners):
            await pos.motor.write(float(values[i]), verify_value=False)
        await self._ask({i: float(values[i]) for i in range(6)})

    @go.putter
    async def go(self, instance: Any, value: int) -> int:
        if value:
            await self._ask_all(np.asarray(self.pose.value, dtype=np.float64))
        return 0

    @halt.putter
    async def halt(self, instance: Any, value: int) -> int:
        if value:
            await self.stop()
        return 0

    @pivot.putter
    async def pivot(self, instance: Any, value: Any) -> Any:
        await self._command(self.platform.set_frames, list(value), None)
        await self._reframe()
        return value

    @work.putter
    async def work(self, instance: Any, value: Any) -> Any:
        await self._command(self.platform.set_frames, None, list(value))
        await self._reframe()
        return value

    async def _reframe(self) -> None:
        """New frames: the targets are the commanded pose in them, the limits recomputed."""
        snap = await asyncio.to_thread(self.platform.snapshot)
        target = self.platform.values(snap.state.pose_command)
        self.tracker.target, self.tracker.asked = target.copy(), target.copy()
        for i, pos in enumerate(self.positioners):
            await pos.motor.write(float(target[i]), verify_value=False)
        await self._update_ranges(snap.state.pose_command)
        await self._publish(snap)

    @enable.putter
    async def enable(self, instance: Any, value: int) -> int:
        await self._command(self.platform.enable, bool(value))
        return int(bool(value))

    @estop.putter
    async def estop(self, instance: Any, value: int) -> int:
        if value:
            self.tracker.stop()
            await self._command(self.platform.estop)
        return int(bool(value)) or int(bool(self._last and self._last.estop))

    @clear.putter
    async def clear(self, instance: Any, value: int) -> int:
        if value:
            await self._command(self.platform.clear_faults)
            for i in range(6):
                self._alarm[i] = (AlarmStatus.NO_ALARM, AlarmSeverity.NO_ALARM)
        return 0

    @override.putter
    async def override(self, instance: Any, value: float) -> float:
        await self._command(self.platform.set_override, float(value))
        return value


async def _set_alarm(positioner: Positioner, status: AlarmStatus, severity: AlarmSeverity) -> None:
    """The record's alarm: caproto keeps one for VAL (and STAT/SEVR) and one shared by the fields
    (RBV, DMOV, …); both carry it, as every field of an EPICS record does."""
    for alarm in (positioner.motor.alarm, positioner.motor.field_inst.user_readback_value.alarm):
        if (alarm.status, alarm.severity) != (status, severity):
            await alarm.write(status=status, severity=severity)


async def _put(pv: Any, value: Any, alarm: tuple[AlarmStatus, AlarmSeverity] | None = None) -> None:
    """Write ``value`` (and ``alarm``, status and severity, when given) to ``pv`` unless it holds them."""
    if isinstance(value, str):
        same = pv.value == value
    else:
        same = np.array_equal(np.asarray(pv.value, dtype=np.float64), np.asarray(value, dtype=np.float64),
                              equal_nan=True)
    if alarm is not None:
        same = same and (pv.alarm.status, pv.alarm.severity) == alarm
        if not same:
            await pv.write(value, status=alarm[0], severity=alarm[1], verify_value=False)
    elif not same:
        await pv.write(value, verify_value=False)
