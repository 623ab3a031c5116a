"""The EPICS face of the controller: pose positioners X Y Z A B C with motor-record fields, the
coordinated move, frames, bands, faults and safety PVs, served over Channel Access (caproto)."""

from .server import serve

__all__ = ["serve"]
