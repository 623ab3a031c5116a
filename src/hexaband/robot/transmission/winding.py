"""The ``winding`` level's transmission: its name, kernel id and ACSPL+ text (the kernel:
``band_models.winding``)."""

from __future__ import annotations

from .. import kernels as K
from .contract import Transmission
from .text import PI2, num

__all__ = ["Winding"]


class Winding(Transmission):
    """Straight band from the base joint, spiral winding on the drum."""

    name = "winding"
    level_id = K.LEVEL_WINDING
    acspl_note = "winding: straight band from the base joint, spiral winding r = r0 + t*theta/(2*pi)"

    def acspl_band(self, i: int) -> list[str]:
        robot = self.robot
        a = int(robot.axes[i])
        r0, t, L = num(robot.core_radius[i]), num(robot.thickness[i]), num(robot.total_length[i])
        m, rn = num(robot.motor_reference[i]), num(robot.nominal_radius[i])
        return ["  ! Winding: band wound WL = L - DL (m); drum angle theta(WL) = 2*WL / (sqrt(r0^2 + t*WL/pi) + r0)",
                f"  WL = {L} - DL{a}; TH{a} = 2 * WL / (SQRT({r0} * {r0} + {t} * WL / PI) + {r0})",
                f"  RD{a} = {r0} + {t} * TH{a} / {num(PI2)}; ML{a} = {m} - {rn} * TH{a}"]
