import os
import subprocess
import sys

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
