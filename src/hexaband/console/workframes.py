"""The pivot point and the work frame, and what the operator's session keeps between restarts.

The pivot point ``p`` is a point in the platform frame (m), e.g. a tool tip: rotations jogged in
the ``pivot`` or ``work`` frame turn the platform about it, so it stays where it is. The work frame
``W = (R_w, w)`` is a pose in the base frame; ``work`` jogs translate along its axes and rotate
about its axes (through the pivot), and a ``work`` target is the pose of the tool frame (the
platform frame moved to the pivot point) in the work frame.

For a platform pose (R, t) the pivot lies at q = t + R·p. Turning by ΔR (base frame) about q gives
R' = ΔR·R and t' = q − R'·p; a work-frame rotation is ΔR = R_w·ΔR_w·R_wᵀ.
"""

from __future__ import annotations

import json
import os
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..robot.rotation import angles_from_matrix, matrix_from_angles
from .frames import mm_deg, si_pose

__all__ = ["Session", "jog_target", "from_work", "to_work", "pivot_in_base", "summary"]


@dataclass
class Session:
    """What the console keeps for the operator (saved as JSON, read back on start).

    Attributes
    ----------
    pivot_mm : list of float
        Pivot point [x y z] in the platform frame, mm.
    work_mm_deg : list of float
        Work frame pose [x y z mm, a b c deg] in the base frame.
    teach : dict of name -> list of float
        Teach points: absolute platform poses [x y z mm, a b c deg].
    override_percent : float
        The feed override, %.
    """

    pivot_mm: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.0])
    work_mm_deg: list[float] = field(default_factory=lambda: [0.0] * 6)
    teach: dict[str, list[float]] = field(default_factory=dict)
    override_percent: float = 100.0

    @classmethod
    def load(cls, path: Path) -> "Session":
        """The saved session, or a fresh one when the file is missing or unreadable."""
        try:
            data = json.loads(Path(path).read_text(encoding="utf-8"))
            session = cls(**{k: data[k] for k in asdict(cls()) if k in data})
            np.asarray(session.pivot_mm, dtype=float).reshape(3)
            np.asarray(session.work_mm_deg, dtype=float).reshape(6)
            return session
        except (OSError, ValueError, TypeError):
            return cls()

    def save(self, path: Path) -> None:
        """Write atomically (a temporary file renamed over the old one)."""
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_suffix(".tmp")
        tmp.write_text(json.dumps(asdict(self), indent=1), encoding="utf-8")
        os.replace(tmp, path)

    @property
    def pivot_m(self) -> NDArray[np.float64]:
        return np.asarray(self.pivot_mm, dtype=np.float64) * 1e-3

    @property
    def work_si(self) -> NDArray[np.float64]:
        return si_pose(self.work_mm_deg)


def pivot_in_base(pose: NDArray[np.float64], pivot_m: NDArray[np.float64]) -> NDArray[np.float64]:
    """Where the pivot point is (base frame, m) at platform pose ``pose`` (m, rad)."""
    return pose[:3] + matrix_from_angles(pose[3:]) @ pivot_m


def _pose(R: NDArray[np.float64], t: NDArray[np.float64], near: NDArray[np.float64]) -> NDArray[np.float64]:
    return np.concatenate([t, angles_from_matrix(R, near=near)])


def jog_target(pose: NDArray[np.float64], index: int, amount: float, frame: str, session: Session) -> NDArray:
    """The platform pose (m, rad) after a jog of pose axis ``index`` (0..5) by ``amount`` (m or rad).

    ``base``: the pose axis itself; ``pivot``: translations along the base axes, rotations about the
    base axes through the pivot; ``work``: both along/about the work frame's axes, through the pivot.
    """
    if frame == "base":
        target = pose.copy()
        target[index] += amount
        return target
    R, t = matrix_from_angles(pose[3:]), pose[:3]
    Rw = matrix_from_angles(session.work_si[3:]) if frame == "work" else np.eye(3)
    if index < 3:
        return _pose(R, t + Rw[:, index] * amount, pose[3:])
    angles = np.zeros(3)
    angles[{3: 2, 4: 1, 5: 0}[index]] = amount        # a: about z, b: about y, c: about x
    dR = Rw @ matrix_from_angles(angles) @ Rw.T
    q = t + R @ session.pivot_m
    R2 = dR @ R
    return _pose(R2, q - R2 @ session.pivot_m, pose[3:])


def from_work(tool_in_work: NDArray[np.float64], session: Session, near: NDArray[np.float64]) -> NDArray:
    """The platform pose (m, rad) that puts the tool frame at ``tool_in_work`` (work frame, m, rad)."""
    work = session.work_si
    Rw = matrix_from_angles(work[3:])
    R = Rw @ matrix_from_angles(tool_in_work[3:])
    q = work[:3] + Rw @ tool_in_work[:3]
    return _pose(R, q - R @ session.pivot_m, near[3:])


def to_work(pose: NDArray[np.float64], session: Session) -> list[float]:
    """The tool frame's pose in the work frame [x y z mm, a b c deg] at platform pose ``pose``."""
    work = session.work_si
    Rw = matrix_from_angles(work[3:])
    R = matrix_from_angles(pose[3:])
    q = pivot_in_base(pose, session.pivot_m)
    return mm_deg(np.concatenate([Rw.T @ (q - work[:3]), angles_from_matrix(Rw.T @ R)]))


def summary(session: Session, pose: NDArray[np.float64]) -> dict[str, Any]:
    """For the frame: pivot in base (m), work frame (SI), the tool pose in the work frame (mm, deg)."""
    return {"pivot_mm": session.pivot_mm, "work_mm_deg": session.work_mm_deg,
            "pivot_base_m": pivot_in_base(pose, session.pivot_m).tolist(), "work_si": session.work_si.tolist(),
            "tool_in_work_mm_deg": to_work(pose, session)}
