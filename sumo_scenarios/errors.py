"""The exceptions the project raises on purpose, at its lowest layer so that every package can
share them (dependencies point only toward ``sumo_scenarios``).

- :class:`LetsDriveError`: the base of all of them, for callers who want to catch ours only.
- :class:`UserError` (also a ``ValueError``): bad input the user can fix — an unknown map or
  planner, an invalid value, an unusable path; the message says what to do.  The ``letsdrive``
  command prints it as one line and exits 2; library callers catch it like any ``ValueError``.
- Failures that are not the user's (a planner that finds no path, say) derive from
  :class:`LetsDriveError` alone, in the package that raises them.
"""

import argparse
import os
from pathlib import Path


class LetsDriveError(Exception):
    """Base of the exceptions this project raises on purpose."""


class UserError(LetsDriveError, ValueError):
    """Bad input that the user can fix; the message says what to do."""


class MapSpecError(UserError):
    """A map description is invalid or unknown."""


class NetworkError(UserError):
    """A SUMO network could not be built or read."""


class ArgumentParser(argparse.ArgumentParser):
    """argparse that shows every option's default in ``--help`` and reports bad arguments as
    one line (no usage dump), exiting 2."""

    def __init__(self, *args, **kwargs):
        kwargs.setdefault("formatter_class", argparse.ArgumentDefaultsHelpFormatter)
        super().__init__(*args, **kwargs)

    def error(self, message: str):
        self.exit(2, f"{self.prog}: error: {message}\n")


def check_writable(path: str | Path, suffixes: tuple[str, ...] = ()) -> Path:
    """An output file ``path`` that can be written (in an existing, writable folder, with one
    of ``suffixes`` if given), checked before any work is done; else a :class:`UserError`."""
    path = Path(path)
    if suffixes and path.suffix.lower() not in suffixes:
        raise UserError(f"cannot write {path}: use a {' or '.join(suffixes)} file name")
    folder = path.parent if str(path.parent) else Path(".")
    if not folder.is_dir():
        raise UserError(f"cannot write {path}: folder {folder} does not exist")
    if not os.access(folder, os.W_OK) or (path.exists() and not os.access(path, os.W_OK)):
        raise UserError(f"cannot write {path}: permission denied")
    return path
