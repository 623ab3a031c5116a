"""Sample data shipped with hexaband (small files), and the seeded generator that made them.

``hexaband sample-data`` copies them into a directory (default ``sample-data``) so that the docs'
commands run as written; ``hexaband sample-data --regenerate`` makes them again with
``generate_samples`` (same seeds, same robot: the same numbers up to the twin's floating point).

=================  ==========================================================================
``run.h5``         a twin recording (HDF5) of one pass of the twin modal experiment: band 1's
                   motor reference perturbed (``RPOS(0)``, mm) and the accelerometer
                   (``accel(x|y|z)``, m/s²), 1 kHz, 6 s, while the platform drifts 25 mm in z
``lab.uff``        a universal file (dataset 58b) of the twin experiment's FRFs, averaged over
                   its passes: accelerometer x, y, z (nodes 1:+X, 1:+Y, 1:+Z, m/s²) per m of
                   motor reference (node 101:+Z), 4 … 200 Hz
``daq.csv``        a DAQ export of a shaker test on a two-mode structure (12 Hz ζ 0.05, 47 Hz
                   ζ 0.03): columns ``time`` (s), ``force`` (N), ``acc1`` (m/s²), 250 Hz, 32 s
``measured.csv``   tracker measurements of a perturbed ("as built") packaged robot: encoder
                   counts and the measured pose of 40 poses (10 µm, 20 µrad noise), the
                   columns of ``analysis.calibration.files``
``move.prg``       an ACSPL+ program (written, not generated): enable, 20 mm along x and back,
                   for ``hexaband acspl run``
=================  ==========================================================================
"""

from __future__ import annotations

import shutil
from importlib.resources import files
from pathlib import Path

import numpy as np

from ..errors import InputError

__all__ = ["SAMPLES", "sample_path", "copy_samples", "generate_samples", "write_shaker_csv"]

GENERATED = ("run.h5", "lab.uff", "daq.csv", "measured.csv")
SAMPLES = GENERATED + ("move.prg",)
DAQ_MODES = ((12.0, 0.05, 1.0), (47.0, 0.03, 0.6))      # (Hz, damping ratio, gain) of the shaker test
DAQ_RATE, DAQ_SECONDS = 250.0, 32.0                      # 4 ms steps: exact in the CSV's decimal text
SEED = 0
PASSES, SPAN, DRIFT = 12, 0.025, 0.004                   # twin experiment: passes of 6.1 s, 25 mm at 4 mm/s


def sample_path(name: str) -> Path:
    """The packaged file ``name`` (one of SAMPLES)."""
    if name not in SAMPLES:
        raise InputError(f"sample {name!r}: not shipped; the samples are {', '.join(SAMPLES)}")
    return Path(str(files(__package__).joinpath(name)))


def copy_samples(directory: str | Path) -> list[Path]:
    """Copy every packaged sample into ``directory`` (created); the paths written."""
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    return [Path(shutil.copyfile(sample_path(name), directory / name)) for name in SAMPLES]


def _keep_channels(path: Path, names: tuple[str, ...]) -> None:
    """Rewrite a recording with only ``names``, compressed (the layout ``read_recording`` reads)."""
    import h5py

    from ..control.recording import read_recording

    data, units, period = read_recording(path)
    with h5py.File(path, "w") as f:
        f.attrs["channels"] = list(names)
        f.attrs["period_s"] = period
        for name in names:
            f.create_dataset(name, data=data[name], compression="gzip", shuffle=True).attrs["unit"] = units[name]


def _twin_experiment(directory: Path, robot) -> list[Path]:
    """run.h5 and lab.uff from one run of the twin modal experiment (slow drift keeps the drums turning)."""
    import pyuff

    from ..analysis.stiffness import OUTPUTS, run_twin_modal

    run = directory / "run.h5"
    run.unlink(missing_ok=True)
    result = run_twin_modal(robot, passes=PASSES, span=SPAN, drift_speed=DRIFT, seed=SEED, record_path=str(run))
    _keep_channels(run, ("time", "RPOS(0)", *OUTPUTS))
    f, H = result.frf.freq_hz, result.frf.frf
    keep = (f >= 4.0) & (f <= 200.0)
    lab = directory / "lab.uff"
    lab.unlink(missing_ok=True)
    # Binary (58b, double precision): an ASCII abscissa rounds the line spacing to uneven steps.
    sets = [pyuff.prepare_58(binary=1, func_type=4, rsp_node=1, rsp_dir=k + 1, ref_node=101, ref_dir=3,
                             data=H[k, keep], x=f[keep], id1=f"twin FRF accel {axis} / motor 1 reference",
                             rsp_ent_name="platform", ref_ent_name="motor 1", abscissa_spec_data_type=18,
                             ordinate_spec_data_type=12, orddenom_spec_data_type=8)
            for k, axis in enumerate("xyz")]
    pyuff.UFF(str(lab)).write_sets(sets, mode="add")
    return [run, lab]


def write_shaker_csv(path: Path, modes: tuple[tuple[float, float, float], ...], seconds: float, rate: float,
                     seed: int, fmt: str = "%.7g") -> Path:
    """A DAQ CSV of a shaker test: white-noise force (N, seeded) and the acceleration (m/s²) of the sum
    of ``modes`` (Hz, damping ratio, gain) it excites; columns ``time``, ``force``, ``acc1``.

    Zero-order hold maps the poles exactly (z = e^{sT}), so the file's modes are the given frequencies
    and damping ratios, where a bilinear map would warp both near the Nyquist frequency.
    """
    from scipy import signal

    n = int(round(rate * seconds))
    force = np.random.default_rng(seed).normal(0.0, 1.0, n)
    acc = np.zeros(n)
    for fn, zeta, gain in modes:
        w = 2 * np.pi * fn
        b, a, _ = signal.cont2discrete(([gain, 0.0, 0.0], [1.0, 2 * zeta * w, w * w]), 1 / rate, method="zoh")
        acc += signal.lfilter(np.ravel(b), np.ravel(a), force)
    np.savetxt(path, np.c_[np.arange(n) / rate, force, acc], delimiter=",", header="time,force,acc1", comments="",
               fmt=fmt)
    return path


def _daq_csv(path: Path) -> Path:
    """The shipped shaker test: DAQ_MODES at DAQ_RATE for DAQ_SECONDS."""
    return write_shaker_csv(path, DAQ_MODES, DAQ_SECONDS, DAQ_RATE, SEED)


def _measured_csv(path: Path, robot) -> Path:
    from ..analysis.calibration import synthetic_case
    from ..analysis.calibration.files import write_measurements

    case = synthetic_case(robot, n_poses=40, seed=SEED)
    write_measurements(path, case.measurements.counts, case.measurements.poses)
    return path


def generate_samples(directory: str | Path, robot=None) -> list[Path]:
    """Make every sample again into ``directory`` (created) from the packaged robot; the paths written
    (the program file, being source, is copied).

    ``run.h5`` and ``lab.uff`` run the twin (seconds of CPU once the kernels are compiled); the
    two CSV files are computed. Seeded: the same call gives the same files.
    """
    from ..robot import load_robot

    robot = load_robot() if robot is None else robot
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    written = [*_twin_experiment(directory, robot), _daq_csv(directory / "daq.csv"),
               _measured_csv(directory / "measured.csv", robot)]
    programs = [name for name in SAMPLES if name not in GENERATED]
    if directory.resolve() != sample_path(programs[0]).parent.resolve():
        written += [Path(shutil.copyfile(sample_path(name), directory / name)) for name in programs]
    return written
