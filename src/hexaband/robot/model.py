"""The Robot: geometry, transmission and limits from a robot file, with kinematics on top."""

from __future__ import annotations

import copy
from importlib import resources
from pathlib import Path
from typing import TYPE_CHECKING, NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import ConfigError, InputError
from . import kernels
from .arrays import as_batch
from .conditioning import Conditioning, conditioning_of
from .config import RobotConfig, load_config, parse_config
from .forward import forward_kernel, forward_range, forward_single, pack_state
from .reachability import CheckResult, check as check_poses
from .rotation import matrix_from_angles, rate_map
from .statics import pack_platform
from .transmission import transmission_of
from .transmission.kernel import PARALLEL_MIN_POSES, evaluate

if TYPE_CHECKING:
    from .transmission import Transmission

__all__ = ["Robot", "ForwardResult", "Conditioning", "load_robot", "robot_from_dict", "default_robot_path", "conditioning_of"]

FORWARD_TOLERANCE = 1e-10   # m, largest |Δl| accepted as converged
FORWARD_MAX_ITERATIONS = 60
# LU pivot ratio below which the scaled Jacobian counts as singular (a cheap condition guard).
FORWARD_PIVOT_MIN = 1e-12


def default_robot_path() -> Path:
    """Path of the packaged default robot file."""
    return Path(str(resources.files("hexaband") / "robots" / "default.toml"))


class ForwardResult(NamedTuple):
    """Outcome of forward kinematics: an immutable record (a named tuple, so it also unpacks as
    ``pose, converged, iterations, residual``; one warm single-pose call builds it in a fraction of a
    frozen dataclass's time).

    Attributes
    ----------
    pose : ndarray, shape (..., 6)
        [x, y, z, a, b, c] in m and rad; NaN where not converged.
    converged : ndarray of bool, shape (...)
        Whether every |Δl| ≤ 1e-10 m was reached.
    iterations : ndarray of int, shape (...)
        Newton steps taken.
    residual : ndarray, shape (...)
        Final max |Δl| in m.
    """

    pose: NDArray[np.float64]
    converged: NDArray[np.bool_] | bool
    iterations: NDArray[np.int64] | int
    residual: NDArray[np.float64] | float


# Looked up once for the single-pose path of ``Robot.solve_forward``, where each global and attribute
# lookup is a measurable part of the call.
_ndarray, _empty, _record = np.ndarray, np.empty, tuple.__new__


def _unit(v: NDArray[np.float64]) -> NDArray[np.float64]:
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


