"""The twin modal experiment: excite the running servo, record the accelerometer, identify, compare.

Excitation. One motor's reference gets a small band-limited random perturbation (a CONNECT
formula: the band transmission of the commanded pose plus the perturbation), the way a shaker on
one actuator would, so the excitation does not pass through the model feed-forward, which would
cancel most of the platform's response to pose commands. Meanwhile the platform drifts slowly up
and down in z across ±span/2 about the pose, so every drum turns one way throughout a pass: the
drums' Coulomb friction (0.015 N·m at the drum on the packaged robot, ≈ 0.6 N of band force,
with sticking) then is a constant torque instead of a stick–slip nonlinearity. Without the drift
the drums stick at each velocity reversal and the identified first mode moves with the
amplitude (≈ 26 Hz, ζ ≈ 0.4 at 2 µm rms instead of 15.4 Hz, ζ 0.27): the linear model cannot
describe that.

Analysis. H1 from the perturbation (m) to the accelerometer's three axes (m/s²), averaged over
the passes (pyFRF, one record per pass), then LSCF with the stabilisation check of ``modal.lscf``.

Prediction. The closed-loop model of ``closed_loop`` (platform, bands with their damping, drums
with drum and rotor inertia, the servo cascade and observer, one servo tick at a time) at the
pose; its modes with damping ratio ≤ ``max_damping`` are what the test can resolve.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np
from numpy.typing import NDArray
from scipy import signal

from ...errors import HexabandError, InputError
from ...units import pose_from_user
from .closed_loop import DampedModes, damped_modes, linear_model
from ..modal import FrequencyResponse, ModalEstimate, frf_h1, lscf, peak_pick

__all__ = ["TwinModalResult", "run_twin_modal", "OUTPUTS"]

OUTPUTS = ("accel(x)", "accel(y)", "accel(z)")


@dataclass(frozen=True)
class TwinModalResult:
    """Outcome of the twin modal experiment.

    Attributes
    ----------
    predicted : DampedModes of the closed-loop model at the pose, lightly damped ones only.
    identified : ModalEstimate by LSCF.   peak : ModalEstimate by peak picking (half power).
    frf : FrequencyResponse, accelerometer (m/s²) per m of motor reference.
    settings : the experiment's parameters, SI.
    force_range_n : (min, max) band tension seen, N.
    """

    predicted: DampedModes
    identified: ModalEstimate
    peak: ModalEstimate
    frf: FrequencyResponse
    settings: dict
    force_range_n: tuple[float, float]

    def first_mode_error(self) -> float:
        """Relative difference of the first identified and the first predicted natural frequency."""
        if len(self.identified.natural_hz) == 0 or len(self.predicted.natural_hz) == 0:
            return float("nan")
        return float(self.identified.natural_hz[0] / self.predicted.natural_hz[0] - 1.0)


def run_twin_modal(robot=None, passes: int = 40, amplitude: float = 1e-6, band_hz: tuple[float, float] = (2.0, 250.0),
                   drift_speed: float = 0.01, span: float = 0.02, motor: int = 0, seed: int = 0,
                   order: int = 24, max_damping: float = 0.5,
                   progress: Callable[[int, int], None] | None = None,
                   record_path: str | None = None) -> TwinModalResult:
    """Run the experiment on a fresh twin (see the module notes) and compare with the model.

    Parameters
    ----------
    robot : Robot, optional; default the packaged robot.
    passes : z passes (alternating up and down), each one record.
    amplitude : m, rms of the motor-reference perturbation.
    band_hz : Hz, band of the perturbation; identification runs from 2·low to 0.8·high.
    drift_speed : m/s of the z drift.   span : m of z travel about the home pose.
    motor : band index 0..5 whose reference is perturbed.   seed : random seed.
    order : LSCF order.   max_damping : largest damping ratio counted as a mode.
    progress : called with (pass done, passes).
    record_path : HDF5 file to keep the first pass in, as a recording with the perturbed motor's
        RPOS (mm: its reference, perturbation included) beside the accelerometer and the band forces
        (what ``hexaband modal FILE --input "RPOS(axis)"`` analyses).

    Raises
    ------
    HexabandError
        If a fault latches during the experiment (a band went slack: lower the amplitude).
    """
    from ... import connect
    from ...robot import load_robot
    from ...control.codes import POSE_AXES

    if passes < 2 or amplitude <= 0 or drift_speed <= 0 or span <= 0 or not 0 <= motor <= 5:
        raise InputError(f"twin modal: passes {passes} ≥ 2, amplitude {amplitude} m > 0, drift_speed "
                         f"{drift_speed} m/s > 0, span {span} m > 0 and motor {motor} in 0..5 are required")
    robot = load_robot() if robot is None else robot
    ctl = connect("sim", robot=robot)
    dt = ctl.cycle_time
    rate = 1.0 / dt
    if not 0 < band_hz[0] < band_hz[1] < rate / 2:
        raise InputError(f"band_hz {band_hz}: give 0 < low < high < {rate / 2:g} Hz")
    record_s = span / drift_speed - 0.15
    n = int(record_s / dt)
    if n < 512:
        raise InputError(f"span / drift_speed = {span / drift_speed:.3g} s per pass is too short; "
                         "give at least 0.7 s")
    tx = robot.transmission("full")
    axes = list(POSE_AXES)
    state: dict = {"w": None, "k": 0}

    def formula(apos: NDArray[np.float64]) -> float:
        pose = pose_from_user(apos[axes])
        value = tx.motor_lengths(pose)[motor] * 1e3
        w = state["w"]
        if w is not None and state["k"] < len(w):
            value += w[state["k"]] * 1e3
            state["k"] += 1
        return float(value)

    rng = np.random.default_rng(seed)
    b, a = signal.butter(4, band_hz, btype="band", fs=rate)
    home = robot.home_pose
    lift = np.array([0.0, 0.0, 1.0, 0.0, 0.0, 0.0])
    inputs, outputs = np.empty((passes, n)), np.empty((passes, len(OUTPUTS), n))
    fmin, fmax = np.inf, -np.inf
    try:
        ctl.set_connect(int(robot.axes[motor]), formula)
        ctl.enable()
        ctl.move_to(home - lift * span / 2)
        ctl.wait()
        ctl.sleep(0.2)
        for p in range(passes):
            w = signal.lfilter(b, a, rng.standard_normal(n + 3000))[3000:]
            w *= amplitude / np.std(w) * signal.windows.tukey(n, 0.1)
            ctl.move_to(home + lift * span / 2 * (1 if p % 2 == 0 else -1),
                        limits={"translation_velocity": drift_speed * 1e3})
            ctl.sleep(0.05)
            state["w"], state["k"] = w, 0
            kept = record_path is not None and p == 0
            rec = ctl.record(["time", *OUTPUTS, *(f"band_force({i + 1})" for i in range(6))]
                             + ([f"RPOS({int(robot.axes[motor])})"] if kept else []),
                             path=record_path if kept else None)
            ctl.sleep(n * dt)
            rec.stop()
            state["w"] = None
            ctl.wait()
            if ctl.faults:
                raise HexabandError("twin modal experiment stopped by a fault: "
                                    + "; ".join(str(f) for f in ctl.faults) + " (lower the amplitude)")
            data = rec.data
            inputs[p] = w[:n]
            outputs[p] = np.array([data[c][:n] for c in OUTPUTS])
            forces = np.array([data[f"band_force({i + 1})"] for i in range(6)])
            fmin, fmax = min(fmin, forces.min()), max(fmax, forces.max())
            if progress is not None:
                progress(p + 1, passes)
    finally:
        ctl.close()
    frf = frf_h1(inputs, outputs, rate, estimator="pyfrf")
    f_range = (2.0 * band_hz[0], 0.8 * band_hz[1])
    identified = lscf(frf.freq_hz, frf.frf, f_range, order=order, max_damping=max_damping)
    # Peak picking on the displacement form |H|/ω² (the accelerance of these heavily damped modes has
    # no peak of its own; half-power damping is biased above ζ ≈ 0.1 anyway).
    with np.errstate(divide="ignore", invalid="ignore"):
        receptance = np.nan_to_num(frf.frf / (2 * np.pi * frf.freq_hz) ** 2)
    peak = peak_pick(frf.freq_hz, receptance, f_range)
    predicted = damped_modes(linear_model(robot, home, "servo")).lightly_damped(max_damping)
    settings = {"passes": passes, "amplitude_m": amplitude, "band_hz": list(band_hz), "drift_speed_m_s": drift_speed,
                "span_m": span, "motor": motor, "seed": seed, "order": order, "max_damping": max_damping,
                "record_s_per_pass": n * dt, "f_range_hz": list(f_range)}
    return TwinModalResult(predicted, identified, peak, frf, settings, (float(fmin), float(fmax)))
