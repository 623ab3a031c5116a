"""The paper's CONNECT program for planar joints, rebuilt for a robot's numbers: the reference that
hexaband's generated program (``generator``) is compared with, and a test of the interpreter.

The structure is the paper's (§3): six ``connect RPOS(i) = sqrt(abs(DiX²+DiY²+DiZ²))`` formulas with
``depends i,XYZABC`` on axes 0, 1, 2, 4, 5, 6, then ``while 1; block … end; end`` recomputing the
rotation terms C00…C21 and the band vectors every cycle. Like the paper it keeps only the rotation
terms a planar platform needs (the joints' z are zero) and spells the first platform constants
``POX``/``POY``. It writes point-to-point band lengths (the ideal model) into RPOS, in mm.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

__all__ = ["PAPER_AXES", "paper_listing", "paper_program"]

PAPER_AXES = (0, 1, 2, 4, 5, 6)
_PLATFORM = ("PO", "P1", "P2", "P4", "P5", "P6")      # the paper's "PO" for P0
_BASE = ("B0", "B1", "B2", "B4", "B5", "B6")


def paper_listing() -> str:
    """The CONNECT and BLOCK lines of the paper's program, without declarations or constants."""
    connects = "".join(f"connect RPOS({a}) = sqrt( abs( D{a}X * D{a}X + D{a}Y * D{a}Y + D{a}Z * D{a}Z ) )\n"
                       f"depends {'XYZABC'[k]},XYZABC\n" for k, a in enumerate(PAPER_AXES))
    rotation = ("CA = cos( A_APOS * PI/180 ); SA = sin( A_APOS * PI/180 );\n"
                "CB = cos( B_APOS * PI/180 ); SB = sin( B_APOS * PI/180 );\n"
                "CC = cos( C_APOS * PI/180 ); SC = sin( C_APOS * PI/180 );\n"
                "C00 = CA * CB;\nC01 = CA * SB * SC - SA * CC;\n! C02 = CA * SB * CC + SA * SC;\n"
                "C10 = SA * CB;\nC11 = SA * SB * SC + CA * CC;\n! C12 = SA * SB * CC - CA * SC;\n"
                "C20 = -SB;\nC21 = CB * SC;\n! C22 = CB * CC;\n")
    bands = "".join(f"D{a}X = C00 * {p}X + C01 * {p}Y + X_APOS - {b}X;\n"
                    f"D{a}Y = C10 * {p}X + C11 * {p}Y + Y_APOS - {b}Y;\n"
                    f"D{a}Z = C20 * {p}X + C21 * {p}Y + Z_APOS;\n"
                    for a, p, b in zip(PAPER_AXES, _PLATFORM, _BASE))
    return connects + "while 1; block\n" + rotation + bands + "end; end\n"


def paper_program(platform_mm: ArrayLike, base_mm: ArrayLike) -> str:
    """The paper's program with declarations of its variables and its joint constants.

    Parameters
    ----------
    platform_mm, base_mm : array-like, shape (6, 2)
        Planar joint coordinates (mm) of the bands on axes 0, 1, 2, 4, 5, 6: platform p_i in the
        platform frame, base b_i in the base frame.
    """
    platform_mm, base_mm = np.asarray(platform_mm, dtype=float), np.asarray(base_mm, dtype=float)
    lines = ["GLOBAL REAL CA, SA, CB, SB, CC, SC, C00, C01, C10, C11, C20, C21",
             "GLOBAL REAL " + ", ".join(f"D{a}{c}" for a in PAPER_AXES for c in "XYZ"),
             "GLOBAL REAL " + ", ".join(f"{n}{c}" for n in _PLATFORM + _BASE for c in "XY")]
    for i in range(6):
        lines.append(f"{_PLATFORM[i]}X = {platform_mm[i][0]:.12g}; {_PLATFORM[i]}Y = {platform_mm[i][1]:.12g}; "
                     f"{_BASE[i]}X = {base_mm[i][0]:.12g}; {_BASE[i]}Y = {base_mm[i][1]:.12g}")
    return "\n".join(lines) + "\n" + paper_listing()
