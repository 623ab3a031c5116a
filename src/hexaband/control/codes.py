"""One table of controller facts: error codes and their texts, MERR codes, MST/FAULT/MFLAGS bits,
axis letters and the per-axis variables, read by the twin, the ACSPL+ interpreter, the server and
the client alike.

Public facts are marked as such (the SPiiPlus C library header ACSC.h for the bit values, the EPICS
motorAcsMotion driver for the codes and variables it uses); everything marked "hexaband" is this
project's own choice where no public source settles it (docs/protocol.md lists them).
"""

from __future__ import annotations

from ..errors import HexabandError, InputError
from . import faults as _faults

__all__ = ["AXIS_LETTERS", "POSE_AXES", "ERROR_TEXT", "MERR_TEXT", "FAULT_NAMES", "MST_BITS", "FAULT_BITS",
           "MFLAGS_BITS", "BITS", "AXIS_VARIABLES", "REAL_AXIS_VARIABLES", "INT_AXIS_VARIABLES",
           "WRITABLE_AXIS_VARIABLES", "PROTECTED_VARIABLES", "FIRMWARE_VERSION", "code_text", "merr_text",
           "fault_names", "error_of", "one_line", "strip_code"]

AXIS_LETTERS = "XYZTABCD"          # axes 0..7 (public: the controller's axis names)
POSE_AXES = (0, 1, 2, 4, 5, 6)     # hexaband: X Y Z A B C carry x, y, z (mm) and a, b, c (deg) in APOS
FIRMWARE_VERSION = "hexaband twin 0.1 (SPiiPlus-compatible text and binary protocol)"   # ?VR, hexaband

# ----- MST (motor state) bits: ACSC.h ACSC_MST_* ---------------------------------------------------
MST_ENABLE = 0x1
MST_INPOS = 0x10
MST_MOVE = 0x20
MST_ACC = 0x40
MST_BITS = {"ENABLE": 0, "ENABLED": 0, "INPOS": 4, "MOVE": 5, "ACC": 6}

# ----- FAULT (and FMASK) bits and their names: from the one fault table (control/faults.py) ------
FAULT_RL, FAULT_LL, FAULT_HOT, FAULT_SRL, FAULT_SLL = (_faults.bit(n) for n in ("RL", "LL", "HOT", "SRL", "SLL"))
FAULT_ENCNC, FAULT_DRIVE, FAULT_ENC, FAULT_PE = (_faults.bit(n) for n in ("ENCNC", "DRIVE", "ENC", "PE"))
FAULT_CPE, FAULT_VL, FAULT_AL, FAULT_CL, FAULT_ES = (_faults.bit(n) for n in ("CPE", "VL", "AL", "CL", "ES"))
FAULT_BAND_SLACK, FAULT_BAND_OVERLOAD = _faults.bit("BAND_SLACK"), _faults.bit("BAND_OVERLOAD")
FAULT_CONNECT = _faults.bit("CONNECT")
FAULT_NAMES = _faults.FAULT_NAMES
FAULT_BITS = {name: bit.bit_length() - 1 for bit, name in FAULT_NAMES.items()}

# ----- MFLAGS bits: #DEFCON is bit 17 (public, ACSPL+ reference); others are not modelled ----------
MFLAGS_DEFCON = 1 << 17
MFLAGS_BITS = {"DUMMY": 0, "OPEN": 1, "MICRO": 2, "HOME": 3, "STEPPER": 4, "DEFCON": 17}   # motorAcsMotion Driver.h

# ----- PST (program state of a buffer) bits: ACSC.h ACSC_PST_* -------------------------------------
PST_COMPILED, PST_RUN, PST_AUTO = 0x1, 0x2, 0x80
PST_BITS = {"COMPILED": 0, "RUN": 1, "SUSPEND": 2, "DEBUG": 5, "AUTO": 7}

# ----- IST (index and mark state) bits: ACSC.h ACSC_IST_*; the band axes have no index or mark -----
IST_BITS = {"IND": 0, "IND2": 1, "MARK": 2, "MARK2": 3}

# Bit names per variable, for ``VAR(a).#NAME`` in ACSPL+.
BITS = {"MST": MST_BITS, "AST": MST_BITS, "FAULT": FAULT_BITS, "FMASK": FAULT_BITS, "FDEF": FAULT_BITS,
        "MFLAGS": MFLAGS_BITS, "PST": PST_BITS, "IST": IST_BITS}

# ----- MERR codes and their texts: from the one fault table (control/faults.py) ------------------
MERR_KILLED = _faults.MERR_KILLED
MERR_RIGHT_LIMIT, MERR_LEFT_LIMIT = _faults.code("RL"), _faults.code("LL")
MERR_SOFT_RIGHT_LIMIT, MERR_SOFT_LEFT_LIMIT = _faults.code("SRL"), _faults.code("SLL")
MERR_EMERGENCY_STOP, MERR_ENCODER_FAULT = _faults.code("ES"), _faults.code("ENC")
MERR_DRIVE_FAULT = _faults.code("DRIVE")
MERR_CRITICAL_POSITION_ERROR = _faults.code("CPE")
MERR_BAND_SLACK, MERR_BAND_OVERLOAD = _faults.code("BAND_SLACK"), _faults.code("BAND_OVERLOAD")
MERR_CONNECT_FORMULA = _faults.code("CONNECT")
MERR_TEXT = _faults.MERR_TEXT

