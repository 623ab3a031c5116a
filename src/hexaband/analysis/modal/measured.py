"""Modal identification of a test lab's files: UFF (dataset 58 FRFs or time series) and DAQ CSV.

``analyse_measured`` picks the reader by the file's suffix, estimates FRFs from time series when
an excitation channel is known, and identifies modes by LSCF (stabilised, see ``estimation.lscf``)
with half-power peak picking beside it; mode shapes by quadrature picking of the FRFs.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Mapping, Sequence

import numpy as np
from numpy.typing import NDArray

from ...errors import InputError
from .daq_csv import read_daq_csv
from .estimation import (MIN_PERIODS, FrequencyResponse, ModalEstimate, RecordingModal, analyse_recording, lscf,
                         peak_pick, quadrature_shapes)
from .resolution import Resolution, choose_segment, resolution_warnings
from .uff import FRF_TYPE, read_uff, frf_set, time_set

__all__ = ["UFF_SUFFIXES", "MeasuredModal", "analyse_measured", "is_measured_file"]

UFF_SUFFIXES = (".uff", ".unv", ".uf")


def is_measured_file(path: str | Path) -> bool:
    """True for the files ``analyse_measured`` reads (UFF and CSV suffixes)."""
    return Path(path).suffix.lower() in UFF_SUFFIXES + (".csv",)


@dataclass(frozen=True)
class MeasuredModal:
    """Modes identified from a measured file.

    Attributes
    ----------
    source : "uff-frf", "uff-time" or "csv".
    outputs : response labels ("NODE:DIR" for UFF, column names for CSV).   input : excitation or None.
    rate_hz : sampling rate of time series (None for FRF files).
    frf : FrequencyResponse (None for time series without excitation; FRF files carry no coherence: NaN).
    psd_freq_hz, psd : output spectra of time series (None for FRF files), unit²/Hz.
    peak, lscf : ModalEstimate (lscf None without an FRF).
    identified : the LSCF modes when it found any, else the peaks.
    shapes : (modes, outputs) real shapes by quadrature picking (None without an FRF).
    f_range_hz : band analysed.
    resolution : the Welch segment chosen or given (an FRF file's line spacing) and any warning.
    """

    source: str
    outputs: list[str]
    input: str | None
    rate_hz: float | None
    frf: FrequencyResponse | None
    psd_freq_hz: NDArray[np.float64] | None
    psd: NDArray[np.float64] | None
    peak: ModalEstimate
    lscf: ModalEstimate | None
    f_range_hz: tuple[float, float]
    resolution: Resolution | None = None

    @property
    def identified(self) -> ModalEstimate:
        return self.lscf if self.lscf is not None and len(self.lscf.natural_hz) else self.peak

    @property
    def shapes(self) -> NDArray[np.float64] | None:
        if self.frf is None:
            return None
        return quadrature_shapes(self.frf.freq_hz, self.frf.frf, self.identified.natural_hz)


def _band(f_range: tuple[float | None, float | None], low: float, high: float) -> tuple[float, float]:
    """The requested band, defaulting to (and checked against) what the data covers."""
    lo = low if f_range[0] is None else f_range[0]
    hi = high if f_range[1] is None else f_range[1]
    if not (lo >= low - 1e-9 and hi <= high + 1e-9 and lo < hi):
        raise InputError(f"--f-min {lo:g} Hz / --f-max {hi:g} Hz: the data covers {low:g} … {high:g} Hz; "
                         "give a band inside it with f-min < f-max")
    return float(lo), float(hi)


def _from_channels(source: str, data: Mapping[str, NDArray[np.float64]], period: float, input_channel: str | None,
                   outputs: Sequence[str] | None, f_range: tuple[float | None, float | None], nperseg: int,
                   order: int) -> MeasuredModal:
    if input_channel is not None and input_channel not in data:
        raise InputError(f"--input {input_channel!r}: no such channel; the file has {', '.join(data)}")
    names = list(outputs) if outputs else [c for c in data if c != input_channel]
    if not names:
        raise InputError("--outputs: no response channel left besides the excitation")
    rate = 1.0 / period
    n = min(len(data[c]) for c in names + ([input_channel] if input_channel else []))

    def at(segment: int) -> tuple[RecordingModal, tuple[float, float]]:
        # Defaults: the lowest band the record resolves (MIN_PERIODS periods, one Welch line) up to 0.45 × rate.
        lo = max(MIN_PERIODS * rate / n, 2 * rate / segment) if f_range[0] is None else f_range[0]
        hi = 0.45 * rate if f_range[1] is None else f_range[1]
        band = (float(lo), float(hi))
        return analyse_recording(data, period, names, input_channel, band, nperseg=segment, order=order), band

    given = None if nperseg is None else max(8, min(nperseg, n // 2))
    (r, band), resolution = choose_segment(at, lambda rb: (rb[0].identified.natural_hz,
                                                           rb[0].identified.damping_ratio), n, rate, given)
    return MeasuredModal(source, names, input_channel, rate, r.frf, r.psd_freq_hz, r.psd, r.peak, r.lscf, band,
                         resolution)


def analyse_measured(path: str | Path, input_channel: str | None = None, outputs: Sequence[str] | None = None,
                     f_range: tuple[float | None, float | None] = (None, None), nperseg: int | None = None,
                     order: int = 24) -> MeasuredModal:
    """Identify the modes in a UFF (``.uff``, ``.unv``, ``.uf``) or DAQ CSV (``.csv``) file.

    Parameters
    ----------
    input_channel : excitation channel (UFF: "NODE:DIR", CSV: column name); default for UFF time
        series: the excitation-force series. Ignored for UFF FRFs (their reference is the input).
    outputs : response channels (default: all but the input).
    f_range : (low, high) Hz; None: the FRF's whole axis above 0, or 4 Hz … 0.45 × rate for time series.
    nperseg : Welch segment of time series, samples; None: chosen from the record's length and the
        modes' half-power bandwidths (``resolution.choose_segment``).   order : LSCF polynomial order.
    """
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix == ".csv":
        data, period = read_daq_csv(path)
        return _from_channels("csv", data, period, input_channel, outputs, f_range, nperseg, order)
    if suffix not in UFF_SUFFIXES:
        raise InputError(f"{path}: suffix {suffix!r} not known; give .uff/.unv/.uf (universal file) or .csv")
    functions = read_uff(path)
    if any(f.function_type == FRF_TYPE for f in functions):
        freq, H, labels = frf_set(functions)
        if outputs:
            missing = [o for o in outputs if o not in labels]
            if missing:
                raise InputError(f"--outputs {', '.join(missing)}: no such FRF response; the file has "
                                 f"{', '.join(labels)}")
            keep = [labels.index(o) for o in outputs]
            H, labels = H[keep], list(outputs)
        positive = freq[freq > 0]
        band = _band(f_range, float(positive[0]), float(freq[-1]))
        frf = FrequencyResponse(freq, H, np.full(H.shape, np.nan))
        peak, fitted = peak_pick(freq, H, band), lscf(freq, H, band, order)
        best = fitted if len(fitted.natural_hz) else peak
        step = float(np.median(np.diff(freq)))
        resolution = Resolution(0, step, False, resolution_warnings(best.natural_hz, best.damping_ratio, step,
                                                                    "the file's FRF lines are too far apart"))
        return MeasuredModal("uff-frf", labels, None, None, frf, None, None, peak, fitted, band, resolution)
    data, period, input_channel = time_set(functions, input_channel)
    return _from_channels("uff-time", data, period, input_channel, outputs, f_range, nperseg, order)
