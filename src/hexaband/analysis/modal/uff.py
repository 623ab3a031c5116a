"""Universal files (UFF) as modal test labs export them: dataset 58 in, dataset 55 out.

Dataset 58 ("function at nodal DOF") holds one function per set: FRFs (function type 4), time
series of excitation and response (type 1), spectra and coherences. Each names its response and
reference as node and direction (1 … 6 = +X, +Y, +Z, +RX, +RY, +RZ; negative for the opposite
sense) and the quantity of its ordinate (specific data type: 8 displacement, 11 velocity,
12 acceleration, 13 excitation force, …). Dataset 55 ("data at nodes") holds one identified mode
per set: frequency, viscous damping ratio and the shape at the response nodes.

Files are read and written with pyuff; this module turns them into the arrays of ``estimation``
(Hz, s, the file's ordinate units) and checks what the analysis needs: evenly spaced abscissae,
finite values, FRFs on one frequency axis.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from ...errors import InputError

__all__ = ["FUNCTION_TYPES", "UffFunction", "read_uff", "frf_set", "time_set", "write_modes_uff"]

FUNCTION_TYPES = {0: "general", 1: "time response", 2: "auto spectrum", 3: "cross spectrum",
                  4: "frequency response function", 5: "transmissibility", 6: "coherence",
                  7: "auto correlation", 8: "cross correlation", 9: "power spectral density",
                  10: "energy spectral density", 11: "probability density function", 12: "spectrum"}
FRF_TYPE, TIME_TYPE = 4, 1
EXCITATION_FORCE = 13          # specific data type of an excitation (force) channel
_DIRECTIONS = {0: "", 1: "+X", 2: "+Y", 3: "+Z", 4: "+RX", 5: "+RY", 6: "+RZ",
               -1: "-X", -2: "-Y", -3: "-Z", -4: "-RX", -5: "-RY", -6: "-RZ"}


@dataclass(frozen=True)
class UffFunction:
    """One dataset 58 function.

    Attributes
    ----------
    name : record 1 (the test lab's function name, e.g. "FRF 1:+Z/1:+Z").
    function_type : 1 time response, 4 FRF, … (``FUNCTION_TYPES``).
    response, reference : (node, direction) of the response and reference DOF.
    ordinate_type : specific data type of the ordinate (12 acceleration, 13 excitation force, …).
    x : (n,) abscissa: Hz for spectra and FRFs, s for time series.
    data : (n,) ordinate, complex for FRFs and cross spectra, in the file's units.
    """

    name: str
    function_type: int
    response: tuple[int, int]
    reference: tuple[int, int]
    ordinate_type: int
    x: NDArray[np.float64]
    data: NDArray

    @property
    def label(self) -> str:
        """The response DOF as test labs write it: "NODE:DIR", e.g. "3:+Z"."""
        node, direction = self.response
        return f"{node}:{_DIRECTIONS.get(direction, direction)}"


def read_uff(path: str | Path) -> list[UffFunction]:
    """Every dataset 58 of a universal file (ASCII or binary), in file order.

    Raises
    ------
    InputError
        If the file is missing, unreadable, holds no dataset 58, or a function has non-finite values.
    """
    import pyuff

    path = Path(path)
    if not path.is_file():
        raise InputError(f"UFF file {path}: no such file")
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            sets = pyuff.UFF(str(path)).read_sets()
    except Exception as exc:     # pyuff raises bare Exception/ValueError/IndexError on malformed files
        raise InputError(f"UFF file {path}: not a readable universal file ({type(exc).__name__}: {exc})") from None
    sets = [sets] if isinstance(sets, dict) else list(sets)
    functions = []
    for k, s in enumerate(sets):
        if s.get("type") != 58:
            continue
        x, data = np.asarray(s.get("x", []), dtype=float), np.asarray(s.get("data", []))
        if len(x) != len(data) or len(x) < 8:
            raise InputError(f"UFF file {path}: set {k + 1} ({s.get('id1', '')!r}) has {len(data)} values on "
                             f"{len(x)} abscissae; give at least 8 of each")
        if not (np.all(np.isfinite(x)) and np.all(np.isfinite(data))):
            raise InputError(f"UFF file {path}: set {k + 1} ({s.get('id1', '')!r}) holds NaN or inf values")
        functions.append(UffFunction(str(s.get("id1", "")).strip(), int(s.get("func_type", 0)),
                                     (int(s.get("rsp_node", 0)), int(s.get("rsp_dir", 0))),
                                     (int(s.get("ref_node", 0)), int(s.get("ref_dir", 0))),
                                     int(s.get("ordinate_spec_data_type", 0)), x, data))
    if not functions:
        raise InputError(f"UFF file {path}: no dataset 58 (function at nodal DOF) found; "
                         f"it holds {len(sets)} other set(s)")
    return functions


def _even(x: NDArray[np.float64], what: str) -> float:
    """The abscissa step of an evenly spaced axis (raises InputError otherwise)."""
    step = np.diff(x)
    if np.any(step <= 0) or np.ptp(step) > 1e-6 * abs(step.mean()):
        raise InputError(f"{what}: the abscissa is not evenly spaced (steps {step.min():.6g} … {step.max():.6g}); "
                         "the analysis needs a uniform axis")
    return float(step.mean())


def frf_set(functions: list[UffFunction]) -> tuple[NDArray[np.float64], NDArray[np.complex128], list[str]]:
    """The FRFs of a file on their common frequency axis: (freq Hz, H (outputs, n), response labels)."""
    frfs = [f for f in functions if f.function_type == FRF_TYPE]
    if not frfs:
        raise InputError("UFF file: no FRF (dataset 58, function type 4)")
    f0 = frfs[0].x
    for f in frfs[1:]:
        if len(f.x) != len(f0) or not np.allclose(f.x, f0, rtol=1e-9, atol=1e-9):
            raise InputError(f"UFF file: FRF {f.name!r} has another frequency axis than {frfs[0].name!r}; "
                             "give FRFs on one axis")
    _even(f0, f"FRF {frfs[0].name!r}")
    return f0, np.array([f.data for f in frfs], dtype=np.complex128), [f.label for f in frfs]


def time_set(functions: list[UffFunction], input_label: str | None = None
             ) -> tuple[dict[str, NDArray[np.float64]], float, str | None]:
    """The time series of a file as channels: ({label: samples}, period s, excitation label or None).

    The excitation is ``input_label`` when given, else the one series whose ordinate is an
    excitation force (specific data type 13); None when there is none (output spectra only).
    """
    series = [f for f in functions if f.function_type == TIME_TYPE]
    if not series:
        raise InputError("UFF file: no time series (dataset 58, function type 1)")
    period = _even(series[0].x, f"time series {series[0].name!r}")
    data: dict[str, NDArray[np.float64]] = {}
    for f in series:
        if abs(_even(f.x, f"time series {f.name!r}") - period) > 1e-9 * period:
            raise InputError(f"UFF file: time series {f.name!r} is sampled at another rate than {series[0].name!r}")
        data[f.label] = np.real(f.data).astype(np.float64)
    if input_label is None:
        forces = [f.label for f in series if f.ordinate_type == EXCITATION_FORCE]
        input_label = forces[0] if len(forces) == 1 else None
    return data, period, input_label


def write_modes_uff(path: str | Path, natural_hz: NDArray[np.float64], damping_ratio: NDArray[np.float64],
                    labels: list[str], shapes: NDArray[np.float64], name: str = "hexaband modes") -> Path:
    """Write identified modes as dataset 55 (normal modes, one set per mode), replacing ``path``.

    Parameters
    ----------
    natural_hz, damping_ratio : (k,) Hz and viscous damping ratios.
    labels : response DOFs "NODE:DIR" (``UffFunction.label``) the shapes are given at.
    shapes : (k, len(labels)) real mode shapes (the file's units, any normalisation).
    """
    import pyuff

    path = Path(path)
    if not path.parent.is_dir():
        raise InputError(f"--out {path}: directory {path.parent} does not exist")
    codes = {v: k for k, v in _DIRECTIONS.items()}
    dofs = []
    for k, label in enumerate(labels):
        node, _, direction = label.partition(":")
        # "NODE:DIR" labels keep their DOF; other channel names (a CSV's) become scalar nodes 1, 2, ...
        dofs.append((int(node), codes.get(direction, 0)) if node.isdigit() and direction in codes else (k + 1, 0))
    nodes = sorted({n for n, _ in dofs})
    sets = []
    for k, (fn, zeta) in enumerate(zip(natural_hz, damping_ratio)):
        r = np.zeros((3, len(nodes)))
        for (node, direction), value in zip(dofs, shapes[k]):
            axis = abs(direction) - 1 if 1 <= abs(direction) <= 3 else 2   # scalar or rotation: reported as Z
            r[axis, nodes.index(node)] += np.sign(direction or 1) * value
        sets.append(pyuff.prepare_55(model_type=1, id1=name, id2=f"mode {k + 1}", id3="NONE", id4="NONE",
                                     id5="NONE", analysis_type=2, data_ch=2, spec_data_type=8, data_type=2,
                                     n_data_per_node=3, r1=r[0], r2=r[1], r3=r[2], node_nums=np.array(nodes),
                                     load_case=1, mode_n=k + 1, modal_m=0.0, freq=float(fn),
                                     modal_damp_vis=float(np.nan_to_num(zeta)), modal_damp_his=0.0))
    try:
        path.unlink(missing_ok=True)
        pyuff.UFF(str(path)).write_sets(sets, mode="add")
    except OSError as exc:
        raise InputError(f"--out {path}: cannot write: {exc.strerror}") from None
    return path
