"""Modal identification from a test lab's files: UFF dataset 58 (FRFs and time series, written by
pyuff and by hand in the format's fixed-column text layout), DAQ CSV, and modes written back as UFF
dataset 55. The structure has two modes, 12.0 Hz (ζ 2 %) and 47.0 Hz (ζ 1.5 %)."""

from __future__ import annotations

import json

import numpy as np
import pytest

pyuff = pytest.importorskip("pyuff")

from hexaband.analysis.modal.measured import analyse_measured  # noqa: E402
from hexaband.analysis.modal.uff import read_uff  # noqa: E402
from hexaband.errors import InputError  # noqa: E402

@pytest.fixture
def invoke():
    from typer.testing import CliRunner

    from hexaband.cli import app

    return lambda *args: CliRunner().invoke(app, [str(a) for a in args])


MODES = [(12.0, 0.02, 1.0), (47.0, 0.015, 0.6)]
RATE = 512.0


def receptance(f: np.ndarray, gains=(1.0, 1.0)) -> np.ndarray:
    """H(f) of the two-mode structure at one response DOF (m/N); ``gains`` scale each mode's residue."""
    w = 2 * np.pi * f
    return sum(g * a / ((2 * np.pi * fn) ** 2 - w ** 2 + 2j * z * 2 * np.pi * fn * w)
               for (fn, z, a), g in zip(MODES, gains))


