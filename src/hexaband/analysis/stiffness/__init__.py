"""Stiffness and modes of the platform on its bands: the matrices, the closed-loop model, the twin's modal test.

Modules: ``matrices`` (band linearisation, elastic and geometric stiffness, mass, natural modes),
``closed_loop`` (the servo loops and platform as one linear model, its damped modes), ``twin`` (the modal
experiment on the twin, compared with the closed-loop prediction).
"""

from ...lazy import lazy_exports

__all__ = ["DampedModes", "LinearModel", "damped_modes", "linear_model", "BandLinearisation", "Drive", "Modes",
           "band_stiffness", "drum_masses", "elastic_stiffness", "geometric_stiffness", "linearise_bands",
           "mass_matrix", "modes_at", "natural_modes", "platform_mass_matrix", "require_drive", "series_stiffness",
           "servo_stiffness", "skew", "stiffness_matrix", "OUTPUTS", "TwinModalResult", "run_twin_modal"]

__getattr__, __dir__ = lazy_exports(__name__, {
    "DampedModes": ".closed_loop", "LinearModel": ".closed_loop", "damped_modes": ".closed_loop",
    "linear_model": ".closed_loop", "BandLinearisation": ".matrices", "Drive": ".matrices", "Modes": ".matrices",
    "band_stiffness": ".matrices", "drum_masses": ".matrices", "elastic_stiffness": ".matrices",
    "geometric_stiffness": ".matrices", "linearise_bands": ".matrices", "mass_matrix": ".matrices",
    "modes_at": ".matrices", "natural_modes": ".matrices", "platform_mass_matrix": ".matrices",
    "require_drive": ".matrices", "series_stiffness": ".matrices", "servo_stiffness": ".matrices",
    "skew": ".matrices", "stiffness_matrix": ".matrices", "OUTPUTS": ".twin", "TwinModalResult": ".twin",
    "run_twin_modal": ".twin"})
