"""SPiiPlus status bits, error replies and axis letters used by the twin; FAULT bits and MERR codes
re-exported from the fault table.

Superseded by ``hexaband.control.faults`` (the fault table) and the controller codes module; kept
importable while other modules still import it. MST bit values are those of the SPiiPlus C library
header (ACSC.h).
"""

from __future__ import annotations

from ..control import faults as F

AXIS_LETTERS = "XYZTABCD"          # axes 0..7
POSE_AXES = (0, 1, 2, 4, 5, 6)     # X Y Z A B C carry x, y, z (mm) and a, b, c (deg) in APOS

# MST (motor state)
MST_ENABLE = 0x1
MST_INPOS = 0x10
MST_MOVE = 0x20
MST_ACC = 0x40

# FAULT bits and MERR codes, generated from the one fault table (control/faults.py).
FAULT_RL, FAULT_LL, FAULT_HOT, FAULT_SRL, FAULT_SLL = (F.bit(n) for n in ("RL", "LL", "HOT", "SRL", "SLL"))
FAULT_ENCNC, FAULT_DRIVE, FAULT_ENC, FAULT_PE, FAULT_CPE = (F.bit(n) for n in ("ENCNC", "DRIVE", "ENC", "PE", "CPE"))
FAULT_VL, FAULT_AL, FAULT_CL, FAULT_ES = (F.bit(n) for n in ("VL", "AL", "CL", "ES"))
FAULT_BAND_SLACK, FAULT_BAND_OVERLOAD, FAULT_CONNECT = (F.bit(n) for n in ("BAND_SLACK", "BAND_OVERLOAD", "CONNECT"))
FAULT_NAMES = F.FAULT_NAMES

MERR_RIGHT_LIMIT, MERR_LEFT_LIMIT = F.code("RL"), F.code("LL")
MERR_SOFT_RIGHT_LIMIT, MERR_SOFT_LEFT_LIMIT = F.code("SRL"), F.code("SLL")
MERR_CRITICAL_POSITION_ERROR = F.code("CPE")
MERR_DRIVE_FAULT, MERR_ENCODER_FAULT, MERR_EMERGENCY_STOP = F.code("DRIVE"), F.code("ENC"), F.code("ES")
MERR_BAND_SLACK, MERR_BAND_OVERLOAD = F.code("BAND_SLACK"), F.code("BAND_OVERLOAD")
MERR_CONNECT_FORMULA = F.code("CONNECT")
MERR_KILLED = F.MERR_KILLED
MERR_TEXT = F.MERR_TEXT

# Controller error replies (?NNNN), public where noted in the README.
ERR_MOTION_IN_PROGRESS = 3065
ERR_MOTOR_DISABLED = 3254
ERR_MFLAGS_WHILE_ENABLED = 1078
ERR_CONNECT_DEFCON = 3320        # hexaband (unverified): CONNECT while #DEFCON is set
ERR_COMMAND_REFUSED = 3100       # hexaband: a command the twin does not carry out


fault_names = F.fault_names
