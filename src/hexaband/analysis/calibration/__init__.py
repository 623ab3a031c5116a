"""Kinematic calibration from measured poses: parameters, the fit with its identifiability report, files.

Modules: ``params`` (the parameter groups and their packing), ``fit`` (the least-squares fit, the synthetic
case and the recovery check), ``files`` (measurement CSV, corrected robot file), ``plots`` (PNG, on demand).
"""

from .files import CSV_COLUMNS, read_measurements, toml_text, write_measurements, write_robot_file
from .fit import (CalibrationResult, Identifiability, Measurements, SyntheticCase, calibrate, measure, perturb,
                  recovery, synthetic_case)
from .params import DEFAULT_GROUPS, GROUP_SCALES, GROUPS, ParameterSet, pinned_dict

__all__ = ["CSV_COLUMNS", "read_measurements", "toml_text", "write_measurements", "write_robot_file",
           "CalibrationResult", "Identifiability", "Measurements", "SyntheticCase", "calibrate", "measure", "perturb",
           "recovery", "synthetic_case", "DEFAULT_GROUPS", "GROUP_SCALES", "GROUPS", "ParameterSet", "pinned_dict"]
