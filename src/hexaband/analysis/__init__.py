"""Analyses on the robot model and its recordings: transmission-model comparison, tracking figures."""

from .compensation import LevelComparison, compare_levels
from .tracking import TrackingSummary, pose_errors, summarise_recording

__all__ = ["LevelComparison", "compare_levels", "TrackingSummary", "pose_errors", "summarise_recording"]

# Calibration (issue 6, item 5) and the safe acceleration range (item 4).
from .accel_range import AccelRangeResult, AccelSettings, AxisRange, safe_acceleration_range
from .accel_twin import verified_acceleration_range
from .calibration import CalibrationResult, Measurements, calibrate, recovery, synthetic_case

__all__ += ["AccelRangeResult", "AccelSettings", "AxisRange", "safe_acceleration_range", "verified_acceleration_range",
            "CalibrationResult", "Measurements", "calibrate", "recovery", "synthetic_case"]

# Workspace, stiffness and modes, modal analysis (issue 6, items 1-3).
from .closed_loop import DampedModes, LinearModel, damped_modes, linear_model
from .modal import FrequencyResponse, ModalEstimate, analyse_recording, frf_h1, lscf, peak_pick, psd
from .stiffness import Modes, modes_at, natural_modes
from .twin_experiments import TwinModalResult, run_twin_modal
from .workspace import WorkspaceMap, constant_orientation_workspace, dynamic_band_forces, orientation_workspace

__all__ += ["DampedModes", "LinearModel", "damped_modes", "linear_model", "FrequencyResponse", "ModalEstimate",
            "analyse_recording", "frf_h1", "lscf", "peak_pick", "psd", "Modes", "modes_at", "natural_modes",
            "TwinModalResult", "run_twin_modal", "WorkspaceMap", "constant_orientation_workspace",
            "dynamic_band_forces", "orientation_workspace"]
