"""The typer application: registers every command group; failures become one error line (see errors.py)."""

from __future__ import annotations

import os
import sys

import typer

from . import (accuracy_cmd, acspl_cmd, analysis_cmd, calibrate_cmd, compensation_cmd, dashboard_cmd, demo_cmd,
               ioc_cmd, kinematics_cmd, measure_cmd, modal_cmd, robot_cmd, run_cmd, server_cmd, tour_cmd)
from . import data_cmd, plot_cmd, warm_cmd
from .errors import HexabandGroup

app = typer.Typer(
    name="hexaband",
    cls=HexabandGroup,
    help="Motion control, digital twin and analysis for six-band parallel robots. Lengths are in mm and "
         "angles in degrees; --json prints machine-readable output. Exit codes: 0 done, 1 valid but refused "
         "or unreachable, 2 bad input, 3 internal error.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
    rich_markup_mode=None,
    context_settings={"max_content_width": 100},
)
app.add_typer(robot_cmd.app, name="robot")
kinematics_cmd.register(app)
compensation_cmd.register(app)
accuracy_cmd.register(app)
tour_cmd.register(app)
demo_cmd.register(app)
warm_cmd.register(app)
plot_cmd.register(app)
data_cmd.register(app)
server_cmd.register(app)
acspl_cmd.register(app)
analysis_cmd.register(app)
modal_cmd.register(app)
run_cmd.register(app)
calibrate_cmd.register(app)
measure_cmd.register(app)
dashboard_cmd.register(app)
ioc_cmd.register(app)


# Commands that evaluate the model at a pose or two: microseconds of kernel work, against about a
# second of numba start-up (typing context, loading the cached machine code) on the first jitted call.
# For them the kernels run interpreted (NUMBA_DISABLE_JIT), with the same code and results.
SINGLE_POSE_COMMANDS = ("ik", "fk", "check", "robot")   # acspl sweeps the workspace for its envelope


def main() -> None:
    """Console entry point."""
    if len(sys.argv) > 1 and sys.argv[1] in SINGLE_POSE_COMMANDS and "numba" not in sys.modules:
        os.environ.setdefault("NUMBA_DISABLE_JIT", "1")
    app()
