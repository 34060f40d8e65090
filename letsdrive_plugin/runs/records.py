"""Append-only run logs: one JSON line per finished episode, appended and fsynced as it
finishes (evaluation drives, benchmark episodes, data-collection shards).

A run killed mid-write leaves at most one partial last line; :meth:`EpisodeStore.load` drops
it (and truncates the file back to the last full line), and rows are keyed so that a rerun
neither repeats nor double-counts a finished drive.
"""
from __future__ import annotations

import json
import os
from pathlib import Path

from sumo_scenarios import UserError


def episode_key(row: dict) -> tuple:
    """Identity of a drive: the same key means the same drive (map, planner, seed, settings)."""
    return (row["map"], row["planner"], int(row["seed"]), row.get("settings", ""))


class EpisodeStore:
    """Rows keyed by ``key`` (default :func:`episode_key`)."""

    def __init__(self, path: Path, key=episode_key):
        self.key = key
        self.path = Path(path)
        try:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            with open(self.path, "a"):
                pass
        except OSError as exc:
            raise UserError(f"cannot write to {self.path.parent}: {exc.strerror or exc}") from None

    def load(self) -> dict[tuple, dict]:
        """All finished rows by key (first occurrence wins); repairs a torn last line."""
        rows: dict[tuple, dict] = {}
        good_bytes = 0
        with open(self.path, "rb") as f:
            data = f.read()
        for line in data.splitlines(keepends=True):
            if not line.endswith(b"\n"):
                break
            try:
                row = json.loads(line)
            except json.JSONDecodeError:
                break
            good_bytes += len(line)
            rows.setdefault(self.key(row), row)
        if good_bytes != len(data):
            with open(self.path, "r+b") as f:
                f.truncate(good_bytes)
        return rows

    def append(self, row: dict) -> None:
        line = (json.dumps(row, sort_keys=True) + "\n").encode()
        fd = os.open(self.path, os.O_WRONLY | os.O_APPEND)
        try:
            os.write(fd, line)
            os.fsync(fd)
        finally:
            os.close(fd)


def check_folder_settings(path: Path, wanted: dict, what: str) -> None:
    """A run folder holds one set of settings: write ``wanted`` to ``path`` on the first run,
    and refuse (naming the keys that differ) a later run with others; ``version`` may differ."""
    path = Path(path)
    wanted = json.loads(json.dumps(wanted))  # as it reads back (tuples become lists)
    if not path.exists():
        path.write_text(json.dumps(wanted, indent=1, sort_keys=True) + "\n")
        return
    try:
        have = json.loads(path.read_text())
    except json.JSONDecodeError:
        raise UserError(f"{path} is not valid JSON; remove it or use another --out") from None
    diff = sorted(k for k in wanted if k != "version" and have.get(k) != wanted[k])
    if diff:
        shown = ", ".join(f"{k}: {have.get(k)!r} there, {wanted[k]!r} now" for k in diff)
        raise UserError(f"{path.parent} holds {what} with other settings ({shown}); use another --out")


class RunLock:
    """Holds ``folder/.lock`` while a run writes there, so that a second run into the same
    folder is refused instead of interleaved.  The operating system drops the lock when the
    holder dies, so a killed run never leaves a stale one."""

    def __init__(self, folder: Path, command: str):
        self.path, self.command = Path(folder) / ".lock", command

    def __enter__(self) -> "RunLock":
        import fcntl

        try:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            self.fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o644)
        except OSError as exc:
            raise UserError(f"cannot write to {self.path.parent}: {exc.strerror or exc}") from None
        try:
            fcntl.flock(self.fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            holder = os.read(self.fd, 100).decode(errors="replace").strip() or "another process"
            os.close(self.fd)
            raise UserError(f"{self.path.parent} is in use by {holder}; wait for it to finish or use another --out") from None
        os.ftruncate(self.fd, 0)
        os.write(self.fd, f"{self.command} (pid {os.getpid()})".encode())
        return self

    def __exit__(self, *exc) -> None:
        os.close(self.fd)
