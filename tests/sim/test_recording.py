"""Data collection of the twin: an HDF5 recording survives a killed process up to its last flush,
periods sample every N-th cycle, bad channel names and a second collection are refused, and the
file holds exactly what the recording holds in memory."""

from __future__ import annotations

import json
import os
import select
import signal
import subprocess
import sys
import textwrap

import numpy as np
import pytest

import hexaband
from hexaband.errors import InputError
from hexaband.sim import ControllerError, read_recording
from hexaband.control import codes as B
from hexaband.sim import engine as E

# Every kind of channel with the unit its dataset must carry.
UNITS = {
    "time": "s", "X_APOS": "mm", "A_APOS": "deg", "APOS(6)": "deg", "RPOS(4)": "mm", "FPOS(0)": "mm",
    "FVEL(1)": "mm/s", "PE(2)": "mm", "MST(5)": "bits", "FAULT(6)": "bits", "band_force(1)": "N",
    "accel(z)": "m/s^2", "pose(x)": "m", "pose(c)": "rad", "velocity(vy)": "m/s", "velocity(wz)": "rad/s",
}
FLUSH_EVERY = 100
RECORDED_S = 0.35           # s recorded before the child is killed: 350 samples, 300 of them flushed

CHILD = textwrap.dedent("""
    import json, sys
    import numpy as np
    import hexaband

    path, memory, channels = sys.argv[1], sys.argv[2], json.loads(sys.argv[3])
    flush_every, seconds = int(sys.argv[4]), float(sys.argv[5])
    ctl = hexaband.connect("sim")
    ctl.enable()
    recording = ctl.record(channels, path=path, flush_every=flush_every)
    ctl.move_to(ctl.robot.home_pose + np.array([0.04, 0, 0, 0, 0, 0]))
    ctl.sleep(seconds)
    np.save(memory, np.stack([recording.data[c] for c in channels]))
    print("RECORDED", len(recording), flush=True)
    sys.stdin.read()      # wait, mid-move and with the file open, to be killed
""")


def move_and_record(ctl, channels, seconds=0.3, **options):
    """Record ``channels`` during a 10 mm x move from home and ``seconds`` of simulated time."""
    ctl.enable()
    recording = ctl.record(channels, **options)
    ctl.move_to(ctl.robot.home_pose + np.array([0.01, 0, 0, 0, 0, 0]))
    ctl.sleep(seconds)
    recording.stop()
    return recording


