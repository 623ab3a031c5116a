"""Band transmission: pose → hinge, wrap and free length → drum angle → motor angle → encoder counts.

Four model levels implement one contract (``Transmission``), one module each for its name, kernel id
and ACSPL+ text; their numba kernels lie below them in ``band_models/`` (one module each), and
``kernel`` evaluates a level by id:

``ideal``
    The paper's listing: the band runs straight from the base joint b_i and the drum radius is
    constant (the nominal radius), so the motor length equals the point-to-point length.
``winding``
    Straight from b_i, but the band winds on a spiral: r(θ) = r0 + t·θ/2π, ℓ(θ) = r0·θ + t·θ²/4π.
``full``
    The motor seat swivels about its hinge axis until the drum's plane holds the ball joint; the
    band leaves the drum tangentially, so the band on the drum changes with the band's direction
    (r·Δφ), and the radius follows the spiral.
``elastic``
    The full model with each band's free length shortened by its stretch f·l_f/EA under the static
    tensions of the pose (``hexaband.robot.statics``).

``robot.transmission(name)`` picks one by name (``LEVELS``).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from ...errors import InputError
from .contract import BandState, Transmission
from .elastic import Elastic
from .full import Full
from .ideal import Ideal
from .winding import Winding

if TYPE_CHECKING:
    from ..model import Robot

__all__ = ["Transmission", "BandState", "LEVELS", "transmission_of", "Ideal", "Winding", "Full", "Elastic"]

LEVELS: dict[str, type[Transmission]] = {cls.name: cls for cls in (Ideal, Winding, Full, Elastic)}


def transmission_of(robot: "Robot", level: str) -> Transmission:
    """The transmission of ``robot`` at the level named ``level`` (a key of ``LEVELS``)."""
    if level not in LEVELS:
        raise InputError(f"transmission level {level!r} not known; allowed: {', '.join(LEVELS)}")
    return LEVELS[level](robot)
