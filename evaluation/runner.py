"""Batch runs: the jobs of an evaluation, the worker function, and the resumable loop.

Episode ``i`` of every planner drives map ``maps[i % len(maps)]`` with seed ``base_seed + i``,
so planners are compared on the same drives, and any row can be replayed with
``letsdrive drive --map MAP --planner PLANNER --seed SEED``.
"""
from __future__ import annotations

import sys
import time
from dataclasses import dataclass
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path

import numpy as np
from tqdm import tqdm

from sumo_scenarios import MapSpec

from .executors import Executor, LocalPoolExecutor, SerialExecutor
from .report import write_summary
from letsdrive_plugin.records import EpisodeStore, episode_key


@dataclass(frozen=True)
class EpisodeJob:
    """One drive to run on the map ``spec``."""

    spec: MapSpec
    planner: str
    seed: int
    mirror: str = "sumo"
    n_peds: int = 30
    max_time: float = 120.0
    trajectory_dir: str | None = None
    planner_config: tuple[tuple[str, float], ...] = ()

    @property
    def settings(self) -> str:
        """The settings that change a drive's outcome (the mirror does not)."""
        extra = "".join(f",{k}={v:g}" for k, v in self.planner_config)
        return f"peds={self.n_peds},max_time={self.max_time:g}{extra}"

    def key(self) -> tuple:
        return episode_key({"map": self.spec.name, "planner": self.planner, "seed": self.seed, "settings": self.settings})


def make_jobs(maps: list[MapSpec], planners: list[str], episodes: int, base_seed: int = 0,
              planner_configs: dict[str, dict] | None = None, **drive) -> list[EpisodeJob]:
    """``episodes`` drives per planner, cycling over ``maps``; ``planner_configs`` maps a
    planner name to its configuration overrides (e.g. a trial budget)."""
    configs = planner_configs or {}
    return [EpisodeJob(maps[i % len(maps)], p, base_seed + i, planner_config=tuple(sorted(configs.get(p, {}).items())), **drive)
            for p in planners for i in range(episodes)]


def _package_version() -> str:
    try:
        return version("letsdrive")
    except PackageNotFoundError:
        return "unknown"


def run_episode(job: EpisodeJob) -> dict:
    """Worker entry point: run the drive of ``job`` and return its row."""
    from letsdrive_plugin.crowd import CrowdConfig
    from letsdrive_plugin.drive import DriveConfig, run_drive
    from letsdrive_plugin.planners import make_planner

    t0 = time.perf_counter()
    result = run_drive(DriveConfig(map=job.spec, planner=job.planner, seed=job.seed, mirror=job.mirror,
                                   max_time=job.max_time, crowd=CrowdConfig(n_peds=job.n_peds),
                                   record=job.trajectory_dir is not None),
                       make_planner(job.planner, **dict(job.planner_config)))
    row = result.row()
    row.update(settings=job.settings, mirror=job.mirror, version=_package_version(),
               planner_config=dict(job.planner_config), wall_s=time.perf_counter() - t0)
    if job.trajectory_dir is not None:
        row["trajectory"] = str(save_trajectory(result, Path(job.trajectory_dir)))
    return row


def save_trajectory(result, folder: Path) -> Path:
    """Write a drive's frames as ``MAP-PLANNER-SEED.npz``: t (T,), car (T, 4) rear-axle x, y,
    yaw, v; ped_pos (T, N, 2); intention (T, N); colliding (T,)."""
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / f"{result.map}-{result.planner}-{result.seed}.npz"
    f = result.frames
    np.savez_compressed(path, t=np.array([x.t for x in f]), car=np.stack([x.car for x in f]),
                        ped_pos=np.stack([x.ped_pos for x in f]).astype(np.float32),
                        intention=np.stack([x.intention for x in f]).astype(np.int16),
                        colliding=np.array([x.colliding for x in f]))
    return path


def run_evaluation(jobs: list[EpisodeJob], out_dir: Path, workers: int = 1, executor: Executor | None = None,
                   progress: bool = True) -> list[dict]:
    """Run the jobs not yet in ``out_dir/episodes.jsonl``, appending each row as it finishes,
    then rewrite the summaries.  Returns the rows of ``jobs`` (old and new)."""
    out_dir = Path(out_dir)
    store = EpisodeStore(out_dir / "episodes.jsonl")
    done = store.load()
    todo = [j for j in jobs if j.key() not in done]
    executor = executor or (SerialExecutor() if workers == 1 else LocalPoolExecutor(workers))
    failures = []
    with tqdm(total=len(jobs), initial=len(jobs) - len(todo), unit="drive", disable=not progress,
              file=sys.stderr, dynamic_ncols=True) as bar:
        for job, result in executor.imap_unordered(run_episode, todo):
            if isinstance(result, BaseException):
                failures.append((job, result))
            elif job.key() not in done:
                store.append(result)
                done[job.key()] = result
            bar.update()
    for job, exc in failures:
        print(f"drive failed: map={job.spec.name} planner={job.planner} seed={job.seed}: {exc!r}", file=sys.stderr)
    rows = [done[j.key()] for j in jobs if j.key() in done]
    write_summary(list(store.load().values()), out_dir)
    return rows
