"""Analyses on the robot model and its recordings, one subpackage per subject.

- ``accuracy``: the pose error each compensation level leaves (model).
- ``accel``: the safe acceleration range and its twin confirmation.
- ``calibration``: kinematic calibration from measured poses.
- ``stiffness``: stiffness matrices, modes, the closed-loop model and the twin's modal test.
- ``workspace``: reachable and dynamically feasible workspace maps.
- ``modal``: modal identification from recordings (FRF, peak picking, LSCF).
- ``tracking``: extremes of a twin recording.
"""

from .accel import AccelRangeResult, AccelSettings, AxisRange, safe_acceleration_range, verified_acceleration_range
from .accuracy import LevelComparison, compare_levels
from .calibration import CalibrationResult, Measurements, calibrate, recovery, synthetic_case
from .modal import FrequencyResponse, ModalEstimate, analyse_recording, fit_decay, frf_h1, lscf, peak_pick, psd
from .stiffness import (DampedModes, LinearModel, Modes, TwinModalResult, damped_modes, linear_model, modes_at,
                        natural_modes, run_twin_modal)
from .tracking import TrackingSummary, pose_errors, summarise_recording
from .workspace import WorkspaceMap, constant_orientation_workspace, dynamic_band_forces, orientation_workspace

__all__ = ["AccelRangeResult", "AccelSettings", "AxisRange", "safe_acceleration_range", "verified_acceleration_range",
           "LevelComparison", "compare_levels", "CalibrationResult", "Measurements", "calibrate", "recovery",
           "synthetic_case", "FrequencyResponse", "ModalEstimate", "analyse_recording", "fit_decay", "frf_h1", "lscf",
           "peak_pick", "psd", "DampedModes", "LinearModel", "Modes", "TwinModalResult", "damped_modes",
           "linear_model", "modes_at", "natural_modes", "run_twin_modal", "TrackingSummary", "pose_errors",
           "summarise_recording", "WorkspaceMap", "constant_orientation_workspace", "dynamic_band_forces",
           "orientation_workspace"]
