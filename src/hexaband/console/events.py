"""The console's event log and fault history: JSON lines in a file that outlives the page and the server.

Every command (with its client and outcome), every refusal with its reason, every fault as it
latches and as it clears is one line ``{"seq", "wall", "time_s", "kind", "client", "cmd", "text"}``
(``wall`` ISO 8601 UTC, ``time_s`` controller time in s). The file is appended line by line and
flushed at once, so a crash loses at most the line being written; a restarted console reads the
newest lines back, and a reloaded page gets them with its first messages. The file is capped: when
it passes ``max_bytes`` the older half is dropped (rewritten through a temporary file).
"""

from __future__ import annotations

import json
import os
import threading
from collections import deque
from datetime import datetime, timezone
from pathlib import Path
from typing import Any, Callable, Literal

__all__ = ["EventLog", "EVENT_KINDS", "KEEP_IN_MEMORY"]

EVENT_KINDS = ("command", "refusal", "fault", "clear", "info")
KEEP_IN_MEMORY = 500          # newest events a page gets when it connects
MAX_BYTES = 8_000_000         # the file is halved when it grows past this

Kind = Literal["command", "refusal", "fault", "clear", "info"]


class EventLog:
    """Append-only JSON-lines log with the newest events in memory.

    Parameters
    ----------
    path : Path
        The JSON-lines file (created with its folder on first use, reread when it exists).
    max_bytes : int
        Size beyond which the older half of the file is dropped.
    """

    def __init__(self, path: Path, max_bytes: int = MAX_BYTES):
        self.path = Path(path)
        self.max_bytes = int(max_bytes)
        self._lock = threading.Lock()
        self.recent: deque[dict[str, Any]] = deque(maxlen=KEEP_IN_MEMORY)
        self.listeners: list[Callable[[dict[str, Any]], None]] = []
        self._seq = 0
        if self.path.exists():
            for event in self._read_lines():
                self.recent.append(event)
            if self.recent:
                self._seq = int(self.recent[-1].get("seq", 0))

    def _read_lines(self) -> list[dict[str, Any]]:
        events = []
        with open(self.path, encoding="utf-8", errors="replace") as f:
            for line in f:
                try:
                    event = json.loads(line)
                except ValueError:
                    continue          # a line cut short by a crash
                if isinstance(event, dict):
                    events.append(event)
        return events

    def add(self, kind: Kind, text: str, time_s: float | None = None, client: str = "", cmd: str | None = None) -> dict:
        """Record one event; returns it (also handed to every listener)."""
        with self._lock:
            self._seq += 1
            event = {"seq": self._seq, "wall": datetime.now(timezone.utc).isoformat(timespec="milliseconds"),
                     "time_s": time_s, "kind": kind, "client": client, "cmd": cmd, "text": text}
            self.path.parent.mkdir(parents=True, exist_ok=True)
            with open(self.path, "a", encoding="utf-8") as f:
                f.write(json.dumps(event, allow_nan=False) + "\n")
            if self.path.stat().st_size > self.max_bytes:
                self._halve()
            self.recent.append(event)
        for listener in list(self.listeners):
            listener(event)
        return event

    def _halve(self) -> None:
        events = self._read_lines()
        keep = events[len(events) // 2:]
        tmp = self.path.with_suffix(".tmp")
        tmp.write_text("".join(json.dumps(e) + "\n" for e in keep), encoding="utf-8")
        os.replace(tmp, self.path)

    def faults(self) -> list[dict[str, Any]]:
        """The fault history held in memory: faults and their clears, oldest first."""
        return [e for e in self.recent if e["kind"] in ("fault", "clear")]
