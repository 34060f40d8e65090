"""Evaluation runs: the worker that drives a job and stores its row, and the resumable loop
with the paper's table at the end (see :mod:`letsdrive_plugin.runs.jobs` for jobs and seeds).
"""
from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from letsdrive_plugin.runs.executors import Executor
from letsdrive_plugin.runs.jobs import EpisodeJob, run_jobs
from letsdrive_plugin.runs.records import EpisodeStore, RunLock, check_folder_settings
from letsdrive_plugin.sim.drive import Frame

from .report import write_summary


def run_episode(job: EpisodeJob) -> dict:
    """Worker entry point: run the drive of ``job`` and return its row (with the drive's
    frames saved under ``job.output_dir`` if set)."""
    t0 = time.perf_counter()
    result = job.run(record=job.output_dir is not None)
    row = job.row(result)
    row["wall_s"] = time.perf_counter() - t0
    if job.output_dir is not None:
        row["trajectory"] = str(save_trajectory(result, Path(job.output_dir)))
    return row


def save_trajectory(result, folder: Path) -> Path:
    """Write a drive's frames as ``MAP-PLANNER-SEED.npz``: t (T,), car (T, 4) rear-axle x, y,
    yaw, v; ped_pos (T, N, 2); intention (T, N); colliding (T,); command (T, 2) steer, accel."""
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / f"{result.map}-{result.planner}-{result.seed}.npz"
    f = result.frames
    np.savez_compressed(path, t=np.array([x.t for x in f]), car=np.stack([x.car for x in f]),
                        ped_pos=np.stack([x.ped_pos for x in f]).astype(np.float32),
                        intention=np.stack([x.intention for x in f]).astype(np.int16),
                        colliding=np.array([x.colliding for x in f]),
                        command=np.array([x.command for x in f], np.float64).reshape(-1, 2))
    return path


def load_trajectory(path: Path) -> list[Frame]:
    """The frames of a drive saved by :func:`save_trajectory`."""
    with np.load(path) as z:
        commands = z["command"] if "command" in z.files else [None] * len(z["t"])  # older files have none
        return [Frame(float(t), car, pos, intention, bool(hit), None, None if c is None else (float(c[0]), float(c[1])))
                for t, car, pos, intention, hit, c in zip(z["t"], z["car"], z["ped_pos"].astype(np.float64),
                                                          z["intention"].astype(np.int64), z["colliding"], commands)]


def run_settings(jobs: list[EpisodeJob]) -> dict:
    """What every planner of one evaluation folder shares: the maps and the crowd's settings
    (planners and their budgets may differ; rows keep them apart)."""
    return {"maps": sorted({j.spec.name for j in jobs}), "peds": sorted({j.n_peds for j in jobs}),
            "max_time": sorted({j.max_time for j in jobs})}


def run_evaluation(jobs: list[EpisodeJob], out_dir: Path, workers: int = 1, executor: Executor | None = None,
                   progress: bool = True) -> list[dict]:
    """Run the jobs not yet in ``out_dir/episodes.jsonl``, appending each row as it finishes,
    then rewrite the summaries.  Returns the rows of ``jobs`` (old and new).  A folder holds
    one map set and crowd (``run.json``); a run with others, or a second run at once, is refused."""
    out_dir = Path(out_dir)
    with RunLock(out_dir, "letsdrive evaluate"):
        store = EpisodeStore(out_dir / "episodes.jsonl")
        check_folder_settings(out_dir / "run.json", run_settings(jobs), "an evaluation")
        rows = run_jobs(jobs, run_episode, store, workers, executor, progress)
        write_summary(list(store.load().values()), out_dir)
    return rows
