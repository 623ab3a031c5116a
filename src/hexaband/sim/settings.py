"""The twin's own settings: default profiles of the pose axes, the engine's pacing, jog and path bounds."""

from __future__ import annotations

__all__ = ["TRANSLATION_PROFILE", "ROTATION_PROFILE", "CHUNK_CYCLES", "FAST_CHUNK_CYCLES", "JOG_LIMIT_S",
           "PATH_MAX_POINTS", "MAX_PTP_S"]

# Default profiles of the pose axes, user units: mm for X Y Z, degrees for A B C.
TRANSLATION_PROFILE = {"VEL": 100.0, "ACC": 1000.0, "DEC": 1000.0, "JERK": 20000.0, "KDEC": 3000.0}
ROTATION_PROFILE = {"VEL": 20.0, "ACC": 200.0, "DEC": 200.0, "JERK": 4000.0, "KDEC": 600.0}
CHUNK_CYCLES = 100          # cycles per engine call in real time (the pacing step)
FAST_CHUNK_CYCLES = 1000    # cycles per engine call otherwise: the call's own cost (≈ 20 µs) is spread thin
JOG_LIMIT_S = 60.0     # s: longest jog of axes without a workspace (a twin setting)
PATH_MAX_POINTS = 1_000_000   # points of one PATH … ENDS
MAX_PTP_S = 600.0      # s: longest PTP the twin plans (its profile is sampled every cycle); longer is refused
