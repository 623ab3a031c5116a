"""Command statements are one table: an entry added there is parsed, checked and executed by the
twin's buffers and terminal with nothing else changed."""

from __future__ import annotations

import pytest

from hexaband.acspl import CompileError
from hexaband.acspl import errors as codes
from hexaband.acspl.commands import COMMANDS, Command, no_check


def test_a_new_command_is_one_entry(acspl_ctl, monkeypatch):
    calls = []

    def execute(machine, axes, values, switches):
        calls.append((axes, values, switches))
        machine.disable(axes)

    def check(switches, n_axes, n_values):
        return (codes.BAD_ARGUMENT, "MARK takes one value") if n_values != 1 else None

    monkeypatch.setitem(COMMANDS, "MARK", Command(check, execute))
    acspl_ctl.enable()
    acspl_ctl.sleep(0.01)
    acspl_ctl.load_program(0, "GLOBAL INT DONE\nMARK/x (0,1), 2.5\nDONE = 1")
    acspl_ctl.start(0)
    acspl_ctl.wait_program(0, timeout=0.1)
    assert calls == [([0, 1], [2.5], "X")] and acspl_ctl.read("DONE") == 1
    assert acspl_ctl.program_status(0)["error"] is None
    assert list(acspl_ctl.enabled) == [False, False, True, True, True, True]
    acspl_ctl.programs.immediate("MARK ALL, 1")             # terminal lines read the same table
    assert calls[-1] == (list(range(8)), [1.0], "") and not any(acspl_ctl.enabled)
    with pytest.raises(CompileError) as err:
        acspl_ctl.load_program(1, "MARK X")
    assert (err.value.code, err.value.line, err.value.column) == (codes.BAD_ARGUMENT, 1, 1)
    assert "MARK takes one value" in str(err.value)


def test_every_command_has_an_entry_that_runs_in_the_twin(acspl_ctl):
    for name in ("ENABLE", "DISABLE", "PTP", "JOG", "HALT", "KILL", "FCLEAR", "PATH", "POINT", "ENDS"):
        assert isinstance(COMMANDS[name], Command)
    acspl_ctl.programs.immediate("ENABLE ALL")
    acspl_ctl.sleep(0.02)
    start = acspl_ctl.read("APOS(0)")
    acspl_ctl.programs.immediate("PTP/r X, 1")
    acspl_ctl.wait(timeout=2.0)
    assert acspl_ctl.read("APOS(0)") == pytest.approx(start + 1.0, abs=1e-9)
    acspl_ctl.programs.immediate("KILL ALL")
    acspl_ctl.programs.immediate("DISABLE ALL")
    assert not any(acspl_ctl.enabled)


def test_no_check_accepts_anything():
    assert no_check("RV", 3, 7) is None