def test_killed_run_keeps_what_was_flushed(tmp_path):
    """A child process records every kind of channel to HDF5 with flush_every = 100 during a 40 mm
    move and is killed with SIGKILL 0.35 s in, without stop() and with the file open. The file still
    reads: more than n − flush_every and at most n of the n samples recorded (measured 300 of 350),
    equal to the child's in-memory samples, time rising by one cycle per sample, each channel with
    its unit attribute and the file with period_s = 0.001."""
    path, memory = tmp_path / "killed.h5", tmp_path / "memory.npy"
    script = tmp_path / "child.py"
    script.write_text(CHILD, encoding="utf-8")
    channels = list(UNITS)
    child = subprocess.Popen([sys.executable, str(script), str(path), str(memory), json.dumps(channels),
                              str(FLUSH_EVERY), str(RECORDED_S)],
                             stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        ready, _, _ = select.select([child.stdout], [], [], 120.0)
        line = child.stdout.readline() if ready else ""
        assert line.startswith("RECORDED"), f"child did not record: {line!r} {child.stderr.read() if not ready else ''}"
        recorded = int(line.split()[1])
        os.kill(child.pid, signal.SIGKILL)
        assert child.wait(timeout=30) == -signal.SIGKILL
    finally:
        if child.poll() is None:
            child.kill()
            child.wait()

    data, units, period = read_recording(path)
    in_memory = np.load(memory)
    n = len(data["time"])
    assert recorded == round(RECORDED_S / 0.001)
    assert recorded - FLUSH_EVERY < n <= recorded, f"{n} of {recorded} samples in the file"
    assert set(data) == set(channels) and all(len(v) == n for v in data.values())
    for k, channel in enumerate(channels):
        assert np.array_equal(data[channel], in_memory[k, :n]), channel
    assert units == UNITS
    assert period == pytest.approx(0.001)
    assert np.allclose(np.diff(data["time"]), 0.001, rtol=0, atol=1e-9)
    assert np.ptp(data["X_APOS"]) > 1.0, "the file does not hold the move"


@pytest.mark.parametrize("cycles", [2, 7])
def test_period_of_n_cycles_keeps_every_nth_sample(robot, cycles):
    """The same run twice (the twin is deterministic): recorded every cycle and every N cycles, the
    N-cycle recording is exactly every N-th sample of the other, starting with the first."""
    channels = ["time", "X_APOS", "FPOS(0)", "band_force(3)", "pose(z)"]
    with hexaband.connect("sim", robot=robot) as one, hexaband.connect("sim", robot=robot) as other:
        every = move_and_record(one, channels)
        sparse = move_and_record(other, channels, period=cycles * 0.001)
    assert len(sparse) == -(-len(every) // cycles)
    for channel in channels:
        assert np.array_equal(sparse.data[channel], every.data[channel][::cycles]), channel
    assert np.allclose(np.diff(sparse.data["time"]), cycles * 0.001, rtol=0, atol=1e-9)


@pytest.mark.parametrize("channel, named", [
    ("FPOS(9)", "'9'"), ("APOS(-1)", "APOS(-1)"), ("band_force(7)", "'7'"), ("band_force(0)", "'0'"),
    ("pose(q)", "'q'"), ("velocity(vw)", "'vw'"), ("accel(w)", "'w'"), ("FOO(1)", "'FOO'"),
    ("Q_APOS", "Q_APOS"), ("X_BOGUS", "BOGUS"), ("fpos 0", "fpos 0"), ("", "''"),
])
def test_bad_channel_name_is_refused_naming_it(ctl, tmp_path, channel, named):
    """record() with one bad channel among good ones raises InputError naming that channel; no
    collection starts and no file is created, so a correct record() works right after."""
    path = tmp_path / "bad.h5"
    with pytest.raises(InputError) as refused:
        ctl.record(["time", "FPOS(0)", channel, "pose(x)"], path=str(path))
    assert f"channel {channel!r}" in str(refused.value) and named in str(refused.value)
    assert not path.exists()
    assert ctl.glob[E.DC_PERIOD] == 0
    recording = ctl.record(["time"])
    ctl.sleep(0.005)
    recording.stop()
    assert len(recording) == 5


def test_second_concurrent_recording_is_refused(ctl):
    """A second record() while one runs raises ControllerError ?3065 and leaves the first one
    collecting every cycle; after stop() a new recording starts."""
    first = ctl.record(["time", "FPOS(0)"])
    ctl.sleep(0.01)
    with pytest.raises(ControllerError) as refused:
        ctl.record(["time"])
    assert refused.value.code == B.MOTION_IN_PROGRESS and "already running" in str(refused.value)
    ctl.sleep(0.01)
    first.stop()
    assert len(first) == 20
    assert np.allclose(np.diff(first.data["time"]), 0.001, rtol=0, atol=1e-9)
    second = ctl.record(["time"])
    ctl.sleep(0.003)
    second.stop()
    assert len(second) == 3


def test_a_channel_named_twice_is_refused_before_anything_is_collected(ctl, tmp_path):
    """The same channel twice is an InputError naming it; no file is made and collection does not start."""
    with pytest.raises(InputError, match=r"\['FPOS\(0\)'\] given more than once"):
        ctl.record(["time", "FPOS(0)", "FPOS(0)"], path=tmp_path / "twice.h5")
    assert not (tmp_path / "twice.h5").exists() and ctl.glob[E.DC_PERIOD] == 0
    recording = ctl.record(["time", "FPOS(0)"])
    ctl.sleep(0.002)
    recording.stop()
    assert len(recording) == 2


@pytest.mark.parametrize("flush_every", [1, 64, 1000])
def test_file_holds_exactly_the_recording_in_memory(ctl, tmp_path, flush_every):
    """Recorded to HDF5 with flush_every 1, 64 (not a divisor of the engine's 100-cycle chunks) and
    1000 (more than the run), the file read back after stop() holds every sample of every channel
    bit for bit as in memory, with the recording's period."""
    path = tmp_path / f"run{flush_every}.h5"
    recording = move_and_record(ctl, list(UNITS), seconds=0.45, path=str(path), flush_every=flush_every, period=0.002)
    data, units, period = read_recording(path)
    assert len(recording) == 225
    assert list(data) == list(UNITS) and units == UNITS
    assert period == recording.period == pytest.approx(0.002)
    for channel, values in recording.data.items():
        assert np.array_equal(data[channel], values), channel
