"""A free decay's frequency and damping, for checking an input shaper against a recorded move.

The modes themselves come from ``hexaband.analysis.stiffness.modes_at`` (with ``drive="brake"``
for the drums held).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

__all__ = ["fit_decay"]


def fit_decay(times: ArrayLike, signal: ArrayLike, guess_hz: float) -> tuple[float, float]:
    """Frequency (Hz) and damping ratio of a free decay, by a least-squares fit of
    A·e^{−ζωt}·sin(ω√(1−ζ²)·t + φ) + c to ``signal`` sampled at ``times`` (s).

    Parameters
    ----------
    times : array-like (n,)
        s, from the start of the decay.
    signal : array-like (n,)
        Any unit (a recorded acceleration, a position).
    guess_hz : float
        Starting frequency, Hz (e.g. the first of ``modes_at(robot, pose, drive="brake").frequencies_hz``).
    """
    from scipy.optimize import curve_fit

    from ..errors import HexabandError

    t = np.asarray(times, dtype=np.float64) - float(np.asarray(times)[0])
    y = np.asarray(signal, dtype=np.float64)

    def model(t, amplitude, zeta, freq, phase, offset):
        w = 2 * np.pi * freq
        return amplitude * np.exp(-zeta * w * t) * np.sin(w * np.sqrt(max(1 - zeta * zeta, 1e-9)) * t + phase) + offset

    best = None
    for phase in (0.0, np.pi / 2, np.pi, -np.pi / 2):
        try:
            popt, _ = curve_fit(model, t, y, p0=[2 * y.std(), 0.05, guess_hz, phase, y.mean()],
                                bounds=([-np.inf, 0.0, 0.2 * guess_hz, -10.0, -np.inf],
                                        [np.inf, 0.9, 5.0 * guess_hz, 10.0, np.inf]), maxfev=5000)
        except RuntimeError:
            continue
        cost = float(np.sum((model(t, *popt) - y) ** 2))
        if best is None or cost < best[0]:
            best = (cost, popt)
    if best is None:
        raise HexabandError("fit_decay: no damped sinusoid fits the signal")
    return float(best[1][2]), float(best[1][1])
