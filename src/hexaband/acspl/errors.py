"""ACSPL+ errors: compile errors with buffer, line and column; runtime errors that stop one buffer."""

from __future__ import annotations

# Error codes: the one table of controller facts.
from ..control.codes import (ARGUMENT_MISSING, BAD_ARGUMENT, COMMAND_REFUSED, DIVISION_BY_ZERO,  # noqa: F401
                             DUPLICATE_NAME, ERROR_TEXT as CODES, INDEX_OUT_OF_RANGE, MATH_DOMAIN, MOTION_IN_PROGRESS,
                             MOTOR_DISABLED, READ_ONLY, RETURN_WITHOUT_CALL, SYNTAX, UNBALANCED_BLOCK,
                             UNDEFINED_VARIABLE, UNKNOWN_LABEL, PROGRAM_TOO_LARGE, COMPILE_TIME_LIMIT,
                             CYCLE_BUDGET, EXPRESSION_TOO_DEEP, CALL_TOO_DEEP)
from ..errors import ControllerRefused, HexabandError

__all__ = ["AcsplError", "CompileError", "RuntimeFault", "CODES"]


class AcsplError(ControllerRefused):
    """An ACSPL+ error with its code and where it happened.

    Attributes
    ----------
    code : int
        Controller-style error code (``?NNNN`` on the link).
    buffer : int or None
    line, column : int
        1-based position in the program text (0 when unknown).
    """

    def __init__(self, code: int, message: str, buffer: int | None = None, line: int = 0, column: int = 0):
        self.code = code
        self.buffer = buffer
        self.line = line
        self.column = column
        self.detail = message
        where = []
        if buffer is not None:
            where.append(f"buffer {buffer}")
        if line:
            where.append(f"line {line}" + (f", column {column}" if column else ""))
        prefix = f"{', '.join(where)}: " if where else ""
        self.reason = f"{prefix}{message}"
        HexabandError.__init__(self, f"?{code} {prefix}{message}")   # the controller's own message form

    def located(self, buffer: int | None = None, line: int | None = None, column: int | None = None) -> "AcsplError":
        """The same error with its position filled in where it was missing."""
        return type(self)(self.code, self.detail, self.buffer if self.buffer is not None else buffer,
                          self.line or (line or 0), self.column or (column or 0))


class CompileError(AcsplError):
    """The program text cannot be compiled."""


class RuntimeFault(AcsplError):
    """A running program hit an error; its buffer stops, the controller goes on."""
