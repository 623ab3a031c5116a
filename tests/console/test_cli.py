"""`hexaband dashboard` serves the console and prints its URL; Ctrl-C stops it."""

from __future__ import annotations

import re
import signal
import subprocess
import sys
import time
import urllib.request


def test_dashboard_command_serves_the_console_on_loopback(tmp_path):
    command = [sys.executable, "-c", "from hexaband.cli import main; main()", "dashboard", "--port", "0",
               "--record-dir", str(tmp_path)]
    process = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        line = process.stdout.readline()
        match = re.search(r"http://127\.0\.0\.1:(\d+)/", line)
        assert match, line + process.stderr.read() if process.poll() is not None else line
        deadline = time.monotonic() + 10
        while True:
            try:
                with urllib.request.urlopen(match.group(0), timeout=2) as response:
                    assert response.status == 200 and "E-STOP" in response.read().decode()
                break
            except OSError:
                if time.monotonic() > deadline:
                    raise
                time.sleep(0.1)
    finally:
        process.send_signal(signal.SIGINT)
        assert process.wait(timeout=10) == 0, process.stderr.read()