def time_series(seconds: float = 64.0, seed: int = 0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Periodic random force (N) and the steady-state response (m) through H, sampled at RATE."""
    n = int(seconds * RATE)
    rng = np.random.default_rng(seed)
    force = rng.standard_normal(n)
    f = np.fft.rfftfreq(n, 1 / RATE)
    response = np.fft.irfft(np.fft.rfft(force) * receptance(np.where(f > 0, f, 1e-9)), n)
    return np.arange(n) / RATE, force, response


def check_modes(hz, damping=None):
    assert len(hz) == 2, hz
    np.testing.assert_allclose(sorted(hz), [12.0, 47.0], rtol=0.01)
    if damping is not None:
        np.testing.assert_allclose(np.asarray(damping)[np.argsort(hz)], [0.02, 0.015], rtol=0.25)


def write_pyuff_frfs(path, gains=((1.0, 1.0), (0.7, -0.9))):
    f = np.linspace(0.0, 100.0, 2001)[1:]
    sets = [pyuff.prepare_58(binary=0, func_type=4, rsp_node=k + 1, rsp_dir=3, ref_node=1, ref_dir=3,
                             data=receptance(f, g), x=f, id1=f"FRF {k + 1}:+Z/1:+Z", rsp_ent_name="platform",
                             ref_ent_name="shaker", abscissa_spec_data_type=18, ordinate_spec_data_type=8,
                             orddenom_spec_data_type=13)
            for k, g in enumerate(gains)]
    pyuff.UFF(str(path)).write_sets(sets, mode="add")
    return path


def test_frfs_written_by_pyuff(tmp_path):
    r = analyse_measured(write_pyuff_frfs(tmp_path / "frf.uff"))
    assert r.source == "uff-frf" and r.outputs == ["1:+Z", "2:+Z"]
    check_modes(r.identified.natural_hz, r.identified.damping_ratio)
    # Peaks are picked on power, where the 47 Hz mode of a receptance is 400× weaker: only the first shows.
    assert abs(r.peak.natural_hz[0] - 12.0) < 0.1
    # Quadrature shapes: mode 2 has opposite signs at the two nodes, mode 1 the same sign.
    shapes = r.shapes
    assert shapes[0, 0] * shapes[0, 1] > 0 and shapes[1, 0] * shapes[1, 1] < 0


def _record(values: list[float], width: int = 13, per_line: int = 6) -> list[str]:
    """Values in the format's E13.5 columns, ``per_line`` to a line."""
    return ["".join(f"{v:{width}.5E}" for v in values[i:i + per_line]) for i in range(0, len(values), per_line)]


def hand_made_58(name: str, function_type: int, node: int, ordinate_type: int, x0: float, dx: float,
                 values: np.ndarray, complex_data: bool) -> list[str]:
    """One dataset 58 in the fixed-column ASCII layout (records 1-12), as test labs export it:
    evenly spaced abscissa, single-precision data."""
    lines = ["    -1", "    58"] + [f"{name:<80}"] + ["NONE".ljust(80)] * 4
    # Record 6: (I5,I10,I5,I10,1X,10A1,I10,I4,1X,10A1,I10,I4): function, ids, response and reference DOF.
    lines.append(f"{function_type:5d}{0:10d}{0:5d}{0:10d} {'platform':<10}{node:10d}{3:4d} {'shaker':<10}{1:10d}{3:4d}")
    # Record 7: (3I10,3E13.5): data type (2 real, 5 complex single), points, even spacing, x0, dx, z.
    lines.append(f"{5 if complex_data else 2:10d}{len(values):10d}{1:10d}{x0:13.5E}{dx:13.5E}{0.0:13.5E}")
    abscissa = 18 if function_type == 4 else 17
    for spec, label in ((abscissa, "Frequency" if function_type == 4 else "Time"), (ordinate_type, "Response"),
                        (13 if function_type == 4 else 0, "Force"), (0, "NONE")):
        lines.append(f"{spec:10d}{0:5d}{0:5d}{0:5d} {label:<20} {'NONE':<20}")
    flat = np.column_stack([values.real, values.imag]).ravel() if complex_data else np.asarray(values)
    lines += _record(list(flat))
    lines.append("    -1")
    return lines


def test_a_hand_made_file_in_the_text_layout(tmp_path):
    f0, df, n = 0.05, 0.05, 2000
    f = f0 + df * np.arange(n)
    text = (hand_made_58("FRF 1:+Z/1:+Z", 4, 1, 8, f0, df, receptance(f), True)
            + hand_made_58("FRF 2:+Z/1:+Z", 4, 2, 8, f0, df, receptance(f, (0.5, 1.0)), True))
    path = tmp_path / "lab.unv"
    path.write_text("\n".join(text) + "\n", encoding="ascii")
    functions = read_uff(path)
    assert [fn.label for fn in functions] == ["1:+Z", "2:+Z"] and functions[0].ordinate_type == 8
    np.testing.assert_allclose(functions[0].x[[0, -1]], [f0, f0 + df * (n - 1)], rtol=1e-6)
    r = analyse_measured(path)
    check_modes(r.identified.natural_hz, r.identified.damping_ratio)


def test_time_series_of_excitation_and_response(tmp_path, invoke):
    t, force, response = time_series()
    text = (hand_made_58("force 1:+Z", 1, 1, 13, 0.0, 1 / RATE, force, False)
            + hand_made_58("response 2:+Z", 1, 2, 8, 0.0, 1 / RATE, response, False))
    path = tmp_path / "run.uff"
    path.write_text("\n".join(text) + "\n", encoding="ascii")
    result = invoke("modal", path, "--nperseg", "2048", "--f-min", "4", "--f-max", "100", "--no-plots", "--json")
    assert result.exit_code == 0, result.output
    out = json.loads(result.stdout)
    assert out["source"] == "uff-time" and out["input"] == "1:+Z" and out["outputs"] == ["2:+Z"]
    check_modes(out["identified_hz"], out["identified_damping_ratio"])


def test_daq_csv_and_modes_written_back_as_dataset_55(tmp_path, invoke):
    t, force, response = time_series()
    path = tmp_path / "daq.csv"
    np.savetxt(path, np.column_stack([t, force, response, 0.5 * response]), delimiter=",",
               header="time_s,force,accel_1,accel_2", comments="")
    modes = tmp_path / "modes.uff"
    result = invoke("modal", path, "--input", "force", "--nperseg", "2048", "--f-max", "100", "--out", modes,
                    "--json")
    assert result.exit_code == 0, result.output
    out = json.loads(result.stdout)
    assert out["source"] == "csv" and out["outputs"] == ["accel_1", "accel_2"]
    check_modes(out["identified_hz"], out["identified_damping_ratio"])
    assert all((tmp_path / name).exists() for name in ("psd.png", "frf.png"))
    written = pyuff.UFF(str(modes)).read_sets()
    written = [written] if isinstance(written, dict) else written
    assert [s["type"] for s in written] == [55, 55]
    np.testing.assert_allclose([s["freq"] for s in written], out["identified_hz"], rtol=1e-4)
    np.testing.assert_allclose([s["modal_damp_vis"] for s in written], out["identified_damping_ratio"], rtol=1e-4)


def test_bad_files_are_named(tmp_path):
    with pytest.raises(InputError, match="no dataset 58"):
        bad = tmp_path / "empty.uff"
        bad.write_text("hello\n", encoding="ascii")
        analyse_measured(bad)
    uneven = tmp_path / "uneven.uff"
    f = np.r_[np.linspace(1, 50, 100), np.linspace(51, 100, 300)]
    pyuff.UFF(str(uneven)).write_sets([pyuff.prepare_58(
        binary=0, func_type=4, rsp_node=1, rsp_dir=3, ref_node=1, ref_dir=3, data=receptance(f), x=f, id1="FRF",
        abscissa_spec_data_type=18, ordinate_spec_data_type=8, orddenom_spec_data_type=13)], mode="add")
    with pytest.raises(InputError, match="not evenly spaced"):
        analyse_measured(uneven)
    with pytest.raises(InputError, match="--f-min 200 Hz"):
        analyse_measured(write_pyuff_frfs(tmp_path / "frf.uff"), f_range=(200.0, None))
