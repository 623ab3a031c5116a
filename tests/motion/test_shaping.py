"""Input shapers: impulse formulas, the residual-vibration function, and shaping sampled trajectories."""

from __future__ import annotations

import math

import numpy as np
import pytest

from hexaband import InputError
from hexaband.motion import apply_shaper, residual_vibration, shaper


@pytest.mark.parametrize("kind", ["zv", "zvd", "ei"])
@pytest.mark.parametrize("zeta", [0.0, 0.05, 0.2])
def test_amplitudes_sum_to_one_and_times_span_the_damped_period(kind, zeta):
    f = 31.4
    a, t = shaper(kind, f, zeta)
    assert a.sum() == pytest.approx(1.0, abs=1e-15) and np.all(a > 0)
    t_d = 1.0 / (f * math.sqrt(1 - zeta**2))
    assert t[0] == 0.0 and np.all(np.diff(t) > 0)
    assert t[-1] == pytest.approx(t_d / 2 if kind == "zv" else t_d)


def test_zv_and_zvd_formulas():
    zeta, f = 0.1, 20.0
    k = math.exp(-zeta * math.pi / math.sqrt(1 - zeta**2))
    a, _ = shaper("zv", f, zeta)
    assert a == pytest.approx(np.array([1, k]) / (1 + k))
    a, _ = shaper("zvd", f, zeta)
    assert a == pytest.approx(np.array([1, 2 * k, k * k]) / (1 + k) ** 2)
    a, _ = shaper("ei", f, 0.0)       # undamped EI: [(1+V)/4, (1−V)/2, (1+V)/4]
    assert a == pytest.approx([1.05 / 4, 0.95 / 2, 1.05 / 4])


@pytest.mark.parametrize("zeta", [0.0, 0.03, 0.12])
def test_residual_vibration_at_the_design_frequency(zeta):
    f = 31.4
    for kind in ("zv", "zvd"):
        assert residual_vibration(*shaper(kind, f, zeta), f, zeta) < 1e-12
    ei = residual_vibration(*shaper("ei", f, zeta), f, zeta)     # EI keeps its tolerance V = 5 %
    assert ei == pytest.approx(0.05, abs=1e-12) if zeta == 0 else 0.0 < ei <= 0.05 + 1e-9
    assert residual_vibration([1.0], [0.0], f, zeta) == pytest.approx(1.0)    # the unshaped command


def test_robustness_order_zv_zvd_ei():
    """±20 % frequency error: ZVD and EI leave less than ZV (the point of the derivative constraint)."""
    f, zeta = 31.4, 0.05
    off = np.array([0.8, 1.2]) * f
    v = {kind: residual_vibration(*shaper(kind, f, zeta), off, zeta) for kind in ("zv", "zvd", "ei")}
    assert v["zv"].shape == (2,)
    assert np.all(v["zvd"] < v["zv"]) and np.all(v["ei"] < v["zv"])
    assert np.all(v["zv"] < 1.0)


def test_residual_vibration_matches_a_simulated_oscillator():
    """The formula against a damped oscillator excited by the impulses, integrated exactly."""
    f, zeta = 25.0, 0.08
    a, t = shaper("zv", f * 1.1, zeta)          # deliberately off design: some vibration remains
    w, wd = 2 * math.pi * f, 2 * math.pi * f * math.sqrt(1 - zeta**2)
    end = t[-1]
    # Impulse responses superposed at t_end: x = Σ A e^{-ζω(T−t_i)} sin(ω_d (T−t_i)), v likewise.
    tau = end - t
    x = np.sum(a * np.exp(-zeta * w * tau) * np.sin(wd * tau))
    v = np.sum(a * np.exp(-zeta * w * tau) * (wd * np.cos(wd * tau) - zeta * w * np.sin(wd * tau)))
    amplitude = math.hypot(x * wd, v + zeta * w * x) / wd           # of the free decay after T
    assert residual_vibration(a, t, f, zeta) == pytest.approx(amplitude, rel=1e-9)


def test_bad_arguments_name_what_is_wrong():
    with pytest.raises(InputError, match="kind"):
        shaper("zvdd", 10.0, 0.0)
    with pytest.raises(InputError, match="freq_hz"):
        shaper("zv", -1.0, 0.0)
    with pytest.raises(InputError, match="damping"):
        shaper("zv", 10.0, 1.0)
    with pytest.raises(InputError, match="times_s"):
        residual_vibration([0.5, 0.5], [0.1, 0.0], 10.0)


def test_apply_shaper_keeps_the_ends_and_straight_lines():
    dt = 1e-3
    s = np.linspace(0, 1, 301) ** 2 * (3 - 2 * np.linspace(0, 1, 301))      # rest to rest
    start, end = np.array([0.0, 0.0, -0.6, 0.0, 0.0, 0.0]), np.array([0.03, -0.01, -0.58, 0.1, 0.0, -0.05])
    poses = start + s[:, None] * (end - start)
    a, t = shaper("zvd", 31.4, 0.1)
    shaped = apply_shaper(poses, dt, a, t)
    assert len(shaped) == len(poses) + math.ceil(t[-1] / dt - 1e-9)
    assert np.allclose(shaped[0], start) and np.allclose(shaped[-1], end)
    # Every shaped pose stays on the segment start → end.
    along = (shaped - start) @ (end - start) / ((end - start) @ (end - start))
    assert np.allclose(shaped, start + along[:, None] * (end - start), atol=1e-15)
    assert np.all(np.diff(along) >= -1e-15)
    # A convex combination of delayed copies: the peak speed does not grow.
    assert np.abs(np.diff(shaped, axis=0)).max() <= np.abs(np.diff(poses, axis=0)).max() + 1e-15
