"""The Welch segment of a modal analysis, chosen from the record's length and the modes' bandwidths.

A lightly damped mode's peak is 2·ζ·f_n wide at half power. Seen through a Welch estimate with a
Hann window whose line spacing Δf = rate / nperseg is not well below that width, the peak is
smeared and every damping estimate (half power or LSCF) comes out too high: on a two-mode record
(12 Hz ζ 0.02, 47 Hz ζ 0.015, 60 s at 2 kHz) the 12 Hz mode reads ζ 0.08 at Δf = 1.95 Hz, 0.024
at Δf = bandwidth / 2 and 0.021 at Δf = bandwidth / 4. The segment is therefore chosen, not fixed:

1. analyse at the longest segment that still leaves ``MIN_AVERAGES`` Welch averages (50 % overlap,
   a power of two up to a quarter of the record), the finest resolution the record affords;
2. from the modes found there, the narrowest half-power bandwidth asks for Δf ≤ bandwidth /
   ``LINES_PER_BANDWIDTH``; where a shorter segment meets that, analyse again with it (more
   averages, less noise) and keep that;
3. warn where the resolution used is coarser than bandwidth / ``WARN_LINES`` (the damping of that
   mode is then overestimated by about 10 % or more): the record is too short for it.

The figures are hexaband's choices (measured on synthetic records, tests/analysis).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, TypeVar

import numpy as np
from numpy.typing import NDArray

__all__ = ["LINES_PER_BANDWIDTH", "WARN_LINES", "MIN_AVERAGES", "Resolution", "longest_segment", "segment_for",
           "resolution_warnings", "choose_segment"]

LINES_PER_BANDWIDTH = 5    # target: Δf ≤ half-power bandwidth / 5 (damping bias about 3 %)
WARN_LINES = 3             # warn above Δf = bandwidth / 3 (bias about 10 %)
MIN_AVERAGES = 7           # Welch averages kept at least: a segment of at most a quarter of the record
SMALLEST_SEGMENT = 16

T = TypeVar("T")


@dataclass(frozen=True)
class Resolution:
    """The spectral resolution an analysis used.

    Attributes
    ----------
    nperseg : int
        Welch segment, samples (0 for FRFs read from a file: their lines are the file's).
    resolution_hz : float
        Line spacing Δf, Hz.
    automatic : bool
        True when chosen from the record and the modes (no segment given).
    warnings : tuple of str
        One sentence per mode whose half-power bandwidth the resolution does not resolve.
    """

    nperseg: int
    resolution_hz: float
    automatic: bool
    warnings: tuple[str, ...] = ()

    def as_dict(self) -> dict:
        return {"nperseg": self.nperseg, "resolution_hz": self.resolution_hz, "automatic": self.automatic,
                "warnings": list(self.warnings)}


def _power_of_two_at_most(n: float) -> int:
    return 1 << max(int(np.floor(np.log2(max(n, 1.0)))), 0)


def longest_segment(samples: int) -> int:
    """The longest power-of-two segment leaving MIN_AVERAGES Welch averages at 50 % overlap (≥ 16)."""
    # averages = 2·samples/nperseg − 1 for whole segments: ≥ MIN_AVERAGES ⇔ nperseg ≤ 2·samples/(MIN_AVERAGES + 1)
    return max(_power_of_two_at_most(2 * samples / (MIN_AVERAGES + 1)), SMALLEST_SEGMENT)


def segment_for(rate_hz: float, bandwidth_hz: float) -> int:
    """The shortest power-of-two segment whose line spacing is ≤ bandwidth / LINES_PER_BANDWIDTH."""
    need = rate_hz * LINES_PER_BANDWIDTH / bandwidth_hz
    return max(1 << int(np.ceil(np.log2(max(need, 1.0)))), SMALLEST_SEGMENT)


def _bandwidths(natural_hz: NDArray[np.float64], damping: NDArray[np.float64]) -> NDArray[np.float64]:
    bw = 2.0 * np.asarray(damping, dtype=float) * np.asarray(natural_hz, dtype=float)
    return np.where(np.isfinite(bw) & (bw > 0), bw, np.inf)


def resolution_warnings(natural_hz: NDArray[np.float64], damping: NDArray[np.float64],
                        resolution_hz: float, remedy: str) -> tuple[str, ...]:
    """Sentences for the modes whose half-power bandwidth is under WARN_LINES lines of ``resolution_hz``."""
    out = []
    for fn, z, bw in zip(natural_hz, damping, _bandwidths(natural_hz, damping)):
        if np.isfinite(bw) and resolution_hz > bw / WARN_LINES:
            out.append(f"mode at {fn:.3g} Hz: its half-power bandwidth {bw:.3g} Hz (ζ {z:.3g}) spans "
                       f"{bw / resolution_hz:.1f} lines of {resolution_hz:.3g} Hz, so its damping is likely "
                       f"overestimated; {remedy}")
    return tuple(out)


def choose_segment(run: Callable[[int], T], modes: Callable[[T], tuple[NDArray, NDArray]], samples: int,
                   rate_hz: float, nperseg: int | None = None) -> tuple[T, Resolution]:
    """Run an analysis at the segment the record and its modes call for (see the module text).

    Parameters
    ----------
    run : callable(nperseg) -> result
        The analysis at one Welch segment (samples).
    modes : callable(result) -> (natural_hz, damping_ratio)
        The modes a result identified.
    samples : int
        Record length, samples.
    rate_hz : float
        Sampling rate, Hz.
    nperseg : int, optional
        A segment given by the user: used as it is (the warnings still apply).
    """
    remedy = "record longer (or give a longer --nperseg)"
    if nperseg is not None:
        result = run(nperseg)
        return result, Resolution(nperseg, rate_hz / nperseg, False,
                                  resolution_warnings(*modes(result), rate_hz / nperseg, "give a longer --nperseg"
                                                      if nperseg < longest_segment(samples) else remedy))
    segment = longest_segment(samples)
    result = run(segment)
    bandwidth = float(np.min(_bandwidths(*modes(result)), initial=np.inf))
    if np.isfinite(bandwidth) and segment_for(rate_hz, bandwidth) < segment:
        segment = segment_for(rate_hz, bandwidth)
        result = run(segment)
    return result, Resolution(segment, rate_hz / segment, True,
                              resolution_warnings(*modes(result), rate_hz / segment, remedy))
