"""The band table: a checked PTP or path hands the engine the motor lengths and model feed-forward its
check solved at every sample, and a cycle takes them only when its pose axes hold exactly a row's
values; what the twin commands is then what it would have solved, and anything off the table
(a stop along the path) is solved in the cycle."""

from __future__ import annotations

import numpy as np

import hexaband
from hexaband.cli.demo_session import circle_path
from hexaband.sim import engine as E

OFFSET = np.array([0.04, -0.02, 0.02, 0.12, -0.08, 0.15])   # m, rad from home


def _trace(robot, start_motion, use_table: bool, cycles: int, halt_at: int | None = None):
    """RPOS of the motor axes (mm) and TORQUE_FF (N·m) each cycle, with the band table or without it."""
    ctl = hexaband.connect("sim", robot=robot)
    ctl.enable()
    ctl.home()
    start_motion(ctl)
    rows = int(ctl.glob[E.BAND_ROWS])
    if not use_table:
        ctl.glob[E.BAND_ROWS] = 0
    references, torques, solved = [], [], 0
    for k in range(cycles):
        if k == halt_at:
            ctl.halt()
        ctl.sleep(ctl.cycle_time)
        references.append(ctl.axr[ctl.robot.axes, E.RPOS].copy())
        torques.append(ctl.mot[:, E.TORQUE_FF].copy())
        solved += bool(np.all(np.isfinite(ctl._work.conn_pose)))
    assert not ctl.faults
    return np.array(references), np.array(torques), rows, solved


def test_a_ptp_runs_on_its_table_and_commands_what_solving_would(robot):
    def ptp(ctl):
        ctl.move_to(ctl.robot.home_pose + OFFSET)

    table_refs, table_ff, rows, solved = _trace(robot, ptp, True, 700)
    plain_refs, plain_ff, _, plain_solved = _trace(robot, ptp, False, 700)
    assert rows > 500
    assert solved < 150 and plain_solved == 700    # the table's cycles solve nothing; without it every cycle does
    np.testing.assert_allclose(table_refs, plain_refs, rtol=0, atol=1e-9)       # mm
    np.testing.assert_allclose(table_ff, plain_ff, rtol=0, atol=1e-9)           # N·m


def test_a_path_runs_on_its_table_and_a_halt_falls_back_to_solving(robot):
    path = circle_path(robot, 1e-3)[:800]

    def along(ctl):
        ctl.move_to(path[0])
        ctl.wait()
        ctl.move_along(path)

    table_refs, table_ff, rows, solved = _trace(robot, along, True, 600, halt_at=300)
    plain_refs, plain_ff, _, _ = _trace(robot, along, False, 600, halt_at=300)
    assert rows == len(path) + 1
    assert solved >= 299     # from the halt on (its first cycle still at full speed) no cycle matches a row
    np.testing.assert_allclose(table_refs, plain_refs, rtol=0, atol=1e-9)
    np.testing.assert_allclose(table_ff, plain_ff, rtol=0, atol=1e-9)
