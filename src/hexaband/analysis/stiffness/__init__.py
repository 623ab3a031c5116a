"""Stiffness and modes of the platform on its bands: the matrices, the closed-loop model, the twin's modal test.

Modules: ``matrices`` (band linearisation, elastic and geometric stiffness, mass, natural modes),
``closed_loop`` (the servo loops and platform as one linear model, its damped modes), ``twin`` (the modal
experiment on the twin, compared with the closed-loop prediction).
"""

from .closed_loop import DampedModes, LinearModel, damped_modes, linear_model
from .matrices import (BandLinearisation, Drive, Modes, band_stiffness, drum_masses, elastic_stiffness,
                       geometric_stiffness, linearise_bands, mass_matrix, modes_at, natural_modes,
                       platform_mass_matrix, require_drive, series_stiffness, servo_stiffness, skew, stiffness_matrix)
from .twin import OUTPUTS, TwinModalResult, run_twin_modal

__all__ = ["DampedModes", "LinearModel", "damped_modes", "linear_model", "BandLinearisation", "Drive", "Modes",
           "band_stiffness", "drum_masses", "elastic_stiffness", "geometric_stiffness", "linearise_bands",
           "mass_matrix", "modes_at", "natural_modes", "platform_mass_matrix", "require_drive", "series_stiffness",
           "servo_stiffness", "skew", "stiffness_matrix", "OUTPUTS", "TwinModalResult", "run_twin_modal"]
