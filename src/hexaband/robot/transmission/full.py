"""The ``full`` level's transmission: its name, kernel id and ACSPL+ text, the same arithmetic in the
same order as its kernel (``band_models.full``)."""

from __future__ import annotations

from .. import kernels as K
from .band_models.full import NEWTON_MAX_ITERATIONS, NEWTON_TOLERANCE
from .contract import Transmission
from .text import PI2, PI4, dot, minus, num

__all__ = ["Full", "NEWTON_TOLERANCE", "NEWTON_MAX_ITERATIONS"]


class Full(Transmission):
    """Swivelling seat, tangent departure from the drum, spiral winding."""

    name = "full"
    level_id = K.LEVEL_FULL
    acspl_note = ("full: seat swivel plane, tangent departure from the drum, spiral winding, Newton on the "
                  "stretch equation")

    def acspl_names(self, axis: int) -> list[str]:
        return [n.format(axis) for n in ("HU{}", "HV{}", "HA{}", "WR{}", "FL{}", "TU{}", "TV{}")]

    def acspl_declarations(self) -> list[str]:
        return ["! Full model: HU_ HV_ joint along / across the hinge axis (m), HA_ hinge (swivel) angle (rad),",
                "! WR_ wrap angle of the tangent point (rad), FL_ free length (m), TU_ TV_ tangent point in the",
                "! seat plane (m, along / across the hinge axis), NI_ Newton iterations of this cycle."]

    def acspl_globals(self) -> list[str]:
        return ["GLOBAL INT " + ", ".join(f"NI{int(a)}" for a in self.robot.axes)]

    def acspl_temporaries(self) -> list[str]:
        return ["W0", "W1", "W2", "QU", "QV", "DQ", "AQ", "ST"]

    def acspl_band(self, i: int) -> list[str]:
        return self.acspl_geometry(i) + self.acspl_motor_length(i)

    def acspl_constants(self, i: int) -> tuple[str, str, str]:
        """Band i's core radius, thickness and total length (m) as the program text writes them."""
        robot = self.robot
        return num(robot.core_radius[i]), num(robot.thickness[i]), num(robot.total_length[i])

    def acspl_geometry(self, i: int) -> list[str]:
        """Band i's seat plane, winding guess, Newton on G(θ) = 0 and departure at the solution."""
        robot = self.robot
        a = int(robot.axes[i])
        h, e = robot.hinge_axes[i], robot.swivel_references[i]
        n = (h[1] * e[2] - h[2] * e[1], h[2] * e[0] - h[0] * e[2], h[0] * e[1] - h[1] * e[0])   # hinge x reference
        cu0, cv0 = robot.drum_centres[i]
        r0, t, L = self.acspl_constants(i)
        return [
            "  ! Seat swivel plane: joint along the hinge axis HU and across it HV (m); hinge angle HA (rad)",
            f"  HU{a} = {dot((f'D{a}X', f'D{a}Y', f'D{a}Z'), h)}",
            f"  W0 = D{a}X - HU{a} * {num(h[0])}; W1 = D{a}Y - HU{a} * {num(h[1])}; W2 = D{a}Z - HU{a} * {num(h[2])}",
            f"  HV{a} = SQRT(W0 * W0 + W1 * W1 + W2 * W2)",
            f"  HA{a} = ATAN2({dot(('W0', 'W1', 'W2'), n)}, {dot(('W0', 'W1', 'W2'), e)})",
            "  ! Joint seen from the drum centre in the seat plane: distance DQ (m), direction AQ (rad)",
            f"  QU = HU{a} {minus(cu0)}; QV = HV{a} {minus(cv0)}; DQ = SQRT(QU * QU + QV * QV); AQ = ATAN2(QV, QU)",
            "  ! Newton on the stretch G(theta) = r0*theta + t*theta^2/(4*pi) + r*WR + FL - L (m), from the",
            "  ! winding guess; dG/dtheta = r + t*WR/(2*pi). At most "
            f"{NEWTON_MAX_ITERATIONS} steps, until |step|*r < {NEWTON_TOLERANCE:g} m.",
            f"  WL = MAX({L} - DL{a}, 0); TH{a} = 2 * WL / (SQRT({r0} * {r0} + {t} * WL / PI) + {r0})",
        ] + self.acspl_newton(i, f"NI{a}")

    def acspl_newton(self, i: int, counter: str, strain: str | None = None) -> list[str]:
        """Band i's bounded Newton from TH_ on Φ(θ) = G(θ) − ε·FL_ (``solve_drum_angle``), ε the
        variable ``strain`` (none: ε = 0), iterations counted in ``counter``; then the departure
        (RD_, WR_, FL_, TU_, TV_) at the solution. DQ and AQ must hold band i's joint."""
        robot = self.robot
        a = int(robot.axes[i])
        cu, cv = num(robot.drum_centres[i][0]), num(robot.drum_centres[i][1])
        r0, t, L = self.acspl_constants(i)
        pi2, pi4 = num(PI2), num(PI4)
        radius = f"RD{a} = {r0} + {t} * TH{a} / {pi2}"
        departure = f"WR{a} = AQ - ACOS(RD{a} / DQ); FL{a} = SQRT(DQ * DQ - RD{a} * RD{a})"
        stretch = f"{r0} * TH{a} + {t} * TH{a} * TH{a} / {pi4} + RD{a} * WR{a} + FL{a} - {L}"
        slope = f"RD{a} + {t} * WR{a} / {pi2}"
        if strain is not None:
            stretch += f" - {strain} * FL{a}"
            slope += f" + {strain} * RD{a} * {t} / ({pi2} * FL{a})"
        return [
            f"  {radius}; {counter} = 0; ST = 1",
            f"  WHILE ({counter} < {NEWTON_MAX_ITERATIONS}) & (ABS(ST) * RD{a} >= {num(NEWTON_TOLERANCE)})",
            f"    {radius}; {departure}",
            f"    ST = ({stretch}) / ({slope})",
            f"    TH{a} = TH{a} - ST; {counter} = {counter} + 1",
            "  END",
            "  ! At the solution: radius RD, wrap angle WR, free length FL (m), tangent point TU, TV (m)",
            f"  {radius}; {departure}",
            f"  TU{a} = {cu} + RD{a} * COS(WR{a}); TV{a} = {cv} + RD{a} * SIN(WR{a})",
        ]

    def acspl_motor_length(self, i: int) -> list[str]:
        """Band i's motor length ML_ (m) from its drum angle TH_."""
        robot = self.robot
        a = int(robot.axes[i])
        return ["  ! Motor length (m)",
                f"  ML{a} = {num(robot.motor_reference[i])} - {num(robot.nominal_radius[i])} * TH{a}"]
