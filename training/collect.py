"""Expert data collection (paper §IV-B "Dataset"): drive the expert on the training maps and
keep sparse samples (H, I, alpha, a, V) of every drive.

Layout of a dataset folder::

    manifest.json        what produced it: planner and its config, crowd, samples per drive,
                         gamma, image layout and channels, rewards, package version
    episodes.jsonl       one row per finished drive (the drive's table row + shard, samples);
                         the index: a shard without a row here is not part of the dataset
    shards/MAP/PLANNER-SEED.npz   the samples of one drive (written atomically)

A shard holds S samples (S = min(samples per drive, decisions), chosen at random with the
drive's seed), arrays with a leading S axis:

==================  ==================================================================
images              (S, 9, 32, 32) float16, the history images H and I (:mod:`raster`)
car_hist            (S, 4, 3) float32, the car's rear-axle x, y (m), yaw (rad), newest first
ped_hist            (S, 4, N, 2) float32, pedestrian positions (m), newest first
path, path_offsets  the intended paths still ahead, concatenated (sum P, 2) float32, sample i
                    is ``path[path_offsets[i]:path_offsets[i + 1]]``
steer, accel        (S,) float32, the expert's command: front-wheel angle (rad), m/s^2
steer_bin           (S,) int8, steer in the authors' 14 bins of 5 degrees over +-35 degrees
acc_id              (S,) int8, 0 Maintain, 1 Accelerate, 2 Decelerate
speed               (S,) float32, the car's speed (m/s) at the decision
value, value_discounted   (S,) float32, the reward summed from the decision to the end of
                    the drive, undiscounted and discounted by gamma per decision
step, time          (S,) int32 decision index, float32 s
==================  ==================================================================

Rewards are the tree's (:meth:`Rewards.of_step`): -0.1 per decision, -0.1 per braking
decision, -1000 (v^2 + 0.5) for a collision; a drive that ends at the goal adds nothing
more, one that times out is charged its own time penalty again after its last decision
(:data:`TIMEOUT_LABEL`): with nothing added, its last decisions would be labelled as if the car
were nearly there (-0.1 for the very last), however far from the goal it stood.  The authors
train the value net on collision-free drives only; rows carry ``collision`` so a loader can
choose.
"""
from __future__ import annotations

import math
import os
import time
from dataclasses import asdict
from pathlib import Path

import numpy as np

from letsdrive_plugin import package_version
from letsdrive_plugin.driving.rewards import Rewards
from letsdrive_plugin.features.raster import (
    HistoryLayout,
    HistoryRaster,
    history_window,
)
from letsdrive_plugin.nets.heads import steer_bins
from letsdrive_plugin.runs.executors import Executor
from letsdrive_plugin.runs.jobs import EpisodeJob, run_jobs
from letsdrive_plugin.runs.records import EpisodeStore, RunLock, check_folder_settings

FORMAT = "letsdrive-expert-v1"
TIMEOUT_LABEL = "the drive's time penalty again"  # a timed-out drive's terminal value, recorded in manifests


def returns(rewards: np.ndarray, gamma: float) -> np.ndarray:
    """Sum of ``rewards[k:]`` discounted by ``gamma`` per step, for every k."""
    out = np.empty(len(rewards))
    acc = 0.0
    for k in range(len(rewards) - 1, -1, -1):
        acc = rewards[k] + gamma * acc
        out[k] = acc
    return out


def pick_samples(seed: int, decisions: int, samples: int) -> np.ndarray:
    """Sorted decision indices of a drive's samples: ``samples`` at random (all if fewer)."""
    rng = np.random.default_rng([int(seed), 20])
    return np.sort(rng.choice(decisions, size=min(samples, decisions), replace=False))


