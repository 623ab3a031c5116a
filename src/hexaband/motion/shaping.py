"""Input shaping: ZV, ZVD and EI shapers, their residual vibration, and shaping of sampled trajectories.

A shaper is a short train of impulses (amplitudes ``A_i`` summing to 1 at times ``t_i``); convolving a
command with it cancels the residual vibration of a mode of natural frequency ``f`` and damping ratio
``ζ`` (Singer & Seering). With ω_n = 2πf, ω_d = ω_n·√(1−ζ²), T_d = 2π/ω_d and K = exp(−ζπ/√(1−ζ²)):

* ZV:  A = [1, K] / (1 + K)                at [0, T_d/2]
* ZVD: A = [1, 2K, K²] / (1 + K)²          at [0, T_d/2, T_d]
* EI:  A ∝ [(1+V)/4, (1−V)·K/2, (1+V)·K²/4] at [0, T_d/2, T_d]  (vibration tolerance V, default 5 %)

The residual vibration of a shaper at frequency ω and damping ζ, relative to a single unit impulse, is
V = √[(Σ A_i e^{−ζω(t_n−t_i)} sin ω_d t_i)² + (Σ A_i e^{−ζω(t_n−t_i)} cos ω_d t_i)²] / Σ A_i.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import InputError

__all__ = ["SHAPER_KINDS", "EI_TOLERANCE", "shaper", "residual_vibration", "shaper_duration", "apply_shaper"]

SHAPER_KINDS = ("zv", "zvd", "ei")
EI_TOLERANCE = 0.05   # residual vibration the EI shaper allows at its design frequency (ratio)


def _check_mode(freq_hz: float, damping: float) -> None:
    if not (math.isfinite(freq_hz) and freq_hz > 0):
        raise InputError(f"freq_hz: {freq_hz} Hz; give a finite frequency > 0")
    if not (math.isfinite(damping) and 0 <= damping < 1):
        raise InputError(f"damping: {damping}; give a damping ratio in [0, 1)")


def shaper(kind: str, freq_hz: float, damping: float = 0.0,
           tolerance: float = EI_TOLERANCE) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Impulses of a ZV, ZVD or EI input shaper for one vibration mode.

    Parameters
    ----------
    kind : {"zv", "zvd", "ei"}
        Zero vibration, zero vibration and derivative, extra insensitive.
    freq_hz : float
        Natural frequency of the mode, Hz.
    damping : float
        Damping ratio ζ of the mode, in [0, 1).
    tolerance : float
        EI only: the residual vibration allowed at the design frequency (ratio, 0 < V < 1).

    Returns
    -------
    amplitudes : ndarray (k,)
        Impulse amplitudes, positive, summing to 1 (dimensionless).
    times_s : ndarray (k,)
        Impulse times, s, the first at 0, increasing.
    """
    key = str(kind).lower()
    if key not in SHAPER_KINDS:
        raise InputError(f"kind: {kind!r} not known; allowed: {', '.join(SHAPER_KINDS)}")
    freq_hz, damping = float(freq_hz), float(damping)
    _check_mode(freq_hz, damping)
    root = math.sqrt(1.0 - damping * damping)
    k = math.exp(-damping * math.pi / root)
    t_d = 1.0 / (freq_hz * root)
    if key == "zv":
        amplitudes, times = [1.0, k], [0.0, 0.5 * t_d]
    elif key == "zvd":
        amplitudes, times = [1.0, 2.0 * k, k * k], [0.0, 0.5 * t_d, t_d]
    else:
        if not (math.isfinite(tolerance) and 0 < tolerance < 1):
            raise InputError(f"tolerance: {tolerance}; give a vibration tolerance in (0, 1)")
        a1 = 0.25 * (1.0 + tolerance)
        amplitudes, times = [a1, 0.5 * (1.0 - tolerance) * k, a1 * k * k], [0.0, 0.5 * t_d, t_d]
    a = np.array(amplitudes)
    return a / a.sum(), np.array(times)


