"""``letsdrive evaluate --study``: one planner after another drives the given vehicles of a
user's SUMO study, one study run per drive (resumable: rows append as drives finish)."""
from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path

from letsdrive_plugin import package_version
from letsdrive_plugin.runs.jobs import run_jobs
from letsdrive_plugin.runs.records import EpisodeStore, RunLock

from .report import STUDY_COLUMNS, STUDY_HEADERS, write_summary


def study_key(row: dict) -> tuple:
    """Identity of a study drive: vehicle, planner, seed and settings (the study is in the settings)."""
    return (row["vehicle"], row["planner"], int(row["seed"]), row["settings"])


@dataclass(frozen=True)
class StudyJob:
    """Vehicle ``vehicle`` of the study ``sumocfg`` driven by ``planner`` (``seed``: SUMO's and
    the planner's) at ``max_speed`` m/s and ``max_accel`` m/s^2 through a ``size`` m window."""

    sumocfg: str
    vehicle: str
    planner: str
    seed: int = 0
    max_speed: float = 1.5
    max_accel: float = 1.5
    size: float = 40.0
    planner_config: tuple[tuple[str, float | str], ...] = ()

    @property
    def settings(self) -> str:
        extra = "".join(f",{k}={v}" for k, v in self.planner_config)
        return (f"study={Path(self.sumocfg).parent.name},max_speed={self.max_speed:g},max_accel={self.max_accel:g},"
                f"size={self.size:g}{extra}")

    def key(self) -> tuple:
        return study_key({"vehicle": self.vehicle, "planner": self.planner, "seed": self.seed, "settings": self.settings})

    def describe(self) -> str:
        return f"study={self.sumocfg} vehicle={self.vehicle} planner={self.planner}"


def run_study_drive(job: StudyJob) -> dict:
    """Worker entry point: the study run with ``job.vehicle`` driven; its row."""
    from letsdrive_plugin.planners import make_planner
    from letsdrive_plugin.studies.attach import attach
    from letsdrive_plugin.studies.controller import StudySettings

    t0 = time.perf_counter()
    row = attach(job.sumocfg, job.vehicle, make_planner(job.planner, **dict(job.planner_config)),
                 settings=StudySettings(size=job.size), max_speed=job.max_speed, seed=job.seed, max_accel=job.max_accel)
    return {**row, "settings": job.settings, "version": package_version(), "planner_config": dict(job.planner_config),
            "wall_s": time.perf_counter() - t0}


def run_study_evaluation(jobs: list[StudyJob], out_dir: Path, workers: int = 1, progress: bool = True,
                         executor=None) -> list[dict]:
    """Run the jobs not yet in ``out_dir/episodes.jsonl`` and rewrite the study's summary."""
    out_dir = Path(out_dir)
    with RunLock(out_dir, "letsdrive evaluate"):
        store = EpisodeStore(out_dir / "episodes.jsonl", key=study_key)
        rows = run_jobs(jobs, run_study_drive, store, workers, executor, progress)
        write_summary(list(store.load().values()), out_dir, STUDY_COLUMNS, STUDY_HEADERS)
    return rows
