"""The controller link: the text protocol over TCP, the twin as a server, the host's client and watchdog.

- :mod:`.protocol`: framing, error codes and LinkError (the protocol itself is described there);
- :mod:`.server`: TwinServer, the digital twin behind a TCP listener (``hexaband sim-server``);
- :mod:`.client`: LinkController, the Controller API over the link (``hexaband.connect("acs://host:port")``);
- :mod:`.watchdog`: the controller-side watchdog program and the host's heartbeat.
"""

from .client import LinkController, parse_url
from .protocol import DEFAULT_PORT, LinkError
from .server import TwinServer, bind_warning
from .watchdog import Heartbeat, watchdog_program

__all__ = ["LinkController", "LinkError", "TwinServer", "Heartbeat", "watchdog_program", "parse_url",
           "bind_warning", "DEFAULT_PORT"]
