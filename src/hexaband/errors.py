"""The one exception hierarchy of hexaband: every error a user can meet derives from HexabandError."""

from __future__ import annotations

__all__ = ["HexabandError", "ConfigError", "UnreachablePoseError", "InputError", "ControllerRefused", "ArgumentRefused"]


class HexabandError(Exception):
    """Root of all hexaband errors.

    Every subclass survives pickling (a worker process's error reaches the parent intact): the
    arguments a subclass was built with are kept and rebuild it, whatever its ``__init__`` takes,
    and the attributes it set are restored on top.
    """

    def __new__(cls, *args, **kwargs):
        self = super().__new__(cls, *args)
        self._init_args = (args, kwargs)
        return self

    def __reduce__(self):
        args, kwargs = getattr(self, "_init_args", (self.args, {}))
        return _rebuild, (type(self), args, kwargs), self.__dict__


def _rebuild(cls: type, args: tuple, kwargs: dict) -> HexabandError:
    """An error built again from the arguments it was made with (the unpickling side of __reduce__)."""
    return cls(*args, **kwargs)


class ConfigError(HexabandError):
    """A robot file (or another configuration) is invalid.

    Parameters
    ----------
    problems : list of (path, message)
        Each problem names the field path (``bands[2].thickness``) and what is wrong,
        with the value found and what is allowed.
    source : str, optional
        Where the configuration came from (a file name), for the message.
    kind : str
        What the configuration is, for the message ("robot file", "motion program").
    """

    def __init__(self, problems: list[tuple[str, str]], source: str | None = None, kind: str = "robot file"):
        self.problems = list(problems)
        self.source = source
        head = f"invalid {kind} {source}" if source else f"invalid {kind}"
        lines = [f"  {path}: {message}" if path else f"  {message}" for path, message in self.problems]
        super().__init__(head + ":\n" + "\n".join(lines))


class InputError(HexabandError, ValueError):
    """An argument has the wrong shape, is not finite, or is outside what is allowed."""


class UnreachablePoseError(HexabandError):
    """A pose breaks one or more reachability constraints; ``reasons`` lists them by name."""

    def __init__(self, message: str, reasons: list[str]):
        self.reasons = list(reasons)
        super().__init__(message + ("\n  " + "\n  ".join(self.reasons) if self.reasons else ""))


class ControllerRefused(HexabandError):
    """A controller (the twin or one over the link) refused a request, with its error code.

    Parameters
    ----------
    code : int
        The controller's error code, as a ``?NNNN`` reply carries it (texts in
        :mod:`hexaband.control.codes`).
    reason : str
        Why, naming the item, the value and what is allowed.
    """

    def __init__(self, code: int, reason: str):
        self.code = int(code)
        self.reason = reason
        self.detail = reason       # the name the twin's refusals used for it
        super().__init__(f"?{self.code}: {reason}")


class ArgumentRefused(ControllerRefused, InputError):
    """A request the controller refuses for its argument (a value out of range, a read-only variable):
    code 2034 unless another is given; also an :class:`InputError`."""

    def __init__(self, reason: str, code: int = 2034):
        ControllerRefused.__init__(self, code, reason)


class RecordingError(HexabandError):
    """A recording could not be written to its file (a full disk, an I/O error, a removed file): the
    recording has stopped, what was flushed before stays in the file, and the controller goes on.

    Attributes
    ----------
    path : str
        The file.
    cause : str
        What the operating system or HDF5 said.
    """

    def __init__(self, path: str, cause: str):
        self.path, self.cause = str(path), str(cause)
        super().__init__(f"recording to {self.path} stopped: the file cannot be written ({self.cause}); what was "
                         "flushed before stays in it, the controller goes on")

    def __reduce__(self):
        return type(self), (self.path, self.cause)