# ----- error replies ?NNNN: 1064, 2033, 3065, 3254 public; the others hexaband's numbering ----------
SYNTAX = 1001
UNKNOWN_LABEL = 1020
UNBALANCED_BLOCK = 1021
DUPLICATE_NAME = 1022
READ_ONLY = 1023
UNDEFINED_VARIABLE = 1064
MFLAGS_WHILE_ENABLED = 1078
LINE_TOO_LONG = 1098            # hexaband: a line longer than the server takes
NOT_TEXT = 1099                 # hexaband: bytes that are not UTF-8 text
ARGUMENT_MISSING = 2033
BAD_ARGUMENT = 2034
INDEX_OUT_OF_RANGE = 3041
DIVISION_BY_ZERO = 3042
MATH_DOMAIN = 3043
RETURN_WITHOUT_CALL = 3044
MOTION_IN_PROGRESS = 3065
COMMAND_REFUSED = 3100
NOT_SUPPORTED = 3101            # hexaband: a command the twin does not model (PEG, ...)
HOME_METHOD_REFUSED = 3102      # hexaband: a HOME method a band axis without limit switches cannot use
PROTECTED = 3103                # hexaband: a write refused by the server's protect mode
TOO_MANY_CONNECTIONS = 3104     # hexaband: the server's connection limit is reached
NOT_AVAILABLE = 3105            # hexaband: the back end cannot do this (see Controller.capabilities)
STARTING = 3106                 # hexaband: the twin server is still making its twin (kernels compiling)
MOTOR_DISABLED = 3254
# hexaband's limits (docs/acspl.md, "Limits"): a program too large or too slow to compile, a buffer
# that spends more than its instruction budget in one controller cycle.
PROGRAM_TOO_LARGE = 1024
COMPILE_TIME_LIMIT = 1025
EXPRESSION_TOO_DEEP = 1026      # hexaband: an expression or blocks nested deeper than the compiler takes
CYCLE_BUDGET = 3045
CALL_TOO_DEEP = 3046            # hexaband: CALL nested deeper than a buffer's return stack holds
CONNECT_DEFCON = 3320           # hexaband: CONNECT while #DEFCON is set

ERROR_TEXT = {
    SYNTAX: "syntax error", UNKNOWN_LABEL: "unknown label", UNBALANCED_BLOCK: "unbalanced block",
    DUPLICATE_NAME: "name already declared", READ_ONLY: "variable is read-only",
    UNDEFINED_VARIABLE: "undefined variable", MFLAGS_WHILE_ENABLED: "MFLAGS cannot change while the motor is enabled",
    LINE_TOO_LONG: "line longer than 4096 characters", NOT_TEXT: "bytes that are not UTF-8 text",
    ARGUMENT_MISSING: "argument missing", BAD_ARGUMENT: "bad argument", INDEX_OUT_OF_RANGE: "index out of range",
    DIVISION_BY_ZERO: "division by zero", MATH_DOMAIN: "argument outside the function's domain",
    RETURN_WITHOUT_CALL: "RET without CALL", MOTION_IN_PROGRESS: "motion in progress",
    COMMAND_REFUSED: "command refused", NOT_SUPPORTED: "command not supported by the twin",
    HOME_METHOD_REFUSED: "homing method needs limit switches or an index the band axis does not have",
    PROTECTED: "write refused: the server protects safety masks and configuration",
    TOO_MANY_CONNECTIONS: "too many connections", NOT_AVAILABLE: "not available on this back end",
    STARTING: "the controller is starting (its kernels compile on the first start after installing); ask again",
    MOTOR_DISABLED: "motor must be enabled", PROGRAM_TOO_LARGE: "program too large",
    COMPILE_TIME_LIMIT: "program takes too long to compile",
    EXPRESSION_TOO_DEEP: "expression or blocks nested too deeply", CALL_TOO_DEEP: "CALL nested too deeply",
    CYCLE_BUDGET: "instruction budget of one controller cycle exceeded", CONNECT_DEFCON: "CONNECT refused while MFLAGS.#DEFCON is 1",
}

