"""`hexaband dashboard` serves the console and prints its URL; Ctrl-C stops it."""

from __future__ import annotations

import re
import signal
import subprocess
import sys
import time
import urllib.error
import urllib.request

import pytest


def test_dashboard_command_serves_the_console_on_loopback(tmp_path):
    command = [sys.executable, "-c", "from hexaband.cli import main; main()", "dashboard", "--port", "0",
               "--record-dir", str(tmp_path)]
    process = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        line = process.stdout.readline()
        # A token on loopback too (as Jupyter does): the printed URL carries it.
        match = re.search(r"http://127\.0\.0\.1:(\d+)/\?token=[A-Za-z0-9_\-]{16,}", line)
        assert match, line + process.stderr.read() if process.poll() is not None else line
        deadline = time.monotonic() + 10
        while True:
            try:
                with urllib.request.urlopen(match.group(0), timeout=2) as response:
                    assert response.status == 200 and "E-STOP" in response.read().decode()
                break
            except urllib.error.HTTPError:
                raise
            except OSError:
                if time.monotonic() > deadline:
                    raise
                time.sleep(0.1)
        with pytest.raises(urllib.error.HTTPError) as refused:
            urllib.request.urlopen(f"http://127.0.0.1:{match.group(1)}/", timeout=2)
        assert refused.value.code == 403
    finally:
        process.send_signal(signal.SIGINT)
        assert process.wait(timeout=10) == 0, process.stderr.read()
