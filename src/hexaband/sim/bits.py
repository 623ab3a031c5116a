"""SPiiPlus status and fault bits, error codes and axis letters used by the twin.

Bit values of MST and FAULT are those of the SPiiPlus C library header (ACSC.h); the band bits
and the codes marked "hexaband" have no controller counterpart and are this project's own.
"""

from __future__ import annotations

AXIS_LETTERS = "XYZTABCD"          # axes 0..7
POSE_AXES = (0, 1, 2, 4, 5, 6)     # X Y Z A B C carry x, y, z (mm) and a, b, c (deg) in APOS

# MST (motor state)
MST_ENABLE = 0x1
MST_INPOS = 0x10
MST_MOVE = 0x20
MST_ACC = 0x40

# FAULT (and FMASK) bits
FAULT_RL = 0x1          # right hardware limit
FAULT_LL = 0x2          # left hardware limit
FAULT_HOT = 0x10
FAULT_SRL = 0x20        # software right limit
FAULT_SLL = 0x40        # software left limit
FAULT_ENCNC = 0x80
FAULT_DRIVE = 0x200
FAULT_ENC = 0x400
FAULT_PE = 0x1000
FAULT_CPE = 0x2000      # critical position error
FAULT_VL = 0x4000
FAULT_AL = 0x8000
FAULT_CL = 0x10000
FAULT_ES = 0x10000000   # emergency stop
FAULT_BAND_SLACK = 0x100000     # hexaband: band tension below f_min
FAULT_BAND_OVERLOAD = 0x200000  # hexaband: band tension above f_max
FAULT_CONNECT = 0x400000        # hexaband: the axis's CONNECT formula failed to evaluate

FAULT_NAMES = {
    FAULT_RL: "RL", FAULT_LL: "LL", FAULT_HOT: "HOT", FAULT_SRL: "SRL", FAULT_SLL: "SLL", FAULT_ENCNC: "ENCNC",
    FAULT_DRIVE: "DRIVE", FAULT_ENC: "ENC", FAULT_PE: "PE", FAULT_CPE: "CPE", FAULT_VL: "VL", FAULT_AL: "AL",
    FAULT_CL: "CL", FAULT_ES: "ES", FAULT_BAND_SLACK: "BAND_SLACK", FAULT_BAND_OVERLOAD: "BAND_OVERLOAD",
    FAULT_CONNECT: "CONNECT",
}

# MERR codes. 5010/5011/5015/5016/5023 are public; the others are hexaband's choice (unverified).
MERR_RIGHT_LIMIT = 5010
MERR_LEFT_LIMIT = 5011
MERR_SOFT_RIGHT_LIMIT = 5015
MERR_SOFT_LEFT_LIMIT = 5016
MERR_CRITICAL_POSITION_ERROR = 5023
MERR_DRIVE_FAULT = 5019         # hexaband (unverified)
MERR_ENCODER_FAULT = 5018       # hexaband (unverified)
MERR_EMERGENCY_STOP = 5017      # hexaband (unverified)
MERR_BAND_SLACK = 5101          # hexaband
MERR_BAND_OVERLOAD = 5102       # hexaband
MERR_CONNECT_FORMULA = 5103     # hexaband: CONNECT formula error
MERR_KILLED = 5001              # hexaband: motion killed by command (unverified)

MERR_TEXT = {
    MERR_RIGHT_LIMIT: "right limit switch", MERR_LEFT_LIMIT: "left limit switch",
    MERR_SOFT_RIGHT_LIMIT: "software right limit", MERR_SOFT_LEFT_LIMIT: "software left limit",
    MERR_CRITICAL_POSITION_ERROR: "critical position error", MERR_DRIVE_FAULT: "drive fault",
    MERR_ENCODER_FAULT: "encoder fault", MERR_EMERGENCY_STOP: "emergency stop",
    MERR_BAND_SLACK: "band slack", MERR_BAND_OVERLOAD: "band overload",
    MERR_CONNECT_FORMULA: "CONNECT formula error", MERR_KILLED: "killed",
}

# Controller error replies (?NNNN), public where noted in the README.
ERR_MOTION_IN_PROGRESS = 3065
ERR_MOTOR_DISABLED = 3254
ERR_MFLAGS_WHILE_ENABLED = 1078
ERR_CONNECT_DEFCON = 3320        # hexaband (unverified): CONNECT while #DEFCON is set
ERR_COMMAND_REFUSED = 3100       # hexaband: a command the twin does not carry out


def fault_names(bits: int) -> list[str]:
    """Names of the FAULT bits set in ``bits``."""
    return [name for bit, name in FAULT_NAMES.items() if bits & bit]
