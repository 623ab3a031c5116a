"""The operator console in the browser (``hexaband dashboard``): 3D view, status lamps, jog, E-stop,
scope and program runner, served by FastAPI + uvicorn over a websocket.

``ConsoleServer`` binds the socket and runs the controller host, the console core and the web
application; see :mod:`.core` for what the commands do and :mod:`.security` for who may send them.
"""

from .commands import CommandRefusedError
from .server import DEFAULT_PORT, ConsoleServer

__all__ = ["ConsoleServer", "CommandRefusedError", "DEFAULT_PORT"]
