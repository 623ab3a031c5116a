"""The ``full`` level: the motor seat swivels about its hinge axis until the drum's plane holds the
ball joint, the band leaves the drum tangentially (so the band on the drum changes with the band's
direction, r·Δφ), and the radius follows the spiral. Per band, Newton solves the stretch equation
G(θ) = ℓ(θ) + r·φ_T + l_f − L = 0 for the drum angle θ (``kernels.drum_departure``)."""

from __future__ import annotations

import math

from ..jit import njit

from .. import kernels as K
from .contract import Transmission
from .text import PI2, PI4, dot, minus, num

__all__ = ["Full", "band_into", "band_from", "evaluate_into", "evaluate_from", "solve_drum_angle", "warm_drum_angle", "drum_slope", "NEWTON_TOLERANCE",
           "NEWTON_MAX_ITERATIONS"]

NEWTON_TOLERANCE = 1e-15        # m: the per-band Newton stops when |Δθ|·r falls below this
NEWTON_MAX_ITERATIONS = 30      # cap of the per-band Newton loop (kernel and ACSPL+ text alike)


@njit(cache=True, inline="always")
def solve_drum_angle(p, g, i, theta, strain, aux):
    """Drum angle θ (rad) at which band i, running to joint p, is stretched by strain·l_f (m): Newton
    from θ on Φ(θ) = G(θ) − ε·l_f(θ), ε = ``strain`` (f/EA; 0 for the inextensible full level).

    Φ'(θ) = G'(θ) + ε·r·t/(2π·l_f), with G'(θ) = r + t·φ_T/2π and dl_f/dθ = −(r/l_f)·t/2π (the
    tangent from a growing circle). Fills aux at the solution (``drum_departure``); NaN without geometry.
    """
    for _ in range(NEWTON_MAX_ITERATIONS):
        stretch = K.drum_departure(p, g, i, theta, aux)
        if not math.isfinite(stretch):
            return math.nan
        step = (stretch - strain * aux[K.AUX_FREE_LENGTH]) / drum_slope(g, i, strain, aux)
        theta -= step
        if abs(step) * aux[K.AUX_RADIUS] < NEWTON_TOLERANCE:
            break
    if not math.isfinite(K.drum_departure(p, g, i, theta, aux)):
        return math.nan
    return theta


@njit(cache=True, inline="always")
def warm_drum_angle(p, g, i, theta, aux):
    """``solve_drum_angle`` of the inextensible band from a close guess θ (rad), cheaper per step.

    The seat plane depends on the joint p alone, so it is solved once (its hinge angle into aux) and
    each Newton step evaluates only the drum-plane part of G(θ) (radius, wrap angle, free length: the
    same expressions as ``kernels.drum_departure``), as does the departure filled into aux at the
    solution (``kernels.departure_in_plane``). NaN if a step leaves the geometry (the caller starts
    cold instead).
    """
    drum_c, r0, t, L = g[4], g[5][i], g[6][i], g[7][i]
    along, rho, ex, ey, ez = K._seat_plane(p, g, i, aux)
    qu, qv = along - drum_c[i, 0], rho - drum_c[i, 1]
    D = math.hypot(qu, qv)
    direction = math.atan2(qv, qu)
    for _ in range(NEWTON_MAX_ITERATIONS):
        radius = r0 + t * theta / K.TWO_PI
        if not (radius < D and radius > 0.0 and rho >= 1e-12):
            return math.nan
        phi = direction - math.acos(radius / D)
        stretch = K.wound_length(theta, r0, t) + radius * phi + math.sqrt(D * D - radius * radius) - L
        step = stretch / (radius + t * phi / K.TWO_PI)
        theta -= step
        if abs(step) * radius < NEWTON_TOLERANCE:
            break
    if not math.isfinite(K.departure_in_plane(p, g, i, theta, rho, ex, ey, ez, D, direction, aux)):
        return math.nan
    return theta


@njit(cache=True, inline="always")
def drum_slope(g, i, strain, aux):
    """Φ'(θ) of ``solve_drum_angle`` at the state in aux (m/rad): G'(θ) + ε·r·t/(2π·l_f)."""
    t, r = g[6][i], aux[K.AUX_RADIUS]
    return r + t * aux[K.AUX_WRAP_ANGLE] / K.TWO_PI + strain * r * t / (K.TWO_PI * aux[K.AUX_FREE_LENGTH])


@njit(cache=True, inline="always")
def band_into(pose, R, g, i, grad, aux, details):
    """Motor length of band i (m) under the full model, gradient into grad (6,), details into aux.

    NaN (and NaN details) where the joint lies on the hinge axis or inside the drum. The gradient is
    dm/d[v, ω] = (r_nom / G'(θ))·[u; (R·p_i) × u]: dθ/dp = −u/G'(θ), the r-derivatives of r·φ_T and
    l_f cancel (see docs/model.md).
    """
    return band_from(pose, R, g, i, math.nan, grad, aux)


@njit(cache=True, inline="always")
def band_from(pose, R, g, i, guess, grad, aux):
    """``band_into`` with Newton started from the drum angle ``guess`` (rad), e.g. extrapolated from
    the previous samples of a trajectory; a NaN guess, or one from which Newton finds no geometry,
    starts from the winding model's drum angle. G(θ) grows strictly with θ (G' = r + t·φ_T/2π > 0),
    so every start that converges reaches the same root."""
    base, L, r0, t, r_nom, M = g[0], g[7][i], g[5][i], g[6][i], g[8][i], g[9][i]
    p = aux[K.AUX_JOINT:K.AUX_JOINT + 3]
    K._joint_in_base(pose, R, g[1], i, p)
    theta = warm_drum_angle(p, g, i, guess, aux) if math.isfinite(guess) else math.nan
    if not math.isfinite(theta):
        d0, d1, d2 = p[0] - base[i, 0], p[1] - base[i, 1], p[2] - base[i, 2]
        dist = math.sqrt(d0 * d0 + d1 * d1 + d2 * d2)
        # Newton on the stretch G(θ) = 0 from the winding model's drum angle.
        theta = solve_drum_angle(p, g, i, K.wound_angle(max(L - dist, 0.0), r0, t), 0.0, aux)
    if not math.isfinite(theta):
        return K.invalid_band(grad, aux)
    aux[K.AUX_TENSION] = math.nan
    aux[K.AUX_STRETCH] = 0.0
    K._twist_row(R, g[1], i, aux[K.AUX_DIRECTION:K.AUX_DIRECTION + 3], r_nom / drum_slope(g, i, 0.0, aux), grad)
    return M - r_nom * theta


@njit(cache=True, inline="always")
def evaluate_into(pose, R, g, values, J, aux, details):
    """All six bands at a pose whose rotation R (3, 3) is filled: values (6,), J (6, 6), aux (6, AUX_SIZE)."""
    for i in range(6):
        values[i] = band_into(pose, R, g, i, J[i], aux[i], details)


@njit(cache=True, inline="always")
def evaluate_from(pose, R, g, guesses, values, J, aux):
    """``evaluate_into`` with each band's Newton started from guesses[i] (rad; NaN: cold start)."""
    for i in range(6):
        values[i] = band_from(pose, R, g, i, guesses[i], J[i], aux[i])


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
