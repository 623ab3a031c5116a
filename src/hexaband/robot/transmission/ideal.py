"""The ``ideal`` level's transmission: its name, kernel id and ACSPL+ text (the kernel:
``band_models.ideal``)."""

from __future__ import annotations

from .. import kernels as K
from .contract import Transmission
from .text import num

__all__ = ["Ideal"]


class Ideal(Transmission):
    """Straight band from the base joint, constant drum radius: motor length = |t + R·p_i − b_i|."""

    name = "ideal"
    level_id = K.LEVEL_IDEAL
    acspl_note = "ideal: straight band from the base joint, constant drum radius (the paper's listing)"

    def acspl_band(self, i: int) -> list[str]:
        robot = self.robot
        a = int(robot.axes[i])
        m, rn = num(robot.motor_reference[i]), num(robot.nominal_radius[i])
        return ["  ! Ideal: drum angle at the constant nominal radius RD (m); motor length ML (m)",
                f"  RD{a} = {rn}; TH{a} = ({m} - DL{a}) / {rn}; ML{a} = {m} - {rn} * TH{a}"]
