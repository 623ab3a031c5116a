"""The two sides of the twin: the machine as built, and the controller's model of it.

``Machine`` is the plant: a robot file as built, its drive numbers, the engine's ``Plant`` record and
packed band geometry, its temperature schedule. ``Belief`` is what the controller knows: its robot
file, the servo tuning derived from it, the same records made from that file (CONNECT, model
feed-forward, the stop planner), its compensation level and its temperature channel. Only encoder
counts (the machine's encoders, read with the belief's count scale) and sensor channels pass from
one to the other; ``SimController`` hands the engine both.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from ..errors import InputError
from ..robot import Robot
from ..robot.drive import DriveParameters, drive_parameters
from .plant import Plant, pack_geometry, plant_of
from .thermal import Temperature, TemperatureChannel, expand_geometry, temperature_schedule

__all__ = ["Machine", "Belief"]


class Machine:
    """The plant as built.

    Parameters
    ----------
    robot : Robot
        The machine's robot file (as built).
    temperature : float, callable or path, optional
        Its temperature, °C (``thermal.temperature_schedule``); default its reference temperature.

    Attributes
    ----------
    robot, drive, record : the machine's Robot, DriveParameters and ``plant.Plant``.
    geo : (6, GEO_SIZE) the packed band geometry at the present temperature (the engine's).
    temperature : float
        °C the geometry was last set to (NaN before the first ``warm_to``).
    """

    def __init__(self, robot: Robot, temperature: Temperature | None = None):
        self.robot = robot
        self.drive: DriveParameters = drive_parameters(robot)
        self.record: Plant = plant_of(robot, self.drive)
        self._geo_reference = pack_geometry(robot.kernel_geometry())
        self.geo: NDArray[np.float64] = self._geo_reference.copy()
        reference = robot.config.controller.reference_temperature
        self._schedule = temperature_schedule(reference if temperature is None else temperature)
        self.temperature = math.nan

    def temperature_at(self, time: float) -> float:
        """°C at controller time (s); InputError where the schedule gives no finite value."""
        value = float(self._schedule(time))
        if not math.isfinite(value):
            raise InputError(f"temperature at t = {time:g} s is {value!r} °C; the schedule must give finite values")
        return value

    def warm_to(self, temperature: float) -> bool:
        """Set the geometry to ``temperature`` (°C); True when it changed."""
        if temperature == self.temperature:
            return False
        expand_geometry(self._geo_reference, self.robot, temperature, self.geo)
        self.temperature = temperature
        return True

    def counts(self, theta: NDArray[np.float64]) -> NDArray[np.float64]:
        """The encoders' counts (whole numbers as float) at drum angles θ (rad), as the servo tick reads them."""
        r = self.record
        return np.rint(r.enc_direction * (r.enc_reference - r.enc_radius * theta - r.enc_zero) * r.enc_per_metre)


class Belief:
    """What the controller knows: its robot file at its compensation level, and its temperature channel.

    Parameters
    ----------
    robot : Robot
        The controller's robot file.
    level : str
        The compensation level (``engine.COMPENSATION``).
    start : float
        °C the temperature channel has settled to.
    machine : Machine, optional
        The plant, when it is this very robot: its records are shared (a twin that is its file).

    Attributes
    ----------
    robot, drive, record, geo : as ``Machine``'s, made from the robot file; ``geo`` follows the
        channel's reading at the ``thermal`` level and stays at the reference temperature otherwise.
    channel : TemperatureChannel
    transmission_level : str
        The robot transmission of the feedback pose (``thermal`` reads as ``elastic``, expanded).
    """

    def __init__(self, robot: Robot, level: str, start: float, machine: Machine | None = None):
        self.robot, self.level = robot, level
        shared = machine is not None and machine.robot is robot
        self.drive: DriveParameters = machine.drive if shared else drive_parameters(robot)
        self.record: Plant = machine.record if shared else plant_of(robot, self.drive)
        self._geo_reference = pack_geometry(robot.kernel_geometry())
        self.geo: NDArray[np.float64] = self._geo_reference.copy()
        cfg = robot.config.controller
        self.channel = TemperatureChannel(cfg.temperature_lag, cfg.temperature_noise, start)
        self.thermal = level == "thermal"
        self.transmission_level = "elastic" if self.thermal else level
        self._temperature = math.nan
        self._expanded: tuple[float, Robot] | None = None

    def follow(self) -> bool:
        """At the ``thermal`` level, set the geometry to the channel's reading; True when it changed."""
        if not self.thermal or self.channel.value == self._temperature:
            return False
        expand_geometry(self._geo_reference, self.robot, self.channel.value, self.geo)
        self._temperature = self.channel.value
        return True

    def robot_now(self) -> Robot:
        """The robot file as the controller uses it now: at the channel's reading for ``thermal``."""
        if not self.thermal:
            return self.robot
        reading = self.channel.value
        if self._expanded is None or self._expanded[0] != reading:
            self._expanded = (reading, self.robot.at_temperature(reading))
        return self._expanded[1]
