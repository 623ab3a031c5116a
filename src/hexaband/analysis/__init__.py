"""Analyses on the robot model and its recordings, one subpackage per subject.

- ``accuracy``: the pose error each compensation level leaves (model).
- ``accel``: the safe acceleration range and its twin confirmation.
- ``calibration``: kinematic calibration from measured poses.
- ``stiffness``: stiffness matrices, modes, the closed-loop model and the twin's modal test.
- ``workspace``: reachable and dynamically feasible workspace maps.
- ``modal``: modal identification from recordings (FRF, peak picking, LSCF).
- ``tracking``: extremes of a twin recording.
"""

from ..lazy import lazy_exports

__all__ = ["AccelRangeResult", "AccelSettings", "AxisRange", "safe_acceleration_range", "verified_acceleration_range",
           "LevelComparison", "compare_levels", "CalibrationResult", "Measurements", "calibrate", "recovery",
           "synthetic_case", "FrequencyResponse", "ModalEstimate", "analyse_recording", "fit_decay", "frf_h1", "lscf",
           "peak_pick", "psd", "DampedModes", "LinearModel", "Modes", "TwinModalResult", "damped_modes",
           "linear_model", "modes_at", "natural_modes", "run_twin_modal", "TrackingSummary", "pose_errors",
           "summarise_recording", "WorkspaceMap", "constant_orientation_workspace", "dynamic_band_forces",
           "orientation_workspace"]

__getattr__, __dir__ = lazy_exports(__name__, {
    "AccelRangeResult": ".accel", "AccelSettings": ".accel", "AxisRange": ".accel",
    "safe_acceleration_range": ".accel", "verified_acceleration_range": ".accel", "LevelComparison": ".accuracy",
    "compare_levels": ".accuracy", "CalibrationResult": ".calibration", "Measurements": ".calibration",
    "calibrate": ".calibration", "recovery": ".calibration", "synthetic_case": ".calibration",
    "FrequencyResponse": ".modal", "ModalEstimate": ".modal", "analyse_recording": ".modal", "fit_decay": ".modal",
    "frf_h1": ".modal", "lscf": ".modal", "peak_pick": ".modal", "psd": ".modal", "DampedModes": ".stiffness",
    "LinearModel": ".stiffness", "Modes": ".stiffness", "TwinModalResult": ".stiffness",
    "damped_modes": ".stiffness", "linear_model": ".stiffness", "modes_at": ".stiffness",
    "natural_modes": ".stiffness", "run_twin_modal": ".stiffness", "TrackingSummary": ".tracking",
    "pose_errors": ".tracking", "summarise_recording": ".tracking", "WorkspaceMap": ".workspace",
    "constant_orientation_workspace": ".workspace", "dynamic_band_forces": ".workspace",
    "orientation_workspace": ".workspace"})
