"""connect(url): pick a controller back end by URL."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from ..errors import InputError

if TYPE_CHECKING:
    from ..robot import Robot
    from ..sim.controller import SimController

__all__ = ["connect"]


def connect(url: str = "sim", robot: "Robot | None" = None, **settings: Any) -> "SimController":
    """Open a controller.

    Parameters
    ----------
    url : str
        ``"sim"``: the in-process digital twin (the default).
    robot : Robot, optional
        The robot; default the packaged robot.
    **settings
        Back-end settings; for ``sim``: ``realtime`` (bool, pace simulated time to the wall clock),
        ``servo_rate`` (Hz), ``cycle_time`` (s).
    """
    from ..robot import load_robot

    robot = robot if robot is not None else load_robot()
    if url == "sim":
        from ..sim.controller import SimController

        return SimController(robot, **settings)
    raise InputError(f"controller URL {url!r} not supported; supported: 'sim' (the in-process twin)")
