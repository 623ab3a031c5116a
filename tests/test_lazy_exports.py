"""Packages whose public names load on first use: every name resolves, and a light import stays light."""

import importlib
import subprocess
import sys

import pytest

LAZY_PACKAGES = ["hexaband", "hexaband.analysis", "hexaband.analysis.stiffness"]


@pytest.mark.parametrize("package", LAZY_PACKAGES)
def test_every_public_name_resolves_and_is_listed(package):
    module = importlib.import_module(package)
    for name in module.__all__:
        assert getattr(module, name) is not None, name
        assert name in dir(module)


@pytest.mark.parametrize("package", LAZY_PACKAGES)
def test_an_unknown_name_is_an_attribute_error_naming_it(package):
    module = importlib.import_module(package)
    with pytest.raises(AttributeError, match="no_such_name"):
        getattr(module, "no_such_name")


def test_a_sweep_worker_imports_only_what_its_run_needs():
    # A process-pool worker of the accuracy map imports this module first: the modal analysis,
    # scipy.signal and the acceleration range stay unloaded, so the worker starts in about a second.
    code = ("import sys, hexaband.analysis.accuracy.map; "
            "print(sorted(m for m in ('scipy.signal', 'scipy.stats', 'hexaband.analysis.modal', "
            "'hexaband.analysis.accel', 'hexaband.analysis.stiffness.twin') if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "[]"
