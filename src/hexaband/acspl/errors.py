"""ACSPL+ errors: compile errors with buffer, line and column; runtime errors that stop one buffer."""

from __future__ import annotations

from ..errors import HexabandError

__all__ = ["AcsplError", "CompileError", "RuntimeFault", "CODES"]

# Error codes. 1064, 2033, 3065 and 3254 are public; the others are hexaband's own numbering.
SYNTAX = 1001
UNDEFINED_VARIABLE = 1064
ARGUMENT_MISSING = 2033
BAD_ARGUMENT = 2034
UNKNOWN_LABEL = 1020
UNBALANCED_BLOCK = 1021
DUPLICATE_NAME = 1022
READ_ONLY = 1023
INDEX_OUT_OF_RANGE = 3041
DIVISION_BY_ZERO = 3042
MATH_DOMAIN = 3043
RETURN_WITHOUT_CALL = 3044
MOTION_IN_PROGRESS = 3065
MOTOR_DISABLED = 3254
COMMAND_REFUSED = 3100
# hexaband's limits (docs/acspl.md, "Limits"): a program too large or too slow to compile, a
# buffer that spends more than its instruction budget in one controller cycle.
PROGRAM_TOO_LARGE = 1024
COMPILE_TIME_LIMIT = 1025
CYCLE_BUDGET = 3045

CODES = {
    SYNTAX: "syntax error", UNDEFINED_VARIABLE: "undefined variable", ARGUMENT_MISSING: "argument missing",
    BAD_ARGUMENT: "bad argument", UNKNOWN_LABEL: "unknown label", UNBALANCED_BLOCK: "unbalanced block",
    DUPLICATE_NAME: "name already declared", READ_ONLY: "variable is read-only",
    INDEX_OUT_OF_RANGE: "index out of range", DIVISION_BY_ZERO: "division by zero",
    MATH_DOMAIN: "argument outside the function's domain", RETURN_WITHOUT_CALL: "RET without CALL",
    MOTION_IN_PROGRESS: "motion in progress", MOTOR_DISABLED: "motor must be enabled",
    COMMAND_REFUSED: "command refused", PROGRAM_TOO_LARGE: "program too large",
    COMPILE_TIME_LIMIT: "program takes too long to compile",
    CYCLE_BUDGET: "instruction budget of one controller cycle exceeded",
}


class AcsplError(HexabandError):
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
        super().__init__(f"?{code} {prefix}{message}")

    def located(self, buffer: int | None = None, line: int | None = None, column: int | None = None) -> "AcsplError":
        """The same error with its position filled in where it was missing."""
        return type(self)(self.code, self.detail, self.buffer if self.buffer is not None else buffer,
                          self.line or (line or 0), self.column or (column or 0))


class CompileError(AcsplError):
    """The program text cannot be compiled."""


class RuntimeFault(AcsplError):
    """A running program hit an error; its buffer stops, the controller goes on."""
