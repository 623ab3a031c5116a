"""The Controller contract: every back end (the in-process twin, a controller over the link) has
these members, with these signatures, and refuses with :class:`~hexaband.errors.ControllerRefused`.

What a back end cannot do is not a missing method but a capability it reports
(:attr:`Controller.capabilities`); code above the API asks the capabilities, never the type.

Units: SI (m, rad, s) at the API for poses and times; the controller's user units (mm, deg, mm/s …)
for axis variables, ACSPL+ names and ``move_axes``. Axes are the controller's 0..7 (X Y Z T A B C D).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Protocol, Sequence, runtime_checkable

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import InputError
from .channels import AXIS_CHANNELS, SENSOR_CHANNELS, parse_channel
from .state import ControllerState, Fault

if TYPE_CHECKING:
    from ..robot import Robot
    from .recording import Recording

__all__ = ["Controller", "Capabilities", "FAULT_KINDS"]

FAULT_KINDS = ("estop", "drive", "encoder", "left_limit", "right_limit")


@dataclass(frozen=True)
class Capabilities:
    """What a back end can do beyond the common API.

    Attributes
    ----------
    backend : str
        ``"sim"`` (the in-process twin) or ``"acs"`` (a controller over the link).
    channels : tuple of str
        Channel families :meth:`Controller.record` can collect (``time``, ``APOS`` … ``FAULT``, and on
        the twin ``band_force``, ``accel``, ``pose``, ``velocity``).
    max_channels : int or None
        Most channels one recording takes besides ``time`` (None: no limit).
    fault_injection : tuple of str
        Fault kinds :meth:`Controller.inject_fault` accepts (empty: none).
    band_forces : bool
        ``state().band_force`` is measured (otherwise NaN).
    true_pose : bool
        ``state().pose_true`` is given (otherwise None).
    planned_duration : bool
        Motion commands return the planned duration in s (otherwise NaN).
    simulated_time : bool
        ``sleep``/``wait`` advance simulated time as fast as the machine allows (otherwise wall time).
    motion_tables : bool
        The motion tables the controller plays can be read and re-timed in this process
        (``controller.motion_tables``, the twin's ``sim.tables.MotionTables``; the console's feed
        override), and ``controller.accelerometer()`` reads the platform's accelerometer.
    index_pulses : bool
        The encoders' index pulses are modelled, so the console's referencing procedure can latch them.
    """

    backend: str
    channels: tuple[str, ...]
    max_channels: int | None
    fault_injection: tuple[str, ...]
    band_forces: bool
    true_pose: bool
    planned_duration: bool
    simulated_time: bool
    motion_tables: bool = False
    index_pulses: bool = False

    def channel_problem(self, channel: str) -> str | None:
        """Why ``channel`` cannot be recorded here (a sentence), or None if it can."""
        try:
            family = parse_channel(channel).family
        except InputError as exc:
            return str(exc)
        if family not in self.channels:
            allowed = ", ".join(f"{c}(i)" if c in AXIS_CHANNELS else c for c in self.channels)
            return f"channel {channel!r} is not measured by the {self.backend} back end; record {allowed}"
        return None

    def recording_problem(self, channels: Sequence[str]) -> str | None:
        """Why a recording of ``channels`` cannot start here, or None if it can."""
        names = list(channels)
        if not names:
            return "record: give at least one channel"
        for name in names:
            problem = self.channel_problem(name)
            if problem is not None:
                return problem
        measured = [n for n in names if n.strip() != "time"]
        if self.max_channels is not None and len(measured) > self.max_channels:
            return (f"record: {len(measured)} channels; the {self.backend} back end records at most "
                    f"{self.max_channels} besides time")
        return None


ALL_CHANNELS = ("time", *AXIS_CHANNELS, *SENSOR_CHANNELS)


@runtime_checkable
class Controller(Protocol):
    """A SPiiPlus-style controller driving the band robot (``hexaband.connect(url)``)."""

    robot: "Robot"
    """The robot the controller drives."""
    cycle_time: float
    """s per controller cycle."""
    realtime: bool
    """Controller time follows the wall clock."""
    pose_axes: NDArray[np.int64]
    """Controller axes of x, y, z, a, b, c (APOS in mm and deg)."""

    @property
    def capabilities(self) -> Capabilities:
        """What this back end can do beyond the common API."""
        ...

    @property
    def time(self) -> float:
        """Controller time, s."""
        ...

    @property
    def moving(self) -> bool:
        """True while any axis runs a motion profile or a stop."""
        ...

    @property
    def enabled(self) -> NDArray[np.bool_]:
        """Per band 1..6: its motor is enabled."""
        ...

    @property
    def homed(self) -> bool:
        """``home()`` has completed since the controller started."""
        ...

    @property
    def faults(self) -> list[Fault]:
        """Latched faults, one entry per faulted axis."""
        ...

    def enable(self, axes: Sequence[int] | None = None) -> None:
        """Enable motors (default the robot's six motor axes) and release their brakes.

        Raises ControllerRefused 3254 while faults are latched, 3065 while motion is in progress.
        """
        ...

    def disable(self, axes: Sequence[int] | None = None, force: bool = False) -> None:
        """Disable motors (default all six); their brakes hold the drums. In motion the robot is first
        stopped as one inside the band force limits and held until it stands still; ``force=True``
        disables at once (the controller's ``DISABLE``: a moving band robot's bands go slack)."""
        ...

    def home(self) -> None:
        """Bring the platform to the robot's home pose and wait for it; then ``homed`` is True."""
        ...

    def move_to(self, pose: ArrayLike, limits: dict[str, float] | None = None) -> float:
        """Start a synchronised PTP of the pose axes to ``pose`` (m, rad).

        ``limits`` (user units: ``translation_velocity`` mm/s, ``rotation_acceleration`` deg/s², …)
        apply to this move. Returns the planned duration in s (NaN where not reported). Raises
        UnreachablePoseError (nothing moved) or ControllerRefused.
        """
        ...

    def move_axes(self, axes: Sequence[int], positions: Sequence[float], relative: bool = False,
                  velocity: float | None = None) -> float:
        """PTP of any axes to positions in user units (mm, deg); relative with ``relative``; at
        ``velocity`` (user units/s) when given. Returns the duration in s (NaN where not reported)."""
        ...

    def move_along(self, poses: ArrayLike) -> float:
        """Stream a pose trajectory (n, 6) sampled at the controller cycle (m, rad) to the pose axes;
        returns its duration in s."""
        ...

    def move_axes_along(self, axes: Sequence[int], positions: ArrayLike) -> float:
        """Stream a path (n, len(axes)) of any axes sampled at the controller cycle (user units);
        returns its duration in s."""
        ...

    def jog(self, axes: Sequence[int], velocity: float | None = None) -> float:
        """Jog axes at ``velocity`` (user units/s, sign = direction; default +VEL) until halt/kill."""
        ...

    def halt(self) -> None:
        """Stop all motion with each axis's DEC; motors stay enabled."""
        ...

    def kill(self) -> None:
        """Stop all motion with each axis's KDEC; motors stay enabled."""
        ...

    def wait(self, timeout: float = 60.0) -> None:
        """Return once no axis moves, or after ``timeout`` s of controller time."""
        ...

    def sleep(self, seconds: float) -> None:
        """Let ``seconds`` of controller time pass."""
        ...

    def axis_moving(self, axis: int) -> bool:
        """MST(axis).#MOVE."""
        ...

    def state(self) -> ControllerState:
        """A snapshot: commanded and feedback pose, motor lengths and counts, band forces, faults."""
        ...

    def record(self, channels: Sequence[str], period: float | None = None, path: str | None = None,
               capacity: int | None = None, flush_every: int = 1000) -> "Recording":
        """Collect channels (see :attr:`capabilities`) every ``period`` s (default every cycle).

        ``path``: an HDF5 file, flushed every ``flush_every`` samples; ``capacity``: collection ends
        after that many samples (None: the back end's default, unbounded on the twin). Stop with
        ``recording.stop()``. Raises ControllerRefused 3065 while another recording runs, 3105 for a
        channel the back end does not measure.
        """
        ...

    def read(self, name: str) -> "float | NDArray[np.float64]":
        """A controller variable by its ACSPL+ name, user units (``"RPOS(0)"``, ``"X_APOS"``,
        ``"MST(0).#MOVE"``, a global or one element of it); a bare array name gives the array."""
        ...

    def write(self, name: str, value: float) -> None:
        """Assign a writable controller variable or a global (``"VEL(X)"``, ``"MYVAR(2)"``), user units."""
        ...

    def variable(self, name: str, axis: int | str) -> float:
        """A per-axis controller variable (``VEL``, ``FPOS``, ``MST``, …) in user units or bits."""
        ...

    def set_variable(self, name: str, axis: int | str, value: float) -> None:
        """Write a per-axis setting (``VEL``, ``ACC``, ``SLLIMIT``, ``FMASK``, …); refused for read-only ones."""
        ...

    def set_defcon(self, axis: int, value: float) -> None:
        """MFLAGS(axis).#DEFCON: 1 makes RPOS follow APOS, 0 lets CONNECT drive RPOS (refused, 1078,
        while the axis's motor is enabled)."""
        ...

    def load_program(self, buffer: int, text: str) -> None:
        """Compile ACSPL+ ``text`` into a program buffer; a refusal names buffer, line and column."""
        ...

    def program_listing(self, buffer: int) -> str:
        """The program text a buffer holds."""
        ...

    def start(self, buffer: int, label: str | None = None) -> None:
        """Start a loaded buffer at its first line or at ``label``."""
        ...

    def stop(self, buffer: int) -> None:
        """Stop a buffer."""
        ...

    def program_status(self, buffer: int) -> dict[str, object]:
        """``running``, ``line`` (1-based, last executed), ``error`` (text or None), ``error_code``."""
        ...

    def wait_program(self, buffer: int, timeout: float = 60.0) -> None:
        """Return once the buffer's program stops, or after ``timeout`` s of controller time."""
        ...

    def inject_fault(self, kind: str, band: int | None = None) -> None:
        """Inject a fault of a kind in ``capabilities.fault_injection`` (``drive``, ``encoder``,
        ``left_limit``, ``right_limit`` on a band 1..6, or ``estop``); ControllerRefused 3105 where
        the back end cannot."""
        ...

    def clear_faults(self) -> None:
        """Clear latched faults whose cause has gone (motors stay disabled)."""
        ...

    def terminal(self, line: str) -> str:
        """Send one ACSPL+ line as a terminal would and return the controller's reply text
        (``?NNNN`` on error; the code's text in :func:`hexaband.control.codes.code_text`)."""
        ...

    def close(self, disable: bool = True) -> None:
        """Stop recordings (and the link's watchdog), disable the motors unless ``disable`` is False,
        release the back end."""
        ...
