"""Fixtures of the ACSPL+ tests: a fresh twin, and the paper's inverse-kinematics listing with its constants."""

from __future__ import annotations

import numpy as np
import pytest

import hexaband

# The paper's listing (§3, "逆解求解主要程序代码"), copied as printed: CONNECT of the six motor axes to
# the band-length formula and a BLOCK that recomputes the rotation and the band vectors every
# cycle. Its joints are planar (p_iz = b_iz = 0); "POX", "POY" is the paper's spelling of P0X, P0Y.
PAPER_LISTING = """\
! 建立驱动件长度的数学公式,以 connect 命令实现
connect RPOS(0) = sqrt( abs( D0X * D0X + D0Y * D0Y + D0Z * D0Z ) )
depends X,XYZABC
connect RPOS(1) = sqrt( abs( D1X * D1X + D1Y * D1Y + D1Z * D1Z ) )
depends Y,XYZABC
connect RPOS(2) = sqrt( abs( D2X * D2X + D2Y * D2Y + D2Z * D2Z ) )
depends Z,XYZABC
connect RPOS(4) = sqrt( abs( D4X * D4X + D4Y * D4Y + D4Z * D4Z ) )
depends A,XYZABC
connect RPOS(5) = sqrt( abs( D5X * D5X + D5Y * D5Y + D5Z * D5Z ) )
depends B,XYZABC
connect RPOS(6) = sqrt( abs( D6X * D6X + D6Y * D6Y + D6Z * D6Z ) )
depends C,XYZABC
! 用 block 命令将程序段压缩,在一个周期内完成程序运算
while 1; block
CA = cos( A_APOS * PI/180 ); SA = sin( A_APOS * PI/180 );
CB = cos( B_APOS * PI/180 ); SB = sin( B_APOS * PI/180 );
CC = cos( C_APOS * PI/180 ); SC = sin( C_APOS * PI/180 );
C00 = CA * CB;
C01 = CA * SB * SC - SA * CC;
! C02 = CA * SB * CC + SA * SC;
C10 = SA * CB;
C11 = SA * SB * SC + CA * CC;
! C12 = SA * SB * CC - CA * SC;
C20 = -SB;
C21 = CB * SC;
! C22 = CB * CC;
D0X = C00 * POX + C01 * POY + X_APOS - B0X;
D0Y = C10 * POX + C11 * POY + Y_APOS - B0Y;
D0Z = C20 * POX + C21 * POY + Z_APOS;
D1X = C00 * P1X + C01 * P1Y + X_APOS - B1X;
D1Y = C10 * P1X + C11 * P1Y + Y_APOS - B1Y;
D1Z = C20 * P1X + C21 * P1Y + Z_APOS;
D2X = C00 * P2X + C01 * P2Y + X_APOS - B2X;
D2Y = C10 * P2X + C11 * P2Y + Y_APOS - B2Y;
D2Z = C20 * P2X + C21 * P2Y + Z_APOS;
D4X = C00 * P4X + C01 * P4Y + X_APOS - B4X;
D4Y = C10 * P4X + C11 * P4Y + Y_APOS - B4Y;
D4Z = C20 * P4X + C21 * P4Y + Z_APOS;
D5X = C00 * P5X + C01 * P5Y + X_APOS - B5X;
D5Y = C10 * P5X + C11 * P5Y + Y_APOS - B5Y;
D5Z = C20 * P5X + C21 * P5Y + Z_APOS;
D6X = C00 * P6X + C01 * P6Y + X_APOS - B6X;
D6Y = C10 * P6X + C11 * P6Y + Y_APOS - B6Y;
D6Z = C20 * P6X + C21 * P6Y + Z_APOS;
end; end
"""
PAPER_AXES = (0, 1, 2, 4, 5, 6)
_PLATFORM_NAMES = ("PO", "P1", "P2", "P4", "P5", "P6")
_BASE_NAMES = ("B0", "B1", "B2", "B4", "B5", "B6")


def paper_program(platform_mm: np.ndarray, base_mm: np.ndarray) -> str:
    """The paper's listing preceded by declarations of its variables and its joint constants.

    platform_mm, base_mm : array-like, shape (6, 2)
        Planar joint coordinates (mm) of bands on axes 0, 1, 2, 4, 5, 6 (platform p_i, base b_i).
    """
    lines = ["GLOBAL REAL CA, SA, CB, SB, CC, SC, C00, C01, C10, C11, C20, C21",
             "GLOBAL REAL " + ", ".join(f"D{a}{c}" for a in PAPER_AXES for c in "XYZ"),
             "GLOBAL REAL " + ", ".join(f"{n}{c}" for n in _PLATFORM_NAMES + _BASE_NAMES for c in "XY")]
    for i in range(6):
        p, b = _PLATFORM_NAMES[i], _BASE_NAMES[i]
        lines.append(f"{p}X = {platform_mm[i][0]:.12g}; {p}Y = {platform_mm[i][1]:.12g}")
        lines.append(f"{b}X = {base_mm[i][0]:.12g}; {b}Y = {base_mm[i][1]:.12g}")
    return "\n".join(lines) + "\n" + PAPER_LISTING


@pytest.fixture(scope="session")
def acspl_robot() -> hexaband.Robot:
    """The packaged default robot (the ACSPL+ tests' own copy)."""
    return hexaband.load_robot()


@pytest.fixture
def acspl_ctl(acspl_robot):
    """A fresh twin for one ACSPL+ test: at home, motors disabled."""
    controller = hexaband.connect("sim", robot=acspl_robot)
    yield controller
    controller.close()


@pytest.fixture(scope="session")
def acspl_paper_joints(acspl_robot) -> tuple[np.ndarray, np.ndarray]:
    """Planar joints (mm, shape (6, 2)) for the paper's listing: the packaged robot's x, y."""
    return acspl_robot.platform_joints[:, :2] * 1e3, acspl_robot.base_joints[:, :2] * 1e3


@pytest.fixture(scope="session")
def acspl_paper_listing() -> str:
    """The paper's listing as printed (no declarations)."""
    return PAPER_LISTING


@pytest.fixture(scope="session")
def acspl_paper_program():
    """``acspl_paper_program(platform_mm, base_mm)``: the listing with its declarations and constants."""
    return paper_program
