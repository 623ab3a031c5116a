"""Public names of a package that load on first use (PEP 562).

A package whose ``__init__`` imports every subpackage makes each import of one light part pay for all
of them: a sweep's worker process that only runs the accuracy map would import scipy.signal, the
modal analysis and the acceleration range before its first run. A package built with ``lazy_exports``
imports a submodule when one of its names is first read, then keeps the value as a plain attribute.
"""

from __future__ import annotations

import sys
from importlib import import_module
from typing import Any, Callable

__all__ = ["lazy_exports"]


def lazy_exports(package: str, sources: dict[str, str]) -> tuple[Callable[[str], Any], Callable[[], list[str]]]:
    """The module-level ``__getattr__`` and ``__dir__`` of ``package``.

    Parameters
    ----------
    package : str
        The package's ``__name__``.
    sources : dict
        Public name → the module that defines it, relative to ``package`` (``".accel"``).

    Returns
    -------
    (__getattr__, __dir__)
        Assign both at module level in the package's ``__init__``.
    """

    def __getattr__(name: str) -> Any:
        if name not in sources:
            raise AttributeError(f"module {package!r} has no attribute {name!r}")
        value = getattr(import_module(sources[name], package), name)
        setattr(sys.modules[package], name, value)
        return value

    def __dir__() -> list[str]:
        return sorted(set(vars(sys.modules[package])) | set(sources))

    return __getattr__, __dir__
