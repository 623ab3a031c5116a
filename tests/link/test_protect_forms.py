"""--protect holds where variables are written: generated forms of a write, terminal and program."""

from __future__ import annotations

import itertools

import pytest

from hexaband.control import codes
from hexaband.link import TwinServer

# Index expressions that all name axis 0 (comparisons, sums, products, nested parentheses).
INDICES = ["0", "(0)", "0*(1>2)", "(1>2)*0", "0+(1<2)*0", "0*(2>1)", "0*(1>0)", "0+(0<1)-1", "1-(0<1)", "(0=0)-1",
           "((0))", "2-2", "V9*0", "ABS(0)", " 0 "]
# What stands before the write on its line.
PREFIXES = ["", "L1: ", "V9 = 1; ", "IF 1; ", "!x\r"]
TARGETS = {"FMASK": "0", "SRLIMIT": "1e9", "SLLIMIT": "-1e9", "CERRV": "1e9", "XVEL": "1e12", "XACC": "1e12",
           "FDEF": "0"}


def _forms():
    for (name, value), index, prefix in itertools.product(TARGETS.items(), INDICES, PREFIXES):
        end = "; END" if prefix.startswith("IF") else ""
        yield f"{prefix}{name}({index}) = {value}{end}"
    yield "FMASK(0).#CPE = 0"
    yield "X_SRLIMIT = 1e9"
    yield "MFLAGS(0).#DEFCON = 1"
    yield "fmask(0)=0"
    yield "SRLIMIT0 = 1e9"
    yield "FDEFX = 0"
    yield "FDEF(0).#SRL = 0"
    yield "V9 = 0; FMASK(V9) = 0"


FORMS = list(_forms())


@pytest.fixture(scope="module")
def protected(robot):
    with TwinServer(robot, port=0, realtime=False, protect=True) as server:
        yield server


def _snapshot(t) -> list[str]:
    return [t.ask(f"?{name}(0)") for name in TARGETS] + [t.ask("?MFLAGS(0)")]


def test_every_generated_form_of_a_protected_write_is_refused_at_the_terminal(protected, terminal_at):
    t = terminal_at(protected.address)
    t.ask("GLOBAL REAL V9")
    before = _snapshot(t)
    for form in FORMS:
        for line in form.split("\r"):
            reply = t.ask(line)
        assert reply == f"?{codes.PROTECTED}", form
    assert _snapshot(t) == before
    assert t.ask("VEL(0) = 50") == "" and float(t.ask("?VEL(0)")) == 50      # other writes go on


def test_a_program_from_the_network_stops_at_its_protected_write(protected, terminal_at):
    t = terminal_at(protected.address)
    before = _snapshot(t)
    for k, form in enumerate(FORMS[::7]):
        t.send(f"#2W\rGLOBAL REAL V9\rL0: {form}\rSTOP\r#\r")
        assert t.reply() == "", form
        assert t.ask("START 2") == ""
        for _ in range(200):
            status = t.ask("#2S").split()
            if status[0] == "0":
                break
        assert status[2] == str(codes.PROTECTED), (form, status)
    assert _snapshot(t) == before


def test_a_program_loaded_locally_still_writes_under_protect(robot, terminal_at):
    with TwinServer(robot, port=0, realtime=False, protect=True) as server:
        ctl = server.twin.controller
        with server.twin.locked():                              # as sim-server --program loads its files
            ctl.load_program(3, "CERRV(0) = 1.5\nSTOP\n")      # the server's own program, not the network's
        t = terminal_at(server.address)
        assert t.ask("START 3") == ""
        for _ in range(200):
            if t.ask("#3S").startswith("0 "):
                break
        assert t.ask("#3S").split()[2] == "0" and float(t.ask("?CERRV(0)")) == 1.5



def test_a_protected_server_with_the_envelope_keeps_it_against_its_clients(robot, terminal_at):
    from hexaband.motion.envelope import install_envelope
    from hexaband.sim.controller import SimController

    ctl = SimController(robot, realtime=False)
    envelope = install_envelope(ctl, robot)
    with TwinServer(robot, port=0, realtime=False, protect=True, controller=ctl) as server:
        t = terminal_at(server.address)
        assert float(t.ask("?XVEL(2)")) == pytest.approx(envelope.xvel[2], rel=1e-8)
        assert t.ask("XVEL(2*(1>0)) = 1e12") == f"?{codes.PROTECTED}"
        assert t.ask("VEL(Z) = 1e9") == "?2034"
        assert t.ask("#9S").split()[0] == "1"               # the supervisor runs
