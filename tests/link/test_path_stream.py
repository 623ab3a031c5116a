"""Timed PATH/POINT streams on the twin's terminal, in simulated time: the 50 places GSFREE counts,
the start at GO (/w) or at the first POINT, points joining the running motion, a dry queue."""

from __future__ import annotations

import pytest

import hexaband
from hexaband.control import codes


@pytest.fixture
def ctl(robot):
    c = hexaband.connect("sim", robot=robot)
    c.enable()
    yield c
    c.close()


def moving(ctl, axis: int = 0) -> bool:
    return bool(int(float(ctl.terminal(f"?MST({axis})"))) & 0x20)


def test_without_w_the_motion_starts_at_the_first_point_and_frees_places_as_it_runs(ctl):
    x0 = float(ctl.read("APOS(0)"))
    assert ctl.terminal("PATH/t (0,1)") == ""
    assert ctl.terminal(f"POINT (0,1), {x0 + 0.1!r}, 0, 100") == ""
    assert moving(ctl)                                            # started by its first point
    for k in range(2, 11):
        ctl.terminal(f"POINT (0,1), {x0 + 0.1 * k!r}, 0, 100")
    assert ctl.terminal("?GSFREE(0)") == "40"                     # ten points wait or run
    ctl.sleep(0.35)
    assert ctl.terminal("?GSFREE(0)") == "43"                     # three reached
    ctl.terminal("ENDS (0,1)")
    ctl.sleep(1.0)
    assert ctl.terminal("?GSFREE(0)") == "50" and not moving(ctl)
    assert float(ctl.read("APOS(0)")) == pytest.approx(x0 + 1.0, abs=1e-9)


def test_a_dry_queue_holds_at_the_last_point_and_goes_on_from_there(ctl):
    x0 = float(ctl.read("APOS(0)"))
    ctl.terminal("PATH/tw (0,1)")
    ctl.terminal(f"POINT (0,1), {x0 + 0.2!r}, 0, 100")
    ctl.sleep(0.2)
    assert not moving(ctl)                                        # /w: nothing before GO
    ctl.terminal("GO (0,1)")
    ctl.sleep(0.3)                                                # the one point ran, the queue is dry
    assert not moving(ctl) and float(ctl.read("APOS(0)")) == pytest.approx(x0 + 0.2, abs=1e-9)
    ctl.terminal(f"POINT (0,1), {x0 + 0.4!r}, 0, 100")
    assert moving(ctl)
    ctl.terminal("ENDS (0,1)")
    ctl.sleep(0.3)
    assert float(ctl.read("APOS(0)")) == pytest.approx(x0 + 0.4, abs=1e-9)


def test_the_fifty_first_point_and_a_refused_piece(ctl):
    x0 = float(ctl.read("APOS(0)"))
    ctl.terminal("PATH/tw (0,1)")
    for k in range(50):
        ctl.terminal(f"POINT (0,1), {x0 + 0.01 * k!r}, 0, 10")
    assert ctl.terminal("?GSFREE(0)") == "0"
    assert ctl.terminal(f"POINT (0,1), {x0!r}, 0, 10") == f"?{codes.BAD_ARGUMENT}"
    assert ctl.terminal("?GSFREE(0)") == "0"                      # the refusal took no place
    ctl.terminal("GO (0,1)")
    ctl.sleep(0.1)
    # A point 500 mm away in 10 ms is far above VEL: refused, the path dropped, MERR tells.
    assert ctl.terminal(f"POINT (0,1), {x0 + 500!r}, 0, 10").startswith("?")
    assert int(float(ctl.terminal("?MERR(0)"))) != 0
    ctl.sleep(1.0)
    assert not moving(ctl) and ctl.terminal("?GSFREE(0)") == "50"
    assert ctl.terminal("ENDS (0,1)").startswith("?")             # no open path any more
