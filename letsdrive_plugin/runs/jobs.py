"""Batch runs of drives: the job of one drive and the resumable loop that runs many.

Evaluation (``letsdrive evaluate``) and expert-data collection (``letsdrive collect``) are
both this loop with their own worker function.  Job ``i`` of every planner drives map
``maps[i % len(maps)]`` with seed ``base_seed + i``, so planners are compared on the same
drives, and any row replays with ``letsdrive drive --map MAP --planner PLANNER --seed SEED``.

Rows go to an :class:`~letsdrive_plugin.runs.records.EpisodeStore` as each drive finishes; a
rerun skips the keys already there, so a killed run loses no finished drive and never counts
one twice.
"""
from __future__ import annotations

import sys
from collections.abc import Callable
from dataclasses import dataclass

from tqdm import tqdm

from sumo_scenarios import MapSpec, UserError

from .. import package_version
from .executors import Executor, LocalPoolExecutor, SerialExecutor
from .records import EpisodeStore, episode_key

KEEP_SEARCH = 20  # drives looked at per drive wanted before a kind of drive counts as absent


@dataclass(frozen=True)
class EpisodeJob:
    """One drive to run on the map ``spec``; ``crowd``: the crowd's settings beside its size
    (``--crowd``); ``output_dir`` is where its worker writes files (trajectories, data shards),
    if any."""

    spec: MapSpec
    planner: str
    seed: int
    mirror: str = "sumo"
    n_peds: int = 30
    crowd: tuple[tuple[str, float | str], ...] = ()
    max_time: float = 120.0
    output_dir: str | None = None
    planner_config: tuple[tuple[str, float | str], ...] = ()

    @property
    def settings(self) -> str:
        """The settings that change a drive's outcome (the mirror does not): the crowd's size,
        the time limit, the crowd's other settings as ``crowd.NAME``, the planner's."""
        extra = "".join(f",{k}={_text(v)}" for k, v in
                        (*((f"crowd.{k}", v) for k, v in self.crowd), *self.planner_config))
        return f"peds={self.n_peds},max_time={self.max_time:g}{extra}"

    def key(self) -> tuple:
        return episode_key({"map": self.spec.name, "planner": self.planner, "seed": self.seed, "settings": self.settings})

    def describe(self) -> str:
        return f"map={self.spec.name} planner={self.planner} seed={self.seed}"

    def run(self, **drive):
        """Drive it (``drive``: further :class:`DriveConfig` fields); returns the DriveResult."""
        from ..planners import make_planner
        from ..sim.crowd import CrowdConfig
        from ..sim.drive import DriveConfig, run_drive

        config = DriveConfig(map=self.spec, planner=self.planner, seed=self.seed, mirror=self.mirror,
                             max_time=self.max_time, crowd=CrowdConfig(n_peds=self.n_peds, **dict(self.crowd)), **drive)
        return run_drive(config, make_planner(self.planner, **dict(self.planner_config)))

    def row(self, result) -> dict:
        """The drive's row with this job's settings and the package version."""
        row = result.row()
        row.update(settings=self.settings, mirror=self.mirror, version=package_version(),
                   planner_config=dict(self.planner_config), crowd_config=dict(self.crowd))
        return row


def _text(value) -> str:
    """A setting as the row's settings string writes it: numbers in %g (true/false as 1/0)."""
    return f"{value:g}" if isinstance(value, (int, float)) else str(value)


def make_jobs(maps: list[MapSpec], planners: list[str], episodes: int, base_seed: int = 0,
              planner_configs: dict[str, dict] | None = None,
              keep: Callable[[MapSpec, int], bool] | None = None, **job) -> list[EpisodeJob]:
    """``episodes`` drives per planner, drive i on ``maps[i % len(maps)]`` with seed
    ``base_seed + i``; with ``keep(map, seed)``, the first ``episodes`` of those it keeps.
    ``planner_configs`` maps a planner name to its configuration overrides (e.g. a trial
    budget)."""
    configs = planner_configs or {}
    drives, i = [], 0
    while len(drives) < episodes:
        if keep is None or keep(maps[i % len(maps)], base_seed + i):
            drives.append(i)
        i += 1
        if i >= KEEP_SEARCH * episodes and len(drives) < episodes:
            raise UserError(f"only {len(drives)} of the first {i} drives on these maps are of the kind asked for; "
                            "ask for fewer --episodes or other maps")
    return [EpisodeJob(maps[i % len(maps)], p, base_seed + i, planner_config=tuple(sorted(configs.get(p, {}).items())), **job)
            for p in planners for i in drives]


def run_jobs(jobs: list, worker: Callable[[EpisodeJob], dict], store: EpisodeStore, workers: int = 1,
             executor: Executor | None = None, progress: bool = True, unit: str = "drive") -> list[dict]:
    """Run the jobs (anything with ``key()`` and ``describe()``, e.g. :class:`EpisodeJob`) whose
    keys are not yet in ``store`` with ``worker`` (a picklable module-level function), appending each row as it finishes.  Returns the rows of ``jobs``
    that are in the store (old and new); failures are reported on stderr."""
    done = store.load()
    todo = [j for j in jobs if j.key() not in done]
    executor = executor or (SerialExecutor() if workers == 1 else LocalPoolExecutor(workers))
    failures = []
    with tqdm(total=len(jobs), initial=len(jobs) - len(todo), unit=unit, disable=not progress,
              file=sys.stderr, dynamic_ncols=True) as bar:
        for job, result in executor.imap_unordered(worker, todo):
            if isinstance(result, BaseException):
                failures.append((job, result))
            elif job.key() not in done:
                store.append(result)
                done[job.key()] = result
            bar.update()
    for job, exc in failures:
        print(f"{unit} failed: {job.describe()}: {exc!r}", file=sys.stderr)
    return [done[j.key()] for j in jobs if j.key() in done]
