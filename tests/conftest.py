import json
import os
import signal
import subprocess
import sys
import time

import pytest

# A per-session cache keeps generated networks out of the user's home and shared between tests.
os.environ.setdefault("LETSDRIVE_CACHE", os.path.join(os.path.dirname(__file__), "..", ".pytest_cache", "letsdrive"))


def run_cli(*args, timeout=300, **kw):
    """Run ``letsdrive ARGS`` in a fresh interpreter; returns the CompletedProcess."""
    return subprocess.run([sys.executable, "-m", "letsdrive_plugin.cli", *map(str, args)],
                          capture_output=True, text=True, timeout=timeout, **kw)


@pytest.fixture
def cli():
    return run_cli


def kill_when_rows(cmd, log, rows=2, timeout=240):
    """Start ``cmd`` in its own process group, SIGKILL the group once ``log`` holds ``rows``
    JSON lines, and return the finished rows that survived."""
    proc = subprocess.Popen(cmd, start_new_session=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.time() + timeout
    while time.time() < deadline and proc.poll() is None:
        if log.exists() and len(log.read_text().splitlines()) >= rows:
            break
        time.sleep(0.05)
    os.killpg(proc.pid, signal.SIGKILL)  # the runner and its workers, mid-run
    proc.wait()
    return [json.loads(line) for line in log.read_text().splitlines() if line.endswith("}")]
