"""Teach points as a motion program: one absolute ``move`` step per point, in the order given.

The text is the TOML that ``hexaband run`` takes (see docs/motion.md): ``on_violation = "refuse"``,
so a point that can no longer be reached (another robot file, changed limits) refuses the program
at its dry run instead of being slowed down or skipped.
"""

from __future__ import annotations

import json

__all__ = ["export_program"]


def _toml_string(text: str) -> str:
    return json.dumps(text, ensure_ascii=False)      # a JSON string is a valid TOML basic string


def export_program(name: str, points: list[tuple[str, list[float]]]) -> str:
    """The motion program visiting ``points`` [(name, [x y z mm, a b c deg] absolute)] in order."""
    lines = ["# Teach points exported by the hexaband console: absolute poses, X Y Z mm and A B C deg.",
             f"name = {_toml_string(name)}", 'mode = "controller"', 'on_violation = "refuse"', ""]
    for point, pose in points:
        values = ", ".join(repr(round(float(v), 9)) for v in pose)
        lines += ["[[steps]]", 'type = "move"', f"name = {_toml_string(point)}", 'frame = "absolute"',
                  f"pose_mm_deg = [{values}]", ""]
    return "\n".join(lines)
