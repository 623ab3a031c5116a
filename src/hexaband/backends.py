"""connect(url): pick a controller back end by URL (the one place that knows every back end)."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from .errors import InputError

if TYPE_CHECKING:
    from .control.api import Controller
    from .robot import Robot

__all__ = ["connect"]


def connect(url: str = "sim", robot: "Robot | None" = None, **settings: Any) -> "Controller":
    """Open a controller.

    Parameters
    ----------
    url : str
        ``"sim"``: the in-process digital twin (the default); ``"acs://host[:port]"``: a controller
        (or ``hexaband sim-server``) over TCP, port 701 by default.
    robot : Robot, optional
        The robot; default the packaged robot.
    **settings
        Back-end settings; for ``sim``: ``realtime`` (bool, pace simulated time to the wall clock),
        ``servo_rate`` (Hz), ``cycle_time`` (s), ``compensation`` (CONNECT level), ``plant`` (the
        machine as built: a Robot or a robot file; default ``robot``), ``temperature`` (the plant's,
        °C: a number, a function of controller time or a CSV schedule); for ``acs://``: ``timeout`` (s per reply), ``poll``
        (s between status polls).

    Returns
    -------
    Controller
        Either back end, behind the same contract.
    """
    from .robot import load_robot

    robot = robot if robot is not None else load_robot()
    if url == "sim":
        from .sim.controller import SimController

        return SimController(robot, **settings)
    if isinstance(url, str) and url.lower().startswith("acs://"):
        from .link.client import LinkController, parse_url

        host, port = parse_url(url)
        return LinkController(robot, host, port, **settings)
    raise InputError(f"controller URL {url!r} not supported; supported: 'sim' (the in-process twin), "
                     "'acs://host[:port]' (a controller over TCP)")
