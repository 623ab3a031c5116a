"""`hexaband modal`: natural frequencies and damping from measurements or from the twin.

Measurements: a hexaband HDF5 recording, a universal file (UFF dataset 58: FRFs or time series, as
modal test labs export them) or a DAQ CSV (time column and named channels). ``--out FILE.uff``
writes the identified modes back as UFF dataset 55; any other ``--out`` is the plot directory.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any

import typer

from ..errors import InputError
from .common import (COMMAND, JsonOption, RobotOption, console, err_console, number, output_dir, output_file, print_json,
                     progress_bar, readable_file, robot_from_option)

if TYPE_CHECKING:
    import numpy as np

UFF_OUT = (".uff", ".unv", ".uf")
UNIT_TO_SI = {"mm": 1e-3, "m": 1.0, "deg": 3.141592653589793 / 180.0, "rad": 1.0, "N": 1.0, "m/s^2": 1.0}
HDF5_OUTPUTS = "accel(x),accel(y),accel(z)"


def register(app: typer.Typer) -> None:
    app.command(**COMMAND)(modal)


def modal(recording: Annotated[Path | None, typer.Argument(
              help="Measurement file: a hexaband HDF5 recording (.h5), a universal file (.uff, .unv: dataset 58 "
                   "FRFs or time series) or a DAQ CSV (.csv: a time column in s and named channels).",
              show_default=False)] = None,
          twin: Annotated[bool, typer.Option("--twin", help="Run the twin's excitation experiment instead of "
                                             "reading a file.")] = False,
          input_channel: Annotated[str | None, typer.Option(
              "--input", help="Excitation channel: a recording's or CSV's channel name (e.g. RPOS(0)), or a UFF "
                              "time series' NODE:DIR (default for UFF: the excitation-force series). Without "
                              "one only output spectra are analysed.", show_default=False)] = None,
          outputs: Annotated[str | None, typer.Option(
              "--outputs", help=f"Response channels, comma-separated (default: {HDF5_OUTPUTS} for a recording, "
                                "every other channel for UFF and CSV).", show_default=False)] = None,
          f_min: Annotated[float | None, typer.Option(
              help="Lowest frequency analysed, Hz (default: 4 Hz for a recording, the data's lowest line "
                   "otherwise).", show_default=False)] = None,
          f_max: Annotated[float | None, typer.Option(
              help="Highest frequency analysed, Hz (default: 200 Hz for a recording, the data's highest line "
                   "otherwise).", show_default=False)] = None,
          order: Annotated[int, typer.Option(help="LSCF polynomial order.")] = 24,
          nperseg: Annotated[int | None, typer.Option(
              help="Welch segment, samples (resolution = rate / nperseg); default: chosen from the record's "
                   "length and the modes' half-power bandwidths, with a warning where the record is too short "
                   "to resolve them.", show_default=False)] = None,
          passes: Annotated[int, typer.Option(help="Twin experiment: excitation passes.")] = 40,
          seed: Annotated[int, typer.Option(help="Twin experiment: random seed.")] = 0,
          out: Annotated[Path, typer.Option(
              "--out", help="Directory for the PNG plots, or a FILE.uff to write the identified modes to "
                            "(UFF dataset 55; the plots then go next to it).")] = Path("out/modal"),
          plots: Annotated[bool, typer.Option("--plots/--no-plots", help="Write PNG plots.")] = True,
          robot_file: RobotOption = None, json: JsonOption = False) -> None:
    """Natural frequencies and damping from measurements, or from the twin's excitation experiment.

    From a file: PSD, H1 FRF (with an excitation), half-power peaks and LSCF with a stabilisation
    check; the JSON key identified_hz holds the LSCF modes (the peaks where LSCF finds none). With
    --twin the identified modes are compared with the closed-loop model's.
    """
    if twin == (recording is not None):
        raise InputError("modal: give a measurement FILE or --twin (one of them)")
    number("--order", order, "", 2, 200)
    if nperseg is not None:
        number("--nperseg", nperseg, "samples", 16, 2 ** 24)
    for name, value in (("--f-min", f_min), ("--f-max", f_max)):
        if value is not None:
            number(name, value, "Hz", 0.0, 1e6, low_open=True)
    modes_file = out if out.suffix.lower() in UFF_OUT else None
    plot_dir = out.parent if modes_file is not None else out
    if modes_file is not None:
        output_file("--out", modes_file)
    elif plots:
        output_dir("--out", plot_dir)
    if twin:
        if modes_file is not None:
            raise InputError(f"--out {out}: UFF modes are written for measurement files; with --twin give a "
                             "plot directory")
        number("--passes", passes, "", 2, 10_000)
        _modal_twin(passes, seed, order, plot_dir, plots, robot_file, json)
        return
    readable_file("FILE", recording)
    names = [c.strip() for c in outputs.split(",") if c.strip()] if outputs else None
    from ..analysis.modal.measured import is_measured_file

    if is_measured_file(recording):
        payload = _modal_measured(recording, input_channel, names, (f_min, f_max), order, nperseg, plot_dir, plots,
                                  modes_file)
    else:
        if modes_file is not None:
            raise InputError(f"--out {out}: UFF modes are written for UFF and CSV measurements; give a plot "
                             "directory for a recording")
        payload = _modal_recording(recording, input_channel, names or HDF5_OUTPUTS.split(","),
                                   (f_min or 4.0, f_max or 200.0), order, nperseg, plot_dir, plots)
    for warning in payload["resolution"]["warnings"]:
        err_console.print(f"warning: {warning}", highlight=False)
    if json:
        print_json(payload)
    else:
        _print_measured(payload)


def _modal_twin(passes: int, seed: int, order: int, out: Path, plots: bool, robot_file, json: bool) -> None:
    from ..analysis.stiffness import OUTPUTS, run_twin_modal

    robot = robot_from_option(robot_file)
    with progress_bar("twin excitation passes", not json) as progress:
        r = run_twin_modal(robot, passes=passes, seed=seed, order=order, progress=progress)
    written: list[str] = []
    if plots:
        from ..analysis.analysis_plots import plot_frf

        written.append(str(plot_frf(r.frf, list(OUTPUTS), out / "twin_frf.png", [r.identified, r.peak],
                                    r.predicted.natural_hz, tuple(r.settings["f_range_hz"]),
                                    unit="((m/s²)/m)", title="Twin: platform acceleration per motor "
                                                          "reference excursion")))
    data = {"predicted_hz": r.predicted.natural_hz.tolist(),
            "predicted_damping_ratio": r.predicted.damping_ratio.tolist(),
            "identified_hz": r.identified.natural_hz.tolist(),
            "identified_damping_ratio": r.identified.damping_ratio.tolist(),
            "peak_hz": r.peak.natural_hz.tolist(), "peak_damping_ratio": r.peak.damping_ratio.tolist(),
            "first_mode_error_percent": 100 * r.first_mode_error(), "band_force_range_n": list(r.force_range_n),
            "settings": r.settings, "plots": written}
    if json:
        print_json(data)
        return
    console.print("twin modal experiment (servo running, one motor's reference perturbed, slow z drift)")
    console.print(f"predicted (closed-loop model): {_modes_text(r.predicted.natural_hz, r.predicted.damping_ratio)}")
    console.print(f"identified (LSCF):            {_modes_text(r.identified.natural_hz, r.identified.damping_ratio)}")
    console.print(f"identified (peak, half power): {_modes_text(r.peak.natural_hz, r.peak.damping_ratio)}")
    console.print(f"first mode: {data['first_mode_error_percent']:+.2f} % (identified vs predicted); band forces "
                  f"{r.force_range_n[0]:.2f}..{r.force_range_n[1]:.2f} N")
    for path in written:
        console.print(f"wrote {path}")


def _modes_text(fn: "np.ndarray", zeta: "np.ndarray") -> str:
    return ", ".join(f"{f:.2f} Hz (ζ {z:.3f})" for f, z in zip(fn, zeta)) or "none"


def _estimates(peak, lscf) -> dict[str, Any]:
    """The JSON keys of identified modes: identified_* (LSCF, else peaks), lscf_* and peak_*."""
    best = lscf if lscf is not None and len(lscf.natural_hz) else peak
    return {"identified_hz": best.natural_hz.tolist(), "identified_damping_ratio": best.damping_ratio.tolist(),
            "identified_method": best.method,
            "peak_hz": peak.natural_hz.tolist(), "peak_damping_ratio": peak.damping_ratio.tolist(),
            "lscf_hz": None if lscf is None else lscf.natural_hz.tolist(),
            "lscf_damping_ratio": None if lscf is None else lscf.damping_ratio.tolist()}


def _plots(out: Path, freq, psd, frf, names: list[str], peak, lscf, f_range, frf_unit: str, psd_unit: str,
           title: str) -> list[str]:
    from ..analysis.analysis_plots import plot_frf, plot_psd

    written = []
    if psd is not None:
        written.append(str(plot_psd(freq, psd, names, out / "psd.png", peak, unit=psd_unit,
                                    title=f"{title}: output spectra")))
    if frf is not None:
        written.append(str(plot_frf(frf, names, out / "frf.png", [e for e in (lscf, peak) if e is not None], None,
                                    f_range, unit=frf_unit, title=f"{title}: FRF")))
    return written


def _modal_recording(path: Path, input_channel: str | None, names: list[str], f_range: tuple[float, float],
                     order: int, nperseg: int | None, out: Path, plots: bool) -> dict[str, Any]:
    from ..analysis.modal import analyse_recording
    from ..sim.recording import read_recording

    try:
        data, units, period = read_recording(path)
    except (OSError, KeyError, ValueError) as exc:
        raise InputError(f"recording {path}: cannot read it as a hexaband HDF5 recording ({exc}); UFF and CSV "
                         "files need the suffix .uff, .unv or .csv") from None
    scale = UNIT_TO_SI.get(units.get(input_channel, ""), 1.0) if input_channel else 1.0
    result = analyse_recording(data, period, names, input_channel, f_range, nperseg=nperseg, order=order,
                               input_scale=scale)
    written = _plots(out, result.psd_freq_hz, result.psd, result.frf, names, result.peak, result.lscf, f_range,
                     f"(({units.get(names[0], 'unit')})/({units.get(input_channel, 'unit')}))",
                     f"(({units.get(names[0], 'unit')})²/Hz)", path.name) if plots else []
    n = min(len(data[c]) for c in names)
    return {"file": str(path), "source": "hdf5", "samples": n, "duration_s": n * period, "rate_hz": result.rate_hz,
            "outputs": names, "input": input_channel, "f_range_hz": list(f_range),
            **_estimates(result.peak, result.lscf), "resolution": result.resolution.as_dict(), "plots": written}


def _modal_measured(path: Path, input_channel: str | None, names: list[str] | None,
                    f_range: tuple[float | None, float | None], order: int, nperseg: int | None, out: Path, plots: bool,
                    modes_file: Path | None) -> dict[str, Any]:
    from ..analysis.modal.measured import analyse_measured
    from ..analysis.modal.uff import write_modes_uff

    r = analyse_measured(path, input_channel, names, f_range, nperseg, order)
    written = _plots(out, r.psd_freq_hz, r.psd, r.frf, r.outputs, r.peak, r.lscf, r.f_range_hz,
                     "((response unit)/(excitation unit))", "((response unit)²/Hz)", path.name) if plots else []
    payload = {"file": str(path), "source": r.source, "rate_hz": r.rate_hz, "outputs": r.outputs, "input": r.input,
               "f_range_hz": list(r.f_range_hz), **_estimates(r.peak, r.lscf), "resolution": r.resolution.as_dict(),
               "plots": written}
    shapes = r.shapes
    if shapes is not None:
        payload["mode_shapes"] = [dict(zip(r.outputs, row.tolist())) for row in shapes]
    if modes_file is not None:
        if shapes is None:
            raise InputError(f"--out {modes_file}: mode shapes need an FRF; give --input, the excitation channel")
        best = r.identified
        written_modes = write_modes_uff(modes_file, best.natural_hz, best.damping_ratio, r.outputs, shapes,
                                        name=f"modes of {path.name}")
        payload["modes_file"] = str(written_modes)
    return payload


def _print_measured(p: dict[str, Any]) -> None:
    head = f"{p['file']} ({p['source']})"
    if p.get("rate_hz"):
        head += f": sampled at {p['rate_hz']:g} Hz"
    console.print(head + f", outputs {', '.join(p['outputs'])}"
                  + (f", input {p['input']}" if p["input"] else " (FRFs from the file)" if p["source"] == "uff-frf"
                     else " (no input: output spectra only)"), highlight=False)
    import numpy as np

    res = p["resolution"]
    if res["nperseg"]:
        how = ", chosen from the record and the modes' bandwidths" if res["automatic"] else ""
        console.print(f"resolution {res['resolution_hz']:.3g} Hz (Welch segment {res['nperseg']} samples{how})",
                      highlight=False)
    console.print(f"peaks (half power): {_modes_text(np.array(p['peak_hz']), np.array(p['peak_damping_ratio']))}")
    if p["lscf_hz"] is not None:
        console.print(f"LSCF:               {_modes_text(np.array(p['lscf_hz']), np.array(p['lscf_damping_ratio']))}")
    if "modes_file" in p:
        console.print(f"wrote the identified modes (UFF dataset 55) to {p['modes_file']}", highlight=False)
    for path in p["plots"]:
        console.print(f"wrote {path}", highlight=False)