# ----- per-axis variables ----------------------------------------------------------------------------
# Reals in user units (mm, deg, mm/s, ...). EPOS/F2POS/ROFFS/EOFFS/E2OFFS/E_AOFFS/STEPF/EFAC/E2FAC/XVEL/XACC
# are the ones EPICS motorAcsMotion polls (public names); what the twin gives for each is in docs/protocol.md.
# AIN(n) is the controller's analog input n (public name), indexed as an axis variable is: on the twin
# AIN(0) carries the temperature sensor, conditioned to read °C (hexaband's choice), the rest read 0.
REAL_AXIS_VARIABLES = ("APOS", "RPOS", "FPOS", "FVEL", "PE", "VEL", "ACC", "DEC", "JERK", "KDEC", "SLLIMIT",
                       "SRLIMIT", "CERRV", "TARGRAD", "EFAC", "E2FAC", "STEPF", "EPOS", "F2POS", "ROFFS", "EOFFS",
                       "E2OFFS", "E_AOFFS", "XVEL", "XACC", "RVEL", "RACC", "AIN")
INT_AXIS_VARIABLES = ("MST", "AST", "FAULT", "FMASK", "FDEF", "MERR", "MFLAGS", "MFLAGSX", "E_TYPE", "E2_TYPE",
                      "PST")
# Servo tuning, drive and index settings that controller programs write (the older EPICS driver's
# SPiiPlus_EPICS.prg sets all of these): public names; the twin stores them per axis and reads them
# back, and its servo does not use them (hexaband). IST/IND: no index on a band axis.
TUNING_AXIS_VARIABLES = ("SLPKP", "SLVKP", "SLVKI", "SLVLI", "SLVSOF", "SLVSOFD", "SLAFF", "SLFRC", "SLFRCD",
                         "SLIOFFS", "SLZFF", "SLDZMAX", "SLDZMIN", "SLCPRD", "DCOM", "XCURV", "XCURI", "XRMS",
                         "XRMST", "CERRI", "CERRA", "SETTLE", "IST", "IND")
AXIS_VARIABLES = frozenset(REAL_AXIS_VARIABLES + INT_AXIS_VARIABLES + TUNING_AXIS_VARIABLES)
WRITABLE_AXIS_VARIABLES = frozenset({"VEL", "ACC", "DEC", "JERK", "KDEC", "SLLIMIT", "SRLIMIT", "CERRV", "TARGRAD",
                                     "FMASK", "FDEF", "XVEL", "XACC", *TUNING_AXIS_VARIABLES})
# What ``sim-server --protect`` refuses from the network: safety masks and configuration.
PROTECTED_VARIABLES = frozenset({"FMASK", "FDEF", "SLLIMIT", "SRLIMIT", "CERRV", "XVEL", "XACC", "EFAC", "E2FAC",
                                 "MFLAGS", "MFLAGSX"})


def code_text(code: int) -> str:
    """The text of an error code ``?NNNN``; ``unknown error code NNNN`` for a code nobody defines."""
    return ERROR_TEXT.get(int(code)) or f"unknown error code {code}"


def merr_text(code: int) -> str:
    """What a MERR code means ("" for 0; a refused command's code, which the twin stores in MERR, has
    its error text; ``MERR NNNN`` for one the twin never stores)."""
    return MERR_TEXT.get(int(code)) or ERROR_TEXT.get(int(code)) or ("" if not code else f"MERR {code}")


fault_names = _faults.fault_names


def one_line(text: str) -> str:
    """A message with its line breaks replaced by ``; `` so that it cannot break the reply framing."""
    return "; ".join(part.strip() for part in str(text).replace("\r", "\n").split("\n") if part.strip())


def strip_code(message: str) -> str:
    """``?1064 line 1: ...`` or ``?1064: ...`` → ``line 1: ...`` (the code travels separately)."""
    text = message
    while text.startswith("?") and len(text) > 1 and text[1].isdigit():
        k = 1
        while k < len(text) and text[k].isdigit():
            k += 1
        text = text[k:].lstrip(":").lstrip()
    return text


def error_of(exc: BaseException) -> tuple[int, str]:
    """(code, one-line message) for an exception raised by a command, a query or the twin.

    Errors that carry a ``code`` (ACSPL+ errors, ControllerRefused) keep it; Python errors of an
    expression map as a running program's would; anything else is ?3100 "command refused".
    """
    code = getattr(exc, "code", None)
    if isinstance(exc, HexabandError) and isinstance(code, int):
        return code, one_line(strip_code(str(exc)))
    if isinstance(exc, ZeroDivisionError):
        return DIVISION_BY_ZERO, "division by zero"
    if isinstance(exc, IndexError):
        return INDEX_OUT_OF_RANGE, one_line(str(exc))
    if isinstance(exc, InputError):
        return BAD_ARGUMENT, one_line(str(exc))
    if isinstance(exc, RecursionError):
        return EXPRESSION_TOO_DEEP, "expression nested too deeply"
    if isinstance(exc, (ValueError, OverflowError)):
        return MATH_DOMAIN, one_line(str(exc))
    if isinstance(exc, HexabandError):
        return COMMAND_REFUSED, one_line(str(exc))
    return COMMAND_REFUSED, one_line(f"internal error: {type(exc).__name__}: {exc}")


# Every constant above is part of the table (``from hexaband.control.codes import *`` brings them all).
__all__ += sorted(name for name in dict(globals()) if name.isupper() and name not in __all__)
