"""`hexaband warm`: compile the twin's and the model's numba kernels now, once, with a progress bar.

numba compiles a kernel on its first call and keeps the machine code in its cache (``cache=True``;
next to the sources, or under NUMBA_CACHE_DIR). Without this step the first command that simulates
pays for all of it while it runs (the first demo then runs slower than real time). ``make demo`` and
``make test`` run it right after installing; on a warm cache it only loads the cached code (a few
seconds). ``kernel_cache_cold`` tells whether the kernels a twin session cannot do without are in
the cache, for the "first run" line of the commands that simulate.
"""

from __future__ import annotations

import importlib
import tempfile
import time
from pathlib import Path
from typing import Annotated, Callable

import typer
from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn

from .common import COMMAND, RobotOption, console, err_console, robot_from_option

__all__ = ["ENTRY_KERNELS", "kernel_cache_cold", "warm_steps", "register"]

# The kernels every twin session compiles first (the cycle engine, a PTP's band-space check, the
# workspace check of a pose): most of the compile time; the small kernels they call come with them.
ENTRY_KERNELS = (("hexaband.sim.engine", "run_cycles"), ("hexaband.motion.dynamics", "_band_space_kernel"),
                 ("hexaband.robot.reachability", "_check_kernel"))


def _cached(module: str, name: str) -> bool:
    """True when numba's cache holds machine code of ``module.name`` for the present source."""
    dispatcher = getattr(importlib.import_module(module), name)
    try:
        # The index is keyed on the source file's stamp: a changed source reads as an empty index.
        return bool(dispatcher._cache._cache_file._load_index())
    except AttributeError:       # another numba's internals, or JIT disabled: no way to tell; assume warm
        return True


def kernel_cache_cold() -> bool:
    """True when a kernel of ENTRY_KERNELS has no cached machine code (this run would compile it)."""
    from ..robot.jit import jit_disabled

    return not jit_disabled() and not all(_cached(module, name) for module, name in ENTRY_KERNELS)


def warm_steps(robot, scratch: Path) -> list[tuple[str, Callable[[], None]]]:
    """(label, step) pairs that call every kernel a twin session, a plan's check and the model use."""
    import numpy as np

    from ..backends import connect
    from .demo_session import circle_path, demo_channels

    home = robot.home_pose
    poses = home + np.array([[0.01, 0.0, 0.02, 0.0, 0.05, 0.0], [0.0, -0.01, 0.0, 0.05, 0.0, 0.02]])
    state: dict = {}

    def model() -> None:
        robot.forward(robot.inverse(poses))
        robot.jacobian(poses)
        robot.conditioning(poses)
        robot.check(poses)
        for level in ("ideal", "winding", "full", "elastic"):
            tx = robot.transmission(level)
            tx.pose_from_counts(tx.counts(poses), guess=poses)

    def twin() -> None:
        ctl = state["ctl"] = connect("sim", robot=robot)
        state["recording"] = ctl.record(demo_channels(robot.axes), path=str(scratch / "warm.h5"))
        ctl.enable()
        ctl.home()

    def ptp() -> None:
        ctl = state["ctl"]
        for target in (poses[0], home):
            ctl.move_to(target)
            ctl.wait()

    def stream() -> None:
        ctl = state["ctl"]
        path = circle_path(robot, ctl.cycle_time)
        ctl.move_to(path[0])
        ctl.wait()
        ctl.move_along(path)
        ctl.wait()

    def stop() -> None:
        ctl = state["ctl"]
        ctl.move_to(home)
        ctl.wait()
        ctl.move_to(poses[1])
        ctl.sleep(0.05)
        ctl.halt()
        ctl.wait()
        state["recording"].stop()
        ctl.close()

    return [("robot model: kinematics, checks, band models", model), ("twin: cycle engine, enable, home", twin),
            ("twin: checked point-to-point moves", ptp), ("twin: a checked path stream", stream),
            ("twin: a stop along a move", stop)]


def warm(robot_file: RobotOption = None,
         quiet: Annotated[bool, typer.Option("--quiet", help="No progress bar, one line at the end.")] = False
         ) -> None:
    """Compile the numba kernels now (once after installing; cached for every later run)."""
    robot = robot_from_option(robot_file)
    cold = kernel_cache_cold()
    started = time.perf_counter()
    with tempfile.TemporaryDirectory(prefix="hexaband-warm-") as scratch:
        steps = warm_steps(robot, Path(scratch))
        with Progress(TextColumn("{task.description:<48}"), BarColumn(), TextColumn("{task.completed}/{task.total}"),
                      TimeElapsedColumn(), console=err_console, disable=quiet) as bar:
            task = bar.add_task("compiling the numba kernels" if cold else "loading the cached kernels",
                                total=len(steps))
            for label, step in steps:
                bar.update(task, description=label)
                step()
                bar.advance(task)
    what = "compiled" if cold else "already cached; loaded"
    console.print(f"numba kernels {what} in {time.perf_counter() - started:.1f} s", highlight=False)


def register(app: typer.Typer) -> None:
    app.command(**COMMAND)(warm)
