"""Modal analysis of measured signals: PSD, FRF, peak picking with half-power damping, LSCF.

Signals are 1-D sample arrays at a fixed rate (Hz); an FRF is H1 = S_xy / S_xx with coherence,
from scipy.signal (Welch averages of one record) or pyFRF (averages over several records, e.g.
the passes of an experiment). Natural frequencies (Hz) and damping ratios come from

* ``peak_pick``: peaks of |H| (or a PSD) with the half-power bandwidth, ζ ≈ (f₂ − f₁)/(2·f_n);
  good for light damping (ζ ≲ 0.1), biased for heavy damping;
* ``lscf``: the least-squares complex-frequency estimator of sdypy-EMA over a range of model
  orders, keeping the poles that are stable across orders (frequency within 1 %, damping within
  20 %) and that carry a visible part of the FRF (least-squares residues, at least 5 % of its
  largest magnitude) — a headless stabilisation chart.

``analyse_recording`` runs both on a recording's channels after checking that the channels exist
and that the recording is long enough for the requested resolution.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, field, replace
from typing import Mapping, Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy import signal

from ...errors import InputError
from .resolution import Resolution, choose_segment

__all__ = ["fit_decay", "FrequencyResponse", "ModalEstimate", "RecordingModal", "psd", "frf_h1", "peak_pick", "lscf",
           "require_channels", "require_duration", "analyse_recording", "quadrature_shapes", "MIN_PERIODS"]

# A record must hold at least this many periods of the lowest frequency analysed, and two segments.
MIN_PERIODS = 10


@dataclass(frozen=True)
class FrequencyResponse:
    """An H1 frequency response estimate.

    Attributes
    ----------
    freq_hz : (n,) Hz.
    frf : (outputs, n) complex, output unit per input unit.
    coherence : (outputs, n) in [0, 1].
    """

    freq_hz: NDArray[np.float64]
    frf: NDArray[np.complex128]
    coherence: NDArray[np.float64]


@dataclass(frozen=True)
class ModalEstimate:
    """Identified modes, ascending in frequency.

    Attributes
    ----------
    natural_hz : (k,) Hz.   damping_ratio : (k,).   method : "peak" or "lscf".
    """

    natural_hz: NDArray[np.float64]
    damping_ratio: NDArray[np.float64]
    method: str

    def as_dict(self) -> dict[str, list[float]]:
        return {"natural_hz": self.natural_hz.tolist(), "damping_ratio": self.damping_ratio.tolist()}


def _as_signal(x: ArrayLike, name: str) -> NDArray[np.float64]:
    arr = np.asarray(x, dtype=np.float64)
    if arr.ndim < 1 or arr.shape[-1] < 8:
        raise InputError(f"{name}: shape {arr.shape}; give at least 8 samples along the last axis")
    if not np.all(np.isfinite(arr)):
        raise InputError(f"{name}: contains NaN or inf; give finite samples")
    return arr


def psd(x: ArrayLike, rate_hz: float, nperseg: int | None = None) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Welch power spectral density (unit²/Hz) of signals (..., T) sampled at ``rate_hz``; (freq Hz, P)."""
    x = _as_signal(x, "signal")
    nperseg = min(nperseg or 1024, x.shape[-1])
    return signal.welch(signal.detrend(x, axis=-1), fs=rate_hz, nperseg=nperseg, axis=-1)


