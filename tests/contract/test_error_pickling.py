"""Every hexaband error survives a pickle round trip: a worker process's error reaches its parent whole."""

from __future__ import annotations

import importlib
import inspect
import pickle
import pkgutil

import pytest

import hexaband
from hexaband.errors import HexabandError

# Sample arguments by parameter name (what each error class's constructor takes); anything else gets a text.
SAMPLES = {"code": 3254, "line": 3, "column": 7, "buffer": 2, "problems": [("bands[0].thickness", "-1 mm: > 0")],
           "failures": [("step 2 (move)", ["band 3 at 0.5 N"])], "violations": (), "reasons": ["band 1 slack"],
           "result": {"line": 3, "column": 7}, "command": "?APOS(0)", "source": "robot.toml", "kind": "robot file"}


def _error_classes() -> list[type[HexabandError]]:
    """HexabandError and every subclass defined anywhere in the package (every module imported first)."""
    for info in pkgutil.walk_packages(hexaband.__path__, "hexaband."):
        try:
            importlib.import_module(info.name)
        except ImportError:       # an optional dependency (e.g. dask) not installed: its errors are not ours
            continue
    found, todo = [], [HexabandError]
    while todo:
        cls = todo.pop()
        if cls.__module__.startswith("hexaband") and cls not in found:
            found.append(cls)
        todo.extend(cls.__subclasses__())
    return sorted(found, key=lambda c: f"{c.__module__}.{c.__qualname__}")


def _build(cls: type[HexabandError]) -> HexabandError:
    params = [p for p in inspect.signature(cls.__init__).parameters.values()
              if p.name != "self" and p.kind not in (p.VAR_POSITIONAL, p.VAR_KEYWORD)]
    if not params:
        return cls("something went wrong")
    return cls(**{p.name: SAMPLES.get(p.name, f"the {p.name}") for p in params
                  if p.default is inspect.Parameter.empty or p.name in SAMPLES})


def test_the_package_has_its_error_classes():
    names = {c.__name__ for c in _error_classes()}
    assert {"InputError", "ConfigError", "ControllerRefused", "InfeasibleMotionError", "AcsplError",
            "LinkRefused", "ProgramRefusedError"} <= names


@pytest.mark.parametrize("cls", _error_classes(), ids=lambda c: c.__qualname__)
def test_error_survives_pickling(cls):
    error = _build(cls)
    back = pickle.loads(pickle.dumps(error))
    assert type(back) is cls
    assert str(back) == str(error) and back.args == error.args
    # Every attribute the error carries comes back (how it was built, "_init_args", is the root's own).
    assert {k: v for k, v in vars(back).items() if k != "_init_args"} == \
        {k: v for k, v in vars(error).items() if k != "_init_args"}
