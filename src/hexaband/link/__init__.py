"""The controller link: the text protocol over TCP, the twin as a server, the host's client and watchdog.

- :mod:`.protocol`: framing, error codes and LinkError (the protocol itself is described there);
- :mod:`.server`: TwinServer, the digital twin behind a TCP listener (``hexaband sim-server``);
- :mod:`.client`: LinkController, the Controller API over the link (``hexaband.connect("acs://host:port")``);
- :mod:`.watchdog`: the controller-side watchdog program and the host's heartbeat.

The names load on first use, so a server that must listen before anything compiles imports only
what serves (the client pulls in the planner and the robot model).
"""

from ..lazy import lazy_exports

__all__ = ["LinkController", "LinkError", "TwinServer", "Heartbeat", "watchdog_program", "parse_url",
           "bind_warning", "DEFAULT_PORT"]

__getattr__, __dir__ = lazy_exports(__name__, {
    "LinkController": ".client", "parse_url": ".client", "LinkError": ".protocol", "DEFAULT_PORT": ".protocol",
    "TwinServer": ".server", "bind_warning": ".server", "Heartbeat": ".watchdog", "watchdog_program": ".watchdog",
})
