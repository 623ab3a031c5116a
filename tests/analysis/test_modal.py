"""Modal identification: synthetic signals with known modes, clear errors for bad recordings, the
twin experiment against the closed-loop model (3 %), and the `modal` command."""

from __future__ import annotations

import json

import h5py
import numpy as np
import pytest
from scipy import signal
from typer.testing import CliRunner

from hexaband.analysis.modal import analyse_recording, frf_h1, lscf, peak_pick
from hexaband.analysis.stiffness import run_twin_modal
from hexaband.cli import app
from hexaband.errors import InputError

RATE = 1000.0
MODES = ((20.0, 0.02), (55.0, 0.03))      # Hz, damping ratio


def _synthetic(seconds: float = 60.0, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """A random force into two uncoupled unit-mass modes; the summed acceleration (accelerance)."""
    rng = np.random.default_rng(seed)
    force = rng.standard_normal(int(seconds * RATE))
    accel = np.zeros_like(force)
    for fn, zeta in MODES:
        w = 2 * np.pi * fn
        system = signal.cont2discrete(([1.0, 0.0, 0.0], [1.0, 2 * zeta * w, w * w]), 1 / RATE, method="bilinear")
        accel += signal.lfilter(np.ravel(system[0]), system[1], force)
    return force, accel


@pytest.fixture(scope="module")
def modal_signals():
    return _synthetic()


def test_lscf_and_peak_picking_find_known_modes(modal_signals):
    force, accel = modal_signals
    frf = frf_h1(force, accel[None], RATE, nperseg=4096)
    found = lscf(frf.freq_hz, frf.frf, (5.0, 150.0), order=20)
    assert len(found.natural_hz) == 2
    for (fn, zeta), f_id, z_id in zip(MODES, found.natural_hz, found.damping_ratio):
        assert f_id == pytest.approx(fn, rel=0.01)
        assert z_id == pytest.approx(zeta, rel=0.15)
    peaks = peak_pick(frf.freq_hz, frf.frf, (5.0, 150.0))
    np.testing.assert_allclose(peaks.natural_hz, [m[0] for m in MODES], rtol=0.01)
    np.testing.assert_allclose(peaks.damping_ratio, [m[1] for m in MODES], rtol=0.25)


def test_pyfrf_and_scipy_estimates_agree(modal_signals):
    force, accel = modal_signals
    n = 4096
    records = len(force) // n
    x = force[:records * n].reshape(records, n)
    y = accel[:records * n].reshape(records, 1, n)
    a = frf_h1(x, y, RATE, estimator="pyfrf")
    b = frf_h1(x, y, RATE, nperseg=n)
    band = (a.freq_hz > 10) & (a.freq_hz < 100)
    assert np.median(np.abs(a.frf[0, band] / b.frf[0, band] - 1)) < 0.05


def test_recording_analysis_and_output_only_peaks(modal_signals):
    force, accel = modal_signals
    data = {"f": force, "accel(x)": accel}
    with_input = analyse_recording(data, 1 / RATE, ["accel(x)"], "f", (5.0, 150.0), nperseg=4096, order=20)
    np.testing.assert_allclose(with_input.lscf.natural_hz, [m[0] for m in MODES], rtol=0.01)
    output_only = analyse_recording(data, 1 / RATE, ["accel(x)"], None, (5.0, 150.0), nperseg=4096)
    assert output_only.lscf is None and output_only.frf is None
    assert np.min(np.abs(output_only.peak.natural_hz - 55.0)) < 0.5


def test_missing_channels_short_records_and_bad_ranges_are_clear_errors(modal_signals):
    force, accel = modal_signals
    data = {"f": force, "accel(x)": accel}
    with pytest.raises(InputError, match=r"missing channel\(s\) accel\(y\)"):
        analyse_recording(data, 1 / RATE, ["accel(x)", "accel(y)"], "f")
    with pytest.raises(InputError, match="missing channel.*RPOS\\(0\\)"):
        analyse_recording(data, 1 / RATE, ["accel(x)"], "RPOS(0)")
    short = {k: v[:1500] for k, v in data.items()}
    with pytest.raises(InputError, match="1500 samples = 1.5 s; the analysis needs at least"):
        analyse_recording(short, 1 / RATE, ["accel(x)"], "f", (4.0, 200.0))
    with pytest.raises(InputError, match="Nyquist"):
        analyse_recording(data, 1 / RATE, ["accel(x)"], "f", (4.0, 600.0))
    with pytest.raises(InputError, match="not finite|NaN"):
        frf_h1(np.full(100, np.nan), np.zeros((1, 100)), RATE)


def _write_recording(path, data: dict[str, np.ndarray], period: float) -> None:
    """A file in the twin's HDF5 recording layout (one dataset per channel with its unit)."""
    with h5py.File(path, "w") as f:
        f.attrs["channels"] = list(data)
        f.attrs["period_s"] = period
        for name, values in data.items():
            ds = f.create_dataset(name, data=values)
            ds.attrs["unit"] = "m/s^2" if name.startswith("accel") else "N"


def test_modal_command_on_a_recording_and_its_errors(modal_signals, tmp_path):
    force, accel = modal_signals
    path = tmp_path / "rec.h5"
    _write_recording(path, {"time": np.arange(len(force)) / RATE, "band_force(1)": force, "accel(x)": accel}, 1 / RATE)
    runner = CliRunner()
    result = runner.invoke(app, ["modal", str(path), "--input", "band_force(1)", "--outputs", "accel(x)",
                                 "--f-min", "5", "--f-max", "150", "--order", "20", "--nperseg", "4096", "--out", str(tmp_path / "plots"),
                                 "--json"])
    assert result.exit_code == 0, result.output
    out = json.loads(result.stdout)
    np.testing.assert_allclose(out["lscf_hz"], [20.0, 55.0], rtol=0.01)
    assert all((tmp_path / "plots" / name).exists() for name in ("psd.png", "frf.png"))
    missing = runner.invoke(app, ["modal", str(path), "--outputs", "accel(z)", "--no-plots"])
    assert missing.exit_code == 2 and "accel(z)" in missing.output
    short = tmp_path / "short.h5"
    _write_recording(short, {"accel(x)": accel[:500]}, 1 / RATE)
    too_short = runner.invoke(app, ["modal", str(short), "--outputs", "accel(x)", "--no-plots"])
    assert too_short.exit_code == 2 and "needs at least" in too_short.output
    neither = runner.invoke(app, ["modal", "--no-plots"])
    assert neither.exit_code == 2 and "error:" in neither.output


def test_twin_first_mode_matches_the_closed_loop_model_within_3_percent():
    result = run_twin_modal(passes=40, seed=0)
    assert len(result.identified.natural_hz) >= 1
    assert abs(result.first_mode_error()) < 0.03, (result.identified.natural_hz, result.predicted.natural_hz)
    assert result.identified.damping_ratio[0] == pytest.approx(result.predicted.damping_ratio[0], rel=0.2)
    for f_id in result.identified.natural_hz:                  # every identified mode is a predicted one
        assert np.min(np.abs(result.predicted.natural_hz / f_id - 1)) < 0.03
    assert result.force_range_n[0] > 1.0                       # no band near slack: the test stays linear


def test_modal_twin_command_prints_the_stable_names(tmp_path):
    result = CliRunner().invoke(app, ["modal", "--twin", "--passes", "12", "--out", str(tmp_path), "--json"])
    assert result.exit_code == 0, result.output
    out = json.loads(result.stdout)
    for key in ("predicted_hz", "identified_hz"):
        assert out[key] and out[key] == sorted(out[key])
    assert (tmp_path / "twin_frf.png").exists()