def _as_impulses(amplitudes: ArrayLike, times_s: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    a = np.atleast_1d(np.asarray(amplitudes, dtype=np.float64))
    t = np.atleast_1d(np.asarray(times_s, dtype=np.float64))
    if a.ndim != 1 or a.shape != t.shape or len(a) == 0:
        raise InputError(f"amplitudes {a.shape} and times_s {t.shape}: give two 1-D arrays of the same length ≥ 1")
    if not (np.all(np.isfinite(a)) and np.all(np.isfinite(t))):
        raise InputError("amplitudes and times_s must be finite")
    if np.any(t < 0) or np.any(np.diff(t) < 0):
        raise InputError(f"times_s: {t.tolist()} s; give increasing times ≥ 0")
    if abs(a.sum()) < 1e-12:
        raise InputError(f"amplitudes: {a.tolist()} sum to 0; a shaper's amplitudes must have a non-zero sum")
    return a, t


def residual_vibration(amplitudes: ArrayLike, times_s: ArrayLike, freq_hz: ArrayLike,
                       damping: float = 0.0) -> NDArray[np.float64] | float:
    """Residual vibration of an impulse train relative to a single unit impulse (the unshaped command).

    Parameters
    ----------
    amplitudes : array-like (k,)
        Impulse amplitudes (dimensionless).
    times_s : array-like (k,)
        Impulse times, s, increasing.
    freq_hz : float or array-like
        Natural frequency (or frequencies, for a sensitivity curve) of the mode, Hz.
    damping : float
        Damping ratio ζ of the mode, in [0, 1).

    Returns
    -------
    float or ndarray
        V (dimensionless; 1 = as much vibration as the unshaped command, 0 = none left), one per
        frequency with the shape of ``freq_hz``.
    """
    a, t = _as_impulses(amplitudes, times_s)
    f = np.asarray(freq_hz, dtype=np.float64)
    if not np.all(np.isfinite(f)) or np.any(f <= 0):
        raise InputError(f"freq_hz: {f.tolist()}; give finite frequencies > 0")
    _check_mode(1.0, float(damping))
    omega = 2.0 * np.pi * f[..., None]
    omega_d = omega * math.sqrt(1.0 - damping * damping)
    decay = a * np.exp(-damping * omega * (t[-1] - t))
    s = np.sum(decay * np.sin(omega_d * t), axis=-1)
    c = np.sum(decay * np.cos(omega_d * t), axis=-1)
    v = np.hypot(s, c) / abs(a.sum())
    return float(v) if v.ndim == 0 else v


def shaper_duration(times_s: ArrayLike) -> float:
    """How much a shaper lengthens a move, s (its last impulse time)."""
    t = np.atleast_1d(np.asarray(times_s, dtype=np.float64))
    return float(t[-1]) if len(t) else 0.0


def apply_shaper(samples: ArrayLike, cycle_time: float, amplitudes: ArrayLike,
                 times_s: ArrayLike) -> NDArray[np.float64]:
    """Convolve a cycle-sampled trajectory with a shaper: y(t) = Σ A_i·x(t − t_i).

    Before its first sample the trajectory holds its start, after its last sample its end, so a
    move from rest to rest stays a move from rest to rest, ``t_k`` longer. Impulse times that fall
    between samples are taken by linear interpolation. Any linear structure is kept: a straight line
    in pose space stays on that line.

    Parameters
    ----------
    samples : array-like (n, d)
        Trajectory sampled every ``cycle_time`` (any units, e.g. poses in m and rad).
    cycle_time : float
        s between samples.
    amplitudes, times_s : array-like (k,)
        The shaper (see ``shaper``); amplitudes are normalised to sum 1.

    Returns
    -------
    ndarray (n + m, d)
        The shaped trajectory, m = ceil(t_k / cycle_time) samples longer.
    """
    x = np.asarray(samples, dtype=np.float64)
    if x.ndim not in (1, 2) or len(x) < 1 or not np.all(np.isfinite(x)):
        raise InputError(f"samples: shape {x.shape}; give finite (n, d) or (n,) samples")
    if not (math.isfinite(cycle_time) and cycle_time > 0):
        raise InputError(f"cycle_time: {cycle_time} s; give a finite time > 0")
    a, t = _as_impulses(amplitudes, times_s)
    a = a / a.sum()
    flat = x.reshape(len(x), -1)
    extra = int(math.ceil(t[-1] / cycle_time - 1e-9))
    n = len(flat) + extra
    # Position of each output sample (in input samples) as seen by each impulse, clamped to the ends.
    where = np.clip(np.arange(n)[None, :] - t[:, None] / cycle_time, 0.0, len(flat) - 1.0)   # (k, n)
    lo = np.floor(where).astype(np.int64)
    hi = np.minimum(lo + 1, len(flat) - 1)
    frac = (where - lo)[..., None]
    values = flat[lo] * (1.0 - frac) + flat[hi] * frac                                          # (k, n, d)
    out = np.tensordot(a, values, axes=(0, 0))
    return out.reshape((n,) + x.shape[1:])
