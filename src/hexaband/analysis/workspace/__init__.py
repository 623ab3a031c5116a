"""Workspace maps: reachability and dynamic feasibility over grids of positions or orientations.

Modules: ``maps`` (the grids and their evaluation with the model).
"""

from .maps import (CHUNK, DYNAMIC, WorkspaceMap, centred_axis, constant_orientation_workspace, dynamic_band_forces,
                   evaluate_poses, grid_volume, orientation_grid, orientation_workspace, position_grid, summary)

__all__ = ["CHUNK", "DYNAMIC", "WorkspaceMap", "centred_axis", "constant_orientation_workspace", "dynamic_band_forces",
           "evaluate_poses", "grid_volume", "orientation_grid", "orientation_workspace", "position_grid", "summary"]
