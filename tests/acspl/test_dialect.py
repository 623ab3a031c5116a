"""The dialect of exported programs and older drivers: program files, DISP, axis-suffixed names,
untyped declarations, numbered bits, START at a line, per-axis data collections, PST."""

from __future__ import annotations

import pytest

import hexaband
from hexaband.acspl import CompileError
from hexaband.errors import InputError
from hexaband.sim.programs.files import split_program_file

FILE = """#/ Controller version = 5.00
#/ User remarks = #0
GLOBAL stop_all(8)
GLOBAL INT FLAGS
LOCAL Axis
STOP
AUTOEXEC:
Axis = 2
DISP "axis", Axis, "of", 8
FLAGS.3 = 1
STOP
#8
GLOBAL stop_all(8)
ON stop_all(1) = 1; DISP "stop 1"; stop_all(1) = 0; RET
"""


def test_a_program_file_splits_into_its_buffers_with_buffer_line_numbers():
    parts = split_program_file(FILE)
    assert sorted(parts) == [0, 8]
    assert parts[0].splitlines()[0] == "GLOBAL stop_all(8)"      # headers belong to no buffer
    assert parts[8].splitlines()[1].startswith("ON stop_all(1)")
    with pytest.raises(InputError, match="buffer #12"):
        split_program_file("#12\nSTOP\n")
    with pytest.raises(InputError, match="appears twice"):
        split_program_file("#1\nSTOP\n#1\nSTOP\n")


def test_loading_runs_autoexec_disp_and_autoroutines(acspl_robot):
    ctl = hexaband.connect("sim", robot=acspl_robot)
    assert ctl.load_program_file(FILE) == [0, 8]
    ctl.sleep(0.02)
    assert list(ctl.programs.display) == ["axis 2 of 8"]
    assert ctl.read("FLAGS") == 8                                # FLAGS.3 = 1: a numbered bit
    ctl.write("stop_all(1)", 1)
    ctl.sleep(0.01)
    assert ctl.programs.display[-1] == "stop 1" and ctl.read("stop_all(1)") == 0
    assert int(ctl.read("PST(0)")) & 0x1 and not int(ctl.read("PST(0)")) & 0x2   # compiled, not running


def test_a_file_with_an_error_loads_nothing(acspl_robot):
    ctl = hexaband.connect("sim", robot=acspl_robot)
    with pytest.raises(CompileError) as err:
        ctl.load_program_file("#0\nGLOBAL REAL OK0\n#3\nX = = 1\n")
    assert (err.value.buffer, err.value.line) == (3, 1)
    assert ctl.program_listing(0) == ""


def test_axis_suffixed_names_and_start_at_a_line(acspl_ctl):
    acspl_ctl.terminal("VEL0=20;ACC0=400")
    assert acspl_ctl.read("VEL(0)") == 20 and acspl_ctl.read("ACC(X)") == 400
    assert acspl_ctl.terminal("?FPOSX") == acspl_ctl.terminal("?FPOS(0)")
    with pytest.raises(CompileError):
        acspl_ctl.load_program(1, "GLOBAL REAL VEL0\n")           # reserved, as VEL is
    acspl_ctl.load_program(1, "GLOBAL REAL L1, L2\nL1 = 1\nL2 = 2\nSTOP\n")
    acspl_ctl.terminal("start 1, 3")                              # from line 3: L1 stays 0
    acspl_ctl.sleep(0.01)
    assert (acspl_ctl.read("L1"), acspl_ctl.read("L2")) == (0, 2)


def test_data_collections_of_two_axes_run_side_by_side(acspl_ctl):
    acspl_ctl.terminal("GLOBAL REAL D1(2)(20), D2(2)(20)")
    acspl_ctl.terminal("DC/s 0, D1, 20, 1, APOS(0), TIME")
    acspl_ctl.terminal("DC/s 1, D2, 20, 2, APOS(1), TIME")
    assert sorted(acspl_ctl.programs.dcs) == [0, 1]
    acspl_ctl.sleep(0.01)
    acspl_ctl.terminal("STOPDC/s 0")
    assert sorted(acspl_ctl.programs.dcs) == [1]
    d1, d2 = acspl_ctl.read("D1"), acspl_ctl.read("D2")
    assert d1[1, 9] - d1[1, 0] == pytest.approx(9) and d2[1, 4] - d2[1, 0] == pytest.approx(8)
    acspl_ctl.terminal("GLOBAL REAL D3(2)(20)")
    acspl_ctl.terminal("DC/sw 2, D3, 20, 1, APOS(2), TIME")     # /w: held until the axis's GO
    acspl_ctl.sleep(0.005)
    assert acspl_ctl.read("D3(1)(0)") == 0
    acspl_ctl.terminal("GO 2")
    go_ms = acspl_ctl.read("TIME")
    acspl_ctl.sleep(0.005)
    assert acspl_ctl.read("D3(1)(0)") >= go_ms


def test_numbered_bits_in_a_block_and_suffixed_names_compile_natively(acspl_robot):
    """A user variable's bit written inside a BLOCK is stored back (that BLOCK stays Python); a BLOCK
    reading VEL0 and FDEF(1).#SLL has its native function and gives the Python values."""
    ctl = hexaband.connect("sim", robot=acspl_robot)
    ctl.load_program(0, "GLOBAL INT FL\nGLOBAL REAL R\nWHILE 1; BLOCK\n FL.3 = 1\nEND\n"
                        "BLOCK\n R = VEL0 * 2 + FDEF(1).#SLL + ACCX\nEND; END\n")
    blocks = ctl.programs.native_blocks(0)
    assert len(blocks) == 1
    assert ctl.programs.compile_native(0, timeout=120)
    ctl.start(0)
    ctl.sleep(0.01)
    assert ctl.read("FL") == 8
    assert ctl.read("R") == ctl.read("VEL(0)") * 2 + 1 + ctl.read("ACC(0)")
    assert blocks[0].native and blocks[0].declined == [0]
