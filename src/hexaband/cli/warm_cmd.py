"""`hexaband warm`: compile the twin's and the model's numba kernels now, once, with a progress bar.

numba compiles a kernel on its first call and keeps the machine code in its cache (``cache=True``;
next to the sources, or under NUMBA_CACHE_DIR). Without this step the first command that simulates
pays for all of it while it runs (the first demo then runs slower than real time). ``make demo`` and
``make test`` run it right after installing; on a warm cache it only loads the cached code (a few
seconds). ``kernel_cache_cold`` tells whether the kernels a twin session cannot do without are in
the cache, for the "first run" line of the commands that simulate.
"""

from __future__ import annotations

import os
import sys
import tempfile
import time
from pathlib import Path
from typing import Annotated, Callable

import typer
from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn

from .common import COMMAND, RobotOption, console, err_console, readable_file, robot_from_option

__all__ = ["ENTRY_KERNELS", "kernel_cache_cold", "warm_steps", "register"]

# The kernels every twin session compiles first (the cycle engine, a PTP's band-space check, the
# workspace check of a pose): most of the compile time; the small kernels they call come with them.
# Named by source file (in the package) and function, because importing their modules compiles the
# kernels declared with signatures: the question must be answered before anything is imported.
ENTRY_KERNELS = (("sim/engine.py", "run_cycles"), ("motion/dynamics.py", "_band_space_kernel"),
                 ("robot/reachability.py", "_check_kernel"))


def _cached(py_file: Path, qualname: str) -> bool:
    """True when numba's cache holds machine code of ``qualname`` in ``py_file`` for the source as it is.

    Looks where numba would (its own cache locators, NUMBA_CACHE_DIR first) for the function's index
    and reads it as numba does: numba's version, then the source stamp the index was made for.
    """
    import pickle
    from types import SimpleNamespace

    import numba
    from numba.core.caching import CacheImpl

    stub = SimpleNamespace(__code__=SimpleNamespace(co_firstlineno=0))     # a locator reads only this
    locator = next((loc for cls in CacheImpl._locator_classes
                    if (loc := cls.from_function(stub, str(py_file))) is not None), None)
    if locator is None:
        return False
    stamp = locator.get_source_stamp()
    suffix = f"py{sys.version_info.major}{sys.version_info.minor}.nbi"
    for index in Path(locator.get_cache_path()).glob(f"{py_file.stem}.{qualname}-*.{suffix}"):
        with open(index, "rb") as f:
            if pickle.load(f) != numba.__version__:
                continue
            cached_stamp, overloads = pickle.loads(f.read())
        if cached_stamp == stamp and overloads:
            return True
    return False


def kernel_cache_cold() -> bool:
    """True when a kernel of ENTRY_KERNELS has no cached machine code (this run would compile it)."""
    from .. import __file__ as package_init

    if os.environ.get("NUMBA_DISABLE_JIT", "0").strip() not in ("", "0"):    # as robot.jit reads it
        return False
    root = Path(package_init).parent
    try:
        return not all(_cached(root / path, name) for path, name in ENTRY_KERNELS)
    except Exception:        # numba's cache layout changed: no way to tell, and no line is better than a wrong one
        return False


def warm_steps(robot_file: Path | None, scratch: Path) -> list[tuple[str, Callable[[], None]]]:
    """(label, step) pairs that call every kernel a twin session, a plan's check and the model use.

    The first step loads the robot: importing the model compiles its kernels declared with signatures.
    """
    import numpy as np

    state: dict = {}

    def model() -> None:
        robot = state["robot"] = robot_from_option(robot_file)
        home = state["home"] = robot.home_pose
        poses = state["poses"] = home + np.array([[0.01, 0.0, 0.02, 0.0, 0.05, 0.0], [0.0, -0.01, 0.0, 0.05, 0.0, 0.02]])
        robot.forward(robot.inverse(poses))
        robot.jacobian(poses)
        robot.conditioning(poses)
        robot.check(poses)
        for level in ("ideal", "winding", "full", "elastic"):
            tx = robot.transmission(level)
            tx.pose_from_counts(tx.counts(poses), guess=poses)

    def twin() -> None:
        from ..backends import connect
        from .demo_session import demo_channels

        robot = state["robot"]
        ctl = state["ctl"] = connect("sim", robot=robot)
        state["recording"] = ctl.record(demo_channels(robot.axes), path=str(scratch / "warm.h5"))
        ctl.enable()
        ctl.home()

    def ptp() -> None:
        ctl = state["ctl"]
        for target in (state["poses"][0], state["home"]):
            ctl.move_to(target)
            ctl.wait()

    def stream() -> None:
        from .demo_session import circle_path

        ctl = state["ctl"]
        path = circle_path(state["robot"], ctl.cycle_time)
        ctl.move_to(path[0])
        ctl.wait()
        ctl.move_along(path)
        ctl.wait()

    def stop() -> None:
        ctl = state["ctl"]
        ctl.move_to(state["home"])
        ctl.wait()
        ctl.move_to(state["poses"][1])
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
    if robot_file is not None:
        readable_file("--robot", robot_file)
    cold = kernel_cache_cold()
    started = time.perf_counter()
    with tempfile.TemporaryDirectory(prefix="hexaband-warm-") as scratch:
        steps = warm_steps(robot_file, Path(scratch))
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
