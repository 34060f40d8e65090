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