def drive_samples(result, samples: int, gamma: float, layout: HistoryLayout = HistoryLayout(),
                  rewards: Rewards = Rewards()) -> dict[str, np.ndarray]:
    """The shard arrays of a drive run with ``log_decisions`` (see the module docstring)."""
    log = result.log
    if not log:
        raise ValueError("the drive has no decision log; run it with log_decisions=True")
    raster = HistoryRaster(result.scenario, layout)
    cars = np.stack([d.obs.car for d in log])
    peds = np.stack([d.obs.ped_pos for d in log])
    r = np.array([rewards.of_step(d.accel, d.crash_speed) for d in log])
    if result.outcome == "timeout":  # not there within the limit: worth as long again
        r = np.append(r, rewards.time * len(log))
    picks = pick_samples(result.seed, len(log), samples)
    paths = [np.empty((0, 2)) if log[k].path is None else np.asarray(log[k].path) for k in picks]
    images, car_hist, ped_hist = [], [], []
    for k, path in zip(picks, paths):
        c, p = history_window(cars, peds, k, layout.frames)
        images.append(raster.image(c, p, path))
        car_hist.append(c)
        ped_hist.append(p)
    steer = np.array([log[k].steer for k in picks])
    accel = np.array([log[k].accel for k in picks])
    vehicle = raster.vehicle
    return {
        "images": np.stack(images).astype(np.float16),
        "car_hist": np.stack(car_hist).astype(np.float32),
        "ped_hist": np.stack(ped_hist).astype(np.float32),
        "path": np.concatenate(paths).astype(np.float32),
        "path_offsets": np.cumsum([0] + [len(p) for p in paths]).astype(np.int64),
        "steer": steer.astype(np.float32),
        "accel": accel.astype(np.float32),
        "steer_bin": steer_bins(steer, vehicle.max_steer),
        "acc_id": np.where(accel > 0, 1, np.where(accel < 0, 2, 0)).astype(np.int8),
        "speed": cars[picks, 3].astype(np.float32),
        "value": returns(r, 1.0)[picks].astype(np.float32),
        "value_discounted": returns(r, gamma)[picks].astype(np.float32),
        "step": picks.astype(np.int32),
        "time": np.array([log[k].obs.time for k in picks], np.float32),
    }


def shard_path(root: Path, map_name: str, planner: str, seed: int) -> Path:
    return Path(root) / "shards" / map_name / f"{planner}-{seed:06d}.npz"


def collect_episode(job: EpisodeJob, samples: int = 20, gamma: float = 0.95) -> dict:
    """Worker entry point: drive ``job`` with the decision log, write its shard under
    ``job.output_dir`` (atomically) and return the row."""
    t0, c0 = time.perf_counter(), time.process_time()
    result = job.run(log_decisions=True)
    data = drive_samples(result, samples, gamma)
    out = shard_path(Path(job.output_dir), result.map, result.planner, result.seed)
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.with_name(out.name + ".tmp.npz")
    np.savez_compressed(tmp, **data)
    os.replace(tmp, out)
    row = job.row(result)
    row.update(shard=str(out.relative_to(job.output_dir)), samples=len(data["step"]),
               wall_s=time.perf_counter() - t0, cpu_s=time.process_time() - c0)
    return row


def manifest(jobs: list[EpisodeJob], samples: int, gamma: float) -> dict:
    """What a dataset's settings are; a folder only ever holds one set of them."""
    job = jobs[0]
    layout = HistoryLayout()
    return {
        "format": FORMAT, "planner": job.planner, "planner_config": dict(job.planner_config),
        "peds": job.n_peds, "max_time": job.max_time, "mirror": job.mirror, "samples_per_drive": samples,
        "gamma": gamma, "layout": asdict(layout), "channels": layout.channel_names(), "rewards": asdict(Rewards()),
        "timeout_label": TIMEOUT_LABEL,
        "version": package_version(),
        **({"crowd_config": dict(job.crowd)} if job.crowd else {}),  # absent for the default crowd
    }


def run_collection(jobs: list[EpisodeJob], out_dir: Path, samples: int = 20, gamma: float = 0.95, workers: int = 1,
                   executor: Executor | None = None, progress: bool = True) -> list[dict]:
    """Collect the drives of ``jobs`` (all with ``output_dir`` = ``out_dir``) not yet in
    ``out_dir/episodes.jsonl``; returns the rows of ``jobs`` (old and new)."""
    from functools import partial

    out_dir = Path(out_dir)
    if not jobs:
        return []
    if any(Path(j.output_dir or "") != out_dir for j in jobs):
        raise ValueError("every collection job must have output_dir = out_dir")
    with RunLock(out_dir, "letsdrive collect"):
        store = EpisodeStore(out_dir / "episodes.jsonl")
        check_folder_settings(out_dir / "manifest.json", manifest(jobs, samples, gamma), "a dataset")
        worker = partial(collect_episode, samples=samples, gamma=gamma)
        return run_jobs(jobs, worker, store, workers, executor, progress)


def collection_rate(rows: list[dict]) -> dict:
    """Samples per core-hour (CPU time of the drives) and per wall-hour of one worker."""
    n = sum(r["samples"] for r in rows)
    cpu, wall = sum(r["cpu_s"] for r in rows), sum(r["wall_s"] for r in rows)
    return {"drives": len(rows), "samples": n, "samples_per_core_hour": n / cpu * 3600 if cpu else math.nan,
            "samples_per_worker_hour": n / wall * 3600 if wall else math.nan}
