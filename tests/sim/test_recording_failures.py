"""A recording whose file cannot be written: the write error stops it with a RecordingError naming the
file and the cause, what was flushed before stays readable, the controller goes on, and the process
exits cleanly; a recording into a file keeps only its unwritten samples in memory."""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile
import textwrap

import numpy as np
import pytest

import hexaband
from hexaband.errors import HexabandError, RecordingError
from hexaband.sim import read_recording

CHANNELS = ["time", "X_APOS", "FPOS(0)"]


def _fail_flushes_after(rec, good: int) -> None:
    """Make the recording's file flush fail as a full disk does, after ``good`` successful flushes."""
    flush, count = rec._file.flush, [0]

    def failing():
        count[0] += 1
        if count[0] > good:
            raise OSError(28, "No space left on device")
        flush()

    rec._file.flush = failing


def test_an_injected_write_failure_stops_the_recording_not_the_controller(tmp_path):
    ctl = hexaband.connect("sim")
    path = tmp_path / "r.h5"
    rec = ctl.record(CHANNELS, path=str(path), flush_every=100)
    _fail_flushes_after(rec, 3)
    errors = []
    for _ in range(10):                                     # 100 samples a sleep: a flush each
        try:
            ctl.sleep(0.1)
        except RecordingError as exc:
            errors.append(exc)
    assert len(errors) == 1, errors                         # reported once, by the 4th flush's sleep
    assert isinstance(errors[0], HexabandError) and str(path) in str(errors[0])
    assert "No space left on device" in str(errors[0]) and errors[0].path == str(path)
    assert not rec.active and rec.error is not None
    t = ctl.time
    ctl.sleep(0.2)                                          # the controller goes on, without the recording
    assert ctl.time == pytest.approx(t + 0.2) and ctl.record(["time"]).stop() is None
    rec.stop()                                              # nothing more to report
    data, _, _ = read_recording(path)
    assert len(data["time"]) >= 300                         # the flushed samples stay in the file
    assert len(rec) == len(data["time"]) and np.array_equal(rec.data["time"], data["time"])
    ctl.close()


def test_a_file_recording_keeps_only_its_unwritten_samples_in_memory(tmp_path):
    ctl = hexaband.connect("sim")
    rec = ctl.record(CHANNELS, path=str(tmp_path / "long.h5"), flush_every=500)
    ctl.sleep(3.0)
    assert sum(b.shape[1] for b in rec._blocks) < 500       # the rest is in the file, not in memory
    assert len(rec) == 3000
    during = rec.data["time"]
    rec.stop()
    assert len(during) == 3000 and np.array_equal(rec.data["time"][:3000], during)
    assert np.allclose(np.diff(during), 1e-3)
    ctl.close()


def _mounted_small_filesystem():
    """A 512 kB tmpfs mounted for the test (None where the test may not mount one)."""
    where = tempfile.mkdtemp()
    try:
        done = subprocess.run(["mount", "-t", "tmpfs", "-o", "size=512k", "tmpfs", where], capture_output=True,
                              timeout=10)
    except (OSError, subprocess.TimeoutExpired):
        return None
    return where if done.returncode == 0 else None


def test_a_full_filesystem_is_reported_and_the_process_exits_cleanly():
    where = _mounted_small_filesystem()
    if where is None:
        pytest.skip("cannot mount a small filesystem here")
    try:
        script = textwrap.dedent(f"""
            import hexaband
            from hexaband.errors import RecordingError
            ctl = hexaband.connect("sim")
            rec = ctl.record({CHANNELS!r}, path={where!r} + "/r.h5")
            reported = 0
            for _ in range(40):
                try:
                    ctl.sleep(1.0)
                except RecordingError as exc:
                    reported += 1
                    assert "No space left" in str(exc), exc
            rec.stop()
            assert reported == 1 and ctl.time > 39.9, (reported, ctl.time)
            print(len(rec))
        """)
        done = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=300,
                              env=dict(os.environ))
        assert done.returncode == 0, done.stderr[-2000:]       # no SIGBUS, no segfault at exit
        data, _, _ = read_recording(os.path.join(where, "r.h5"))
        assert 1000 <= len(data["time"]) == int(done.stdout.split()[-1])
    finally:
        subprocess.run(["umount", where], capture_output=True, timeout=10)
        os.rmdir(where)


def test_a_long_file_recording_does_not_grow_the_process(tmp_path):
    from hexaband.control.recording import Recording

    def rss_mib() -> float:
        with open("/proc/self/statm") as f:
            return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE") / 2**20

    channels = [f"{family}({axis})" for family in ("FPOS", "PE", "RPOS", "APOS") for axis in range(7)]
    rec = Recording(channels, 1e-3, tmp_path / "long.h5", lambda r: None)
    block = np.random.default_rng(0).random((len(channels), 20))
    for _ in range(2000):                                   # 40 s at 1 kHz: 9 MiB of samples
        rec.append(block)
    before = rss_mib()
    for _ in range(10000):                                  # 200 s more: 45 MiB of samples
        rec.append(block)
    assert rss_mib() - before < 10 and len(rec) == 240_000
    rec.stop()
    assert len(read_recording(tmp_path / "long.h5")[0]["FPOS(0)"]) == 240_000


def test_a_write_failure_at_stop_is_reported_once_by_stop(tmp_path):
    ctl = hexaband.connect("sim")
    rec = ctl.record(CHANNELS, path=str(tmp_path / "r.h5"), flush_every=100)
    ctl.sleep(0.2)                                          # 200 samples written
    rec.flush_every = 10**6
    ctl.sleep(0.05)                                         # 50 waiting for the last write, at stop
    _fail_flushes_after(rec, 0)
    with pytest.raises(RecordingError, match="No space left"):
        rec.stop()
    rec.stop()                                              # nothing more
    assert not rec.active and len(read_recording(tmp_path / "r.h5")[0]["time"]) == 200
    ctl.sleep(0.1)
    assert ctl.record(["time"]).active                      # the controller records again
    ctl.close()