def frf_h1(excitation: ArrayLike, responses: ArrayLike, rate_hz: float, nperseg: int | None = None,
           estimator: str = "scipy") -> FrequencyResponse:
    """H1 FRF and coherence of responses to one excitation.

    Parameters
    ----------
    excitation : (T,) or (records, T)
    responses : (outputs, T) or (records, outputs, T), same T (and records)
    rate_hz : sampling rate, Hz.
    nperseg : Welch segment (``"scipy"``, default 1024 or T); ignored by ``"pyfrf"``, which averages
        one FFT per record (each record should then be a segment of its own).
    estimator : "scipy" (Welch, Hann windows, 50 % overlap, records averaged) or "pyfrf".
    """
    x = _as_signal(excitation, "excitation")
    y = _as_signal(responses, "responses")
    x = x[None] if x.ndim == 1 else x
    y = y[None, None] if y.ndim == 1 else (y[None] if y.ndim == 2 and x.shape[0] == 1 else y)
    if y.ndim != 3 or y.shape[0] != x.shape[0] or y.shape[-1] != x.shape[-1]:
        raise InputError(f"responses: shape {np.shape(responses)} does not match excitation {np.shape(excitation)}; "
                         "give (outputs, T) for (T,), or (records, outputs, T) for (records, T)")
    if estimator == "pyfrf":
        return _frf_pyfrf(x, y, rate_hz)
    if estimator != "scipy":
        raise InputError(f"estimator {estimator!r} not known; allowed: scipy, pyfrf")
    nperseg = min(nperseg or 1024, x.shape[-1])
    x = signal.detrend(x, axis=-1)
    y = signal.detrend(y, axis=-1)
    f, sxx = signal.welch(x, fs=rate_hz, nperseg=nperseg, axis=-1)
    _, syy = signal.welch(y, fs=rate_hz, nperseg=nperseg, axis=-1)
    _, sxy = signal.csd(x[:, None, :], y, fs=rate_hz, nperseg=nperseg, axis=-1)
    sxx, syy, sxy = sxx.mean(0), syy.mean(0), sxy.mean(0)
    with np.errstate(divide="ignore", invalid="ignore"):
        H = sxy / sxx
        coh = np.abs(sxy) ** 2 / (sxx * syy)
    return FrequencyResponse(f, np.nan_to_num(H), np.nan_to_num(coh))


def _frf_pyfrf(x: NDArray[np.float64], y: NDArray[np.float64], rate_hz: float) -> FrequencyResponse:
    from pyFRF import FRF

    H, C = [], []
    for k in range(y.shape[1]):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            est = FRF(int(round(rate_hz)), exc=signal.detrend(x, axis=-1), resp=signal.detrend(y[:, k], axis=-1), exc_type="f",
                      resp_type="a", window="hann", frf_estimator="H1")
            H.append(np.squeeze(est.get_FRF(frf_form="accelerance")))
            C.append(np.squeeze(est.get_coherence()))
            f = est.get_f_axis()
    # pyFRF leaves 0/0 at lines where the excitation has no power (DC after detrending): zero them.
    return FrequencyResponse(np.asarray(f), np.nan_to_num(np.array(H), nan=0.0, posinf=0.0, neginf=0.0),
                             np.clip(np.nan_to_num(np.real(np.array(C))), 0.0, 1.0))


def peak_pick(freq_hz: ArrayLike, magnitude: ArrayLike, f_range: tuple[float, float], n_peaks: int = 3,
              prominence: float = 0.1) -> ModalEstimate:
    """Natural frequencies and half-power damping from the peaks of |H| (or of √PSD).

    Parameters
    ----------
    freq_hz : (n,) Hz.
    magnitude : (n,) or (outputs, n): amplitudes (|H|, complex H, or √PSD); outputs are summed as
        power |·|² before the peaks are picked.
    f_range : (low, high) Hz searched.
    n_peaks : most peaks returned (the most prominent), ascending in frequency.
    prominence : minimum peak prominence relative to the largest power in range.

    Returns
    -------
    ModalEstimate
        f_n by parabolic interpolation of the peak; ζ = (f₂ − f₁)/(2·f_n) from the frequencies where
        the power falls to half its peak (linear interpolation); NaN where a side never falls that far.
    """
    f = np.asarray(freq_hz, dtype=np.float64)
    mag = np.abs(np.asarray(magnitude))
    power = (mag ** 2).reshape(-1, len(f)).sum(0)
    sel = np.flatnonzero((f >= f_range[0]) & (f <= f_range[1]))
    if len(sel) < 5:
        raise InputError(f"f_range {f_range} Hz holds {len(sel)} frequency lines; widen it or record longer")
    p = power[sel]
    peaks, props = signal.find_peaks(p, prominence=prominence * p.max())
    peaks = peaks[np.argsort(-props["prominences"])][:n_peaks]
    fn, zeta = [], []
    for k in sorted(peaks):
        i = sel[k]
        if 0 < i < len(f) - 1:
            a, b, c = power[i - 1], power[i], power[i + 1]
            shift = 0.5 * (a - c) / (a - 2 * b + c) if (a - 2 * b + c) != 0 else 0.0
        else:
            shift = 0.0
        peak_f = f[i] + shift * (f[1] - f[0])
        half = power[i] / 2.0
        lo = _crossing(f, power, i, half, -1)
        hi = _crossing(f, power, i, half, +1)
        fn.append(peak_f)
        zeta.append((hi - lo) / (2.0 * peak_f))
    return ModalEstimate(np.array(fn), np.array(zeta), "peak")