class Robot:
    """A six-band parallel robot built from a validated robot file.

    All arrays are SI: m, rad, kg, N; poses are [x, y, z, a, b, c] with R = Rz(a)·Ry(b)·Rx(c),
    the position of the platform frame's origin and its orientation in the base frame.

    Attributes
    ----------
    config : RobotConfig
        The validated robot file.
    base_joints : ndarray, shape (6, 3)
        b_i in m, base frame.
    platform_joints : ndarray, shape (6, 3)
        p_i in m, platform frame.
    home_pose : ndarray, shape (6,)
    hinge_axes, swivel_references : ndarray, shape (6, 3)
        Unit hinge axes and the perpendicular in-plane reference directions, base frame.
    ball_axes : ndarray, shape (6, 3)
        Unit ball-joint cone axes, platform frame.
    drum_centres : ndarray, shape (6, 2)
        m, seat frame [along hinge, across].
    core_radius, thickness, width, youngs_modulus, total_length, zero_offset, nominal_radius : ndarray, shape (6,)
    stiffness_ea : ndarray, shape (6,)
        N, E·A of each band: its axial stiffness is stiffness_ea / free length.
    motor_reference : ndarray, shape (6,)
        m; motor length = motor_reference − nominal_radius·drum angle, so that it equals the
        point-to-point length at the home pose.
    free_length_limits, force_limits : ndarray, shape (6, 2)
    axes : ndarray of int, shape (6,)
        Controller axis of each band's motor.
    belt_ratio, counts_per_rev, direction : ndarray, shape (6,)
    mass : float
    centre_of_mass : ndarray, shape (3,)
    inertia : ndarray, shape (3, 3)
    gravity : ndarray, shape (3,)
    characteristic_length : float
        m, divides the Jacobian's angular columns for conditioning and Newton steps.
    """

    def __init__(self, config: RobotConfig, source: str | None = None):
        self.config = config
        self.source = source
        bands = config.bands
        self.base_joints = np.array([b.base_joint for b in bands], dtype=np.float64)
        self.platform_joints = np.array([b.platform_joint for b in bands], dtype=np.float64)
        self.home_pose = np.array(config.home_pose, dtype=np.float64)
        self.gravity = np.array(config.gravity, dtype=np.float64)
        self.mass = float(config.platform.mass)
        self.centre_of_mass = np.array(config.platform.centre_of_mass, dtype=np.float64)
        self.inertia = np.array(config.platform.inertia, dtype=np.float64)

        def per_band(name: str, dtype: type = np.float64) -> NDArray:
            return np.array([getattr(b, name) for b in bands], dtype=dtype)

        self.core_radius = per_band("core_radius")
        self.thickness = per_band("thickness")
        self.width = per_band("width")
        self.youngs_modulus = per_band("youngs_modulus")
        self.total_length = per_band("total_length")
        self.zero_offset = per_band("zero_offset")
        self.free_length_limits = per_band("free_length")
        self.force_limits = per_band("force")
        self.axes = per_band("axis", np.int64)
        self.belt_ratio = per_band("belt_ratio")
        self.counts_per_rev = per_band("counts_per_rev")
        self.direction = per_band("direction")
        limits = config.limits
        self.hinge_range = np.array(limits.hinge_range)
        self.ball_cone_half_angle = float(limits.ball_cone_half_angle)
        self.band_clearance = float(limits.band_clearance)
        self.condition_max = float(limits.condition_max)
        self.characteristic_length = float(
            limits.characteristic_length or np.linalg.norm(self.platform_joints[:, :2], axis=1).mean())

        # Defaults that follow from the home pose: seat axes square to the home band, ball axes along it.
        R_home = matrix_from_angles(self.home_pose[3:])
        joints_home = self.home_pose[:3] + self.platform_joints @ R_home.T
        band_home = _unit(joints_home - self.base_joints)
        down = _unit(self.gravity) if np.linalg.norm(self.gravity) > 0 else np.array([0.0, 0.0, -1.0])
        problems: list[tuple[str, str]] = []
        hinge, sref, ball = [], [], []
        for i, b in enumerate(bands):
            if b.hinge_axis is not None:
                h = _unit(np.array(b.hinge_axis))
            else:
                h = np.cross(band_home[i], down)
                if np.linalg.norm(h) < 1e-9:
                    h = np.cross(band_home[i], [1.0, 0.0, 0.0])
                h = _unit(h)
            given = np.array(b.swivel_reference) if b.swivel_reference is not None else band_home[i]
            e0 = given - (given @ h) * h
            if np.linalg.norm(e0) < 1e-9 * np.linalg.norm(given):
                what = "bands[{}].swivel_reference".format(i) if b.swivel_reference is not None else \
                    f"bands[{i}] (band direction at home, the default swivel_reference)"
                problems.append((what, f"{given.tolist()} is parallel to the hinge axis {h.tolist()}; "
                                 "it must have a component perpendicular to it"))
                e0 = np.cross(h, [1.0, 0.0, 0.0]) if abs(h[0]) < 0.9 else np.cross(h, [0.0, 1.0, 0.0])
            hinge.append(h)
            sref.append(_unit(e0))
            ball.append(_unit(np.array(b.ball_axis)) if b.ball_axis is not None else -band_home[i] @ R_home)
        if problems:
            raise ConfigError(problems, source)
        self.hinge_axes = np.array(hinge)
        self.swivel_references = np.array(sref)
        self.ball_axes = np.array(ball)
        self.drum_centres = np.array(
            [b.drum_centre if b.drum_centre is not None else (-b.core_radius, 0.0) for b in bands], dtype=np.float64)
        self.stiffness_ea = self.youngs_modulus * self.width * self.thickness
        # The drum angle and radius at home do not depend on the motor coordinate: the full model on a
        # geometry with placeholder nominal radius and motor reference gives them, and with them the two.
        placeholder = self._pack_geometry(self.core_radius, self.total_length)
        _, _, aux = evaluate(placeholder, kernels.LEVEL_FULL, self.home_pose)
        home_radius, home_drum = aux[:, kernels.AUX_RADIUS], aux[:, kernels.AUX_DRUM_ANGLE]
        if not np.all(np.isfinite(home_radius)):
            raise ConfigError([("home_pose", f"{self.home_pose.tolist()}: a platform joint lies on its hinge axis or "
                                "inside its drum; the band geometry has no solution there")], source)
        self.nominal_radius = np.array(
            [b.nominal_radius if b.nominal_radius is not None else home_radius[i] for i, b in enumerate(bands)])
        # Motor length = point-to-point length at home: one map from drum angle to motor length for all levels.
        home_lengths = np.empty((1, 6))
        kernels.lengths_serial(self.home_pose[None], self.base_joints, self.platform_joints, home_lengths)
        self.motor_reference = home_lengths[0] + self.nominal_radius * home_drum
        self._geometry = self._pack_geometry(self.nominal_radius, self.motor_reference)
        self._forward_settings = np.array([self.characteristic_length, FORWARD_TOLERANCE,
                                           FORWARD_MAX_ITERATIONS, FORWARD_PIVOT_MIN])
        # Geometry, settings and work array of the single-pose solve in one array (see ``solve_forward``).
        self._forward_state = pack_state(self._geometry, self._forward_settings)

    def _pack_geometry(self, nominal_radius: NDArray[np.float64], motor_reference: NDArray[np.float64]) -> tuple:
        return (self.base_joints, self.platform_joints, self.hinge_axes, self.swivel_references,
                self.drum_centres, self.core_radius, self.thickness, self.total_length, nominal_radius,
                motor_reference, self.stiffness_ea, pack_platform(self))

    # ----- temperature ----------------------------------------------------------------------------
    @property
    def band_expansion(self) -> NDArray[np.float64]:
        """1/K per band (6,): the band's linear expansion coefficient; 0 where the file gives none."""
        return np.array([b.thermal_expansion or 0.0 for b in self.config.bands])

    @property
    def drum_expansion(self) -> NDArray[np.float64]:
        """1/K per band (6,): the drum core's linear expansion coefficient; 0 where the file gives none."""
        return np.array([b.drum_thermal_expansion or 0.0 for b in self.config.bands])

    def at_temperature(self, temperature: float) -> "Robot":
        """This robot with its bands and drums at ``temperature`` (°C).

        Each band's total length and thickness grow by α_band·ΔT and each drum's core radius by
        α_drum·ΔT, ΔT from ``[controller] reference_temperature``; so the free and wound lengths and
        the winding radius follow. The joints (the frame), the drum axles' positions and the count
        scale (nominal radius and motor reference, the controller's settings) stay. Returns ``self``
        at the reference temperature or where the file gives no coefficients.
        """
        if not np.isfinite(temperature):
            raise InputError(f"temperature {temperature!r} °C: give a finite number")
        delta = float(temperature) - self.config.controller.reference_temperature
        band, drum = self.band_expansion, self.drum_expansion
        if delta == 0.0 or not (band.any() or drum.any()):
            return self
        out = copy.copy(self)
        out.core_radius = self.core_radius * (1.0 + drum * delta)
        out.thickness = self.thickness * (1.0 + band * delta)
        out.total_length = self.total_length * (1.0 + band * delta)
        out._geometry = out._pack_geometry(self.nominal_radius, self.motor_reference)
        out._forward_state = pack_state(out._geometry, out._forward_settings)
        return out

    # ----- geometry tuple for the kernels -------------------------------------------------------
    def kernel_geometry(self) -> tuple[NDArray[np.float64], ...]:
        """Band geometry as the tuple the numba kernels take (see ``kernels``), packed once per robot."""
        return self._geometry

    # ----- kinematics ---------------------------------------------------------------------------
    def inverse(self, poses: ArrayLike) -> NDArray[np.float64]:
        """Point-to-point band lengths |t + R·p_i − b_i|.

        Parameters
        ----------
        poses : array-like, shape (..., 6)
            [x, y, z, a, b, c] in m and rad.

        Returns
        -------
        lengths : ndarray, shape (..., 6)
            m, one per band.
        """
        # A float64 array of shape (..., 6) skips as_batch's own pass over the batch for non-finite
        # values, which costs about as much as the kernel: the kernel reports non-finite lengths, and
        # only then are the poses checked (for the message naming the first bad value).
        if not (type(poses) is _ndarray and poses.dtype == np.float64 and poses.ndim and poses.shape[-1] == 6):
            poses = as_batch(poses, "poses", unit="m and rad")
        flat = np.ascontiguousarray(poses.reshape(-1, 6))
        out = np.empty_like(flat)
        # A parallel region costs more than a small batch's work (and, on a busy machine, waits for
        # the other core): small batches run in this thread.
        kernel = kernels.lengths_serial if flat.shape[0] < PARALLEL_MIN_POSES else kernels.lengths_kernel
        if kernel(flat, self.base_joints, self.platform_joints, out):
            as_batch(poses, "poses", unit="m and rad")   # raises for a non-finite pose; else lengths overflowed
        return out.reshape(poses.shape)

    def forward(self, lengths: ArrayLike, guess: ArrayLike | None = None) -> ForwardResult:
        """Pose from point-to-point band lengths by Newton–Raphson.

        Parameters
        ----------
        lengths : array-like, shape (..., 6)
            m, one per band.
        guess : array-like, shape (..., 6) or (6,), optional
            Starting pose (m, rad); default the home pose. A good guess (the last pose) makes
            a few iterations enough and picks the assembly mode near it.

        Returns
        -------
        ForwardResult
            Arrays for a batch, scalars (and a (6,) pose) for one set of lengths.
        """
        return self.solve_forward(lengths, guess, kernels.LEVEL_IDEAL, "lengths")

    def solve_forward(self, targets: ArrayLike, guess: ArrayLike | None, level: int, name: str) -> ForwardResult:
        """Newton forward kinematics on point-to-point lengths (level ideal) or a transmission model.

        One set of targets (6,) with a guess (6,) or none, both C-contiguous writable float64 arrays,
        takes the single-pose path: no broadcasting or conversion, one numba call with the robot's
        packed geometry and work array; anything else goes through the general batch path.
        """
        if type(targets) is _ndarray and targets.ndim == 1 and (guess is None or (type(guess) is _ndarray
                                                                                 and guess.ndim == 1)):
            pose = _empty(6)
            try:
                status, it, worst = forward_single(targets, self.home_pose if guess is None else guess, level,
                                                   self._forward_state, pose)
            except TypeError:   # not C-contiguous writable float64 (the one compiled signature)
                status = -1
            if status >= 0:   # −1: not six finite values each, which the checks below report
                return _record(ForwardResult, (pose, status == 1, it, worst))
        targets = as_batch(targets, name, unit="m")
        shape = targets.shape[:-1]
        flat = np.ascontiguousarray(targets.reshape(-1, 6))
        start = self.home_pose if guess is None else as_batch(guess, "guess", unit="m and rad")
        try:
            start = np.ascontiguousarray(np.broadcast_to(start, targets.shape).reshape(-1, 6))
        except ValueError:
            raise InputError(f"guess: shape {np.shape(start)} does not match {name} of shape {targets.shape}; "
                             "give one pose (6,) or one per item") from None
        n = flat.shape[0]
        poses = np.empty((n, 6))
        converged = np.empty(n, dtype=np.bool_)
        iterations = np.empty(n, dtype=np.int64)
        residuals = np.empty(n)
        # A small batch costs less than a parallel region's start-up: it runs in this thread.
        if n < PARALLEL_MIN_POSES:
            forward_range(flat, start, self._geometry, level, self._forward_settings,
                          poses, converged, iterations, residuals, 0, n)
        else:
            forward_kernel(flat, start, self._geometry, level, self._forward_settings,
                           poses, converged, iterations, residuals)
        if shape == ():
            return ForwardResult(poses[0], bool(converged[0]), int(iterations[0]), float(residuals[0]))
        return ForwardResult(poses.reshape(shape + (6,)), converged.reshape(shape),
                             iterations.reshape(shape), residuals.reshape(shape))

    def jacobian(self, poses: ArrayLike) -> NDArray[np.float64]:
        """Twist Jacobian of the point-to-point lengths: L̇ = J·[v; ω].

        Parameters
        ----------
        poses : array-like, shape (..., 6)

        Returns
        -------
        J : ndarray, shape (..., 6, 6)
            Row i is [u_iᵀ, ((R·p_i) × u_i)ᵀ], u_i the unit vector from b_i to the platform joint;
            v in m/s and ω in rad/s, both in the base frame. Statics: the platform wrench is Jᵀ·f.
        """
        return self.transmission("ideal").jacobian(poses)

    def jacobian_euler(self, poses: ArrayLike) -> NDArray[np.float64]:
        """Jacobian in pose-rate form: L̇ = J_e·[ẋ, ẏ, ż, ȧ, ḃ, ċ] (m/s and rad/s).

        Returns
        -------
        J_e : ndarray, shape (..., 6, 6)
            The twist Jacobian with its angular block multiplied by the rate map E(a, b, c).
        """
        poses = as_batch(poses, "poses", unit="m and rad")
        J = self.jacobian(poses)
        out = J.copy()
        out[..., 3:] = J[..., 3:] @ rate_map(poses[..., 3:])
        return out

    def conditioning(self, poses: ArrayLike) -> Conditioning:
        """Smallest singular value and condition number of the scaled twist Jacobian.

        The angular columns are divided by ``characteristic_length`` (m) so that metres and
        radians compare; a singular pose has condition number inf.
        """
        J = self.jacobian(poses).copy()
        return conditioning_of(J, self.characteristic_length)

    def transmission(self, level: str = "full") -> "Transmission":
        """The band transmission at one model level by name: "ideal", "winding", "full" or "elastic"."""
        return transmission_of(self, level)

    def check(self, poses: ArrayLike, along: bool = False) -> "CheckResult":
        """Reachability of each pose with every constraint it breaks, by name.

        See ``hexaband.robot.reachability.check``; ``along``: the poses are consecutive samples of a
        trajectory (``Transmission.evaluate``).
        """
        return check_poses(self, poses, along)

    def __repr__(self) -> str:
        return f"Robot({self.config.name!r}, source={self.source!r})"


def load_robot(path: str | Path | None = None) -> Robot:
    """Load a robot file; ``None`` loads the packaged default (``hexaband/robots/default.toml``).

    Raises
    ------
    ConfigError
        If the file is invalid, naming each field, its value and what is allowed, or if the
        home pose is not reachable.
    """
    path = default_robot_path() if path is None else Path(path)
    return _reachable_home(Robot(load_config(path), str(path)))


def robot_from_dict(raw: dict, source: str | None = None) -> Robot:
    """Build and check a Robot from a robot file's contents as a dict, as ``load_robot`` does."""
    return _reachable_home(Robot(parse_config(raw, source), source))


def _reachable_home(robot: Robot) -> Robot:
    verdict = robot.check(robot.home_pose)
    if not verdict.ok:
        raise ConfigError([("home_pose", f"{robot.home_pose.tolist()} is not reachable: "
                            + "; ".join(verdict.reasons()))], robot.source)
    return robot