def _crossing(f: NDArray, power: NDArray, i: int, level: float, step: int) -> float:
    j = i
    while 0 <= j + step < len(f) and power[j + step] > level:
        j += step
    k = j + step
    if not 0 <= k < len(f):
        return np.nan
    return float(np.interp(level, [power[k], power[j]], [f[k], f[j]]))


def lscf(freq_hz: ArrayLike, frf: ArrayLike, f_range: tuple[float, float], order: int = 24,
         max_damping: float = 0.5, min_share: float = 0.05, frf_form: str = "accelerance") -> ModalEstimate:
    """Poles by LSCF (sdypy-EMA) with a headless stabilisation check and a significance filter.

    Parameters
    ----------
    freq_hz : (n,) Hz, uniformly spaced.
    frf : (outputs, n) or (n,) complex FRF.
    f_range : (low, high) Hz fitted.
    order : highest polynomial order (sdypy ``pol_order_high``); orders from order/2 up are compared.
    max_damping : poles with larger damping ratio are dropped (not resonances).
    min_share : least share of max |H| a mode's residue term must reach.
    frf_form : "accelerance", "mobility" or "receptance" (sdypy's FRF form).
    """
    from sdypy import EMA

    f = np.asarray(freq_hz, dtype=np.float64)
    H = np.atleast_2d(np.asarray(frf, dtype=np.complex128))
    lo, hi = f_range
    if not (0 <= lo < hi <= f[-1]):
        raise InputError(f"f_range {f_range} Hz must lie within [0, {f[-1]:.4g}] Hz with low < high")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        model = EMA.Model(frf=H, freq=f, lower=lo, upper=hi, pol_order_high=int(order), frf_form=frf_form)
        model.get_poles(method="lscf", show_progress=False)
    candidates = []
    for fr, xi in zip(model.pole_freq, model.pole_xi):
        fr, xi = np.asarray(fr, dtype=float), np.asarray(xi, dtype=float)
        keep = (fr > lo) & (fr < hi) & (xi > 0) & (xi < max_damping)
        candidates.append((fr[keep], xi[keep]))
    checked = candidates[len(candidates) // 2:]
    top_f, top_x = checked[-1]
    stable_f, stable_x = [], []
    for f0, x0 in zip(top_f, top_x):
        matches = [(fr[j], xi[j]) for fr, xi in checked for j in
                   np.flatnonzero((np.abs(fr - f0) < 0.01 * f0) & (np.abs(xi - x0) < max(0.2 * x0, 0.01)))[:1]]
        if len(matches) >= 0.7 * len(checked):
            stable_f.append(float(np.median([m[0] for m in matches])))
            stable_x.append(float(np.median([m[1] for m in matches])))
    fn, zeta = _significant(f, H, (lo, hi), np.array(stable_f), np.array(stable_x), min_share)
    return ModalEstimate(fn, zeta, "lscf")


def _significant(f: NDArray, H: NDArray, band: tuple[float, float], fn: NDArray, zeta: NDArray,
                 min_share: float) -> tuple[NDArray, NDArray]:
    """The poles that carry the FRF, ascending.

    Residues of all stable poles are fitted by least squares (with a constant and a 1/s² residual
    term); a pole's share is the height of its term, |R|/|Re λ|, over max |H|. Poles are taken in
    order of share and a pole is dropped if its share is below ``min_share`` or it lies within the
    half-power band (±2·ζ·f_n, at least ±1 %) of a stronger one: over-modelling puts spurious
    poles there, and two modes that close cannot be told apart from one excitation anyway.
    """
    if len(fn) == 0:
        return fn, zeta
    sel = (f >= band[0]) & (f <= band[1]) & (f > 0)
    s = 2j * np.pi * f[sel]
    wn = 2 * np.pi * fn
    lam = -zeta * wn + 1j * wn * np.sqrt(1 - zeta ** 2)
    basis = np.concatenate([1.0 / (s[:, None] - lam), 1.0 / (s[:, None] - lam.conj()),
                            np.ones((len(s), 1)), 1.0 / s[:, None] ** 2], axis=1)
    coef, *_ = np.linalg.lstsq(basis, H[:, sel].T, rcond=None)
    k = len(fn)
    peak = np.abs(coef[:k]) / np.abs(lam.real)[:, None]          # |R|/|Re λ|: the term's height
    share = (peak / np.abs(H[:, sel]).max(axis=1)).max(axis=1)
    kept: list[int] = []
    for i in np.argsort(-share):
        if share[i] < min_share:
            break
        if all(abs(fn[i] - fn[j]) > max(2 * zeta[j], 0.01) * fn[j] for j in kept):
            kept.append(i)
    kept.sort(key=lambda i: fn[i])
    return fn[kept], zeta[kept]


def require_channels(data: Mapping[str, NDArray], channels: Sequence[str], what: str = "recording") -> None:
    """Raise InputError naming the channels ``data`` lacks."""
    missing = [c for c in channels if c not in data]
    if missing:
        raise InputError(f"{what}: missing channel(s) {', '.join(missing)}; it has {', '.join(data) or 'none'}")


def require_duration(samples: int, period_s: float, lowest_hz: float, nperseg: int, what: str = "recording") -> None:
    """Raise InputError unless ``samples`` at ``period_s`` cover MIN_PERIODS of ``lowest_hz`` and two segments."""
    duration = samples * period_s
    need = max(MIN_PERIODS / lowest_hz, 2 * nperseg * period_s)
    if duration < need:
        raise InputError(f"{what}: {samples} samples = {duration:.3g} s; the analysis needs at least {need:.3g} s "
                         f"({MIN_PERIODS} periods of {lowest_hz:g} Hz and two segments of {nperseg} samples)")


@dataclass(frozen=True)
class RecordingModal:
    """Modal analysis of a recording.

    Attributes
    ----------
    rate_hz : sampling rate.   outputs : response channels.   input : excitation channel or None.
    psd_freq_hz, psd : Welch PSD of each output, (outputs, n), unit²/Hz.
    frf : FrequencyResponse or None (no input channel).
    peak : ModalEstimate from |H| (or the summed PSD without input).
    lscf : ModalEstimate or None (needs an FRF).
    resolution : the Welch segment used and any warning about it (``resolution.choose_segment``).
    """

    rate_hz: float
    outputs: list[str]
    input: str | None
    psd_freq_hz: NDArray[np.float64]
    psd: NDArray[np.float64]
    frf: FrequencyResponse | None
    peak: ModalEstimate
    lscf: ModalEstimate | None = field(default=None)
    resolution: "Resolution | None" = field(default=None)

    @property
    def identified(self) -> ModalEstimate:
        """The LSCF modes when it found any, else the peaks."""
        return self.lscf if self.lscf is not None and len(self.lscf.natural_hz) else self.peak


def analyse_recording(data: Mapping[str, NDArray], period_s: float, outputs: Sequence[str],
                      input_channel: str | None = None, f_range: tuple[float, float] = (4.0, 200.0),
                      nperseg: int | None = None, order: int = 24, max_damping: float = 0.5,
                      input_scale: float = 1.0) -> RecordingModal:
    """PSD, FRF (with ``input_channel``), peak picking and LSCF of a recording's channels.

    Parameters
    ----------
    data : channel → samples (``read_recording``'s first value).
    period_s : s between samples.
    outputs : response channels, e.g. ("accel(x)", "accel(y)", "accel(z)").
    input_channel : excitation channel (e.g. "RPOS(0)"); without it only output spectra are used.
    f_range : Hz analysed.   order : LSCF order.
    nperseg : Welch segment, samples; None: chosen from the record's length and the modes' half-power
        bandwidths (``resolution.choose_segment``), with a warning in ``resolution`` where the record
        cannot resolve a mode's bandwidth.
    input_scale : multiplies the input (e.g. 1e-3 for a channel in mm, to give an FRF per m).

    Raises
    ------
    InputError
        For missing channels, a recording too short for ``f_range`` and ``nperseg``, or f_range
        beyond the Nyquist frequency.
    """
    wanted = list(outputs) + ([input_channel] if input_channel else [])
    require_channels(data, wanted)
    n = min(len(np.asarray(data[c])) for c in wanted)
    rate = 1.0 / period_s
    if f_range[1] >= rate / 2:
        raise InputError(f"f_range {f_range} Hz: the upper end must stay below the Nyquist frequency {rate / 2:g} Hz")
    if f_range[0] <= 0:
        raise InputError(f"f_range {f_range} Hz: the lower end must be > 0")
    y = np.array([np.asarray(data[c], dtype=np.float64)[:n] for c in outputs])
    x = None if input_channel is None else np.asarray(data[input_channel], dtype=np.float64)[:n] * input_scale

    def at(segment: int) -> RecordingModal:
        require_duration(n, period_s, f_range[0], segment)
        fp, P = psd(y, rate, segment)
        if x is None:
            return RecordingModal(rate, list(outputs), None, fp, P, None, peak_pick(fp, np.sqrt(P), f_range), None)
        H = frf_h1(x, y, rate, segment)
        return RecordingModal(rate, list(outputs), input_channel, fp, P, H, peak_pick(H.freq_hz, H.frf, f_range),
                              lscf(H.freq_hz, H.frf, f_range, order, max_damping))

    result, resolution = choose_segment(at, lambda r: (r.identified.natural_hz, r.identified.damping_ratio), n,
                                        rate, nperseg)
    return replace(result, resolution=resolution)


def quadrature_shapes(freq_hz: ArrayLike, frf: ArrayLike, natural_hz: ArrayLike) -> NDArray[np.float64]:
    """Real mode shapes by quadrature picking: Im H of each output at the line nearest each f_n.

    For light damping the imaginary part of a receptance or accelerance FRF at resonance is
    proportional to the mode shape at the response DOF (times the shape at the reference).
    Returns (k, outputs), each row scaled to a largest entry of magnitude 1.
    """
    f = np.asarray(freq_hz, dtype=np.float64)
    H = np.atleast_2d(np.asarray(frf, dtype=np.complex128))
    lines = [int(np.argmin(np.abs(f - fn))) for fn in np.atleast_1d(natural_hz)]
    shapes = np.array([H[:, i].imag for i in lines]).reshape(len(lines), H.shape[0])
    peak = np.max(np.abs(shapes), axis=1, keepdims=True)
    return shapes / np.where(peak > 0, peak, 1.0)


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
        Starting frequency, Hz (e.g. the first of ``stiffness.modes_at(robot, pose, drive="brake").frequencies_hz``).
    """
    from scipy.optimize import curve_fit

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
        raise InputError("fit_decay: no damped sinusoid fits the signal")
    return float(best[1][2]), float(best[1][1])
