"""The paper's metrics over a set of drives (Table I), with standard errors.

- collision rate: fraction of drives with at least one collision (pedestrian or building);
- success rate: fraction of drives that reached the goal within the time limit (120 s);
- time-to-goal: mean over successful drives, s;
- decelerations: braking onsets per drive (see ``letsdrive_plugin.sim.drive``);
- decision time: mean and 95th percentile of the planner's per-decision wall time, ms;
- trials per decision: the search planners' mean DESPOT trials per search (rows since 2026-12-16).

Rates carry the binomial standard error sqrt(p (1 - p) / n); means carry s / sqrt(n).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Stat:
    mean: float
    se: float
    n: int

    def fmt(self, digits: int = 3) -> str:
        if self.n == 0:
            return "-"
        return f"{self.mean:.{digits}f} ± {self.se:.{digits}f}"


def rate(flags) -> Stat:
    a = np.asarray(list(flags), float)
    if not len(a):
        return Stat(math.nan, math.nan, 0)
    p = float(a.mean())
    return Stat(p, math.sqrt(p * (1 - p) / len(a)), len(a))


def mean(values) -> Stat:
    a = np.asarray([v for v in values if v is not None], float)
    if not len(a):
        return Stat(math.nan, math.nan, 0)
    se = float(a.std(ddof=1) / math.sqrt(len(a))) if len(a) > 1 else 0.0
    return Stat(float(a.mean()), se, len(a))


def summarize(rows: list[dict]) -> dict[str, Stat]:
    """The Table-I metrics of ``rows`` (episode rows as stored in episodes.jsonl)."""
    return {
        "episodes": Stat(len(rows), 0.0, len(rows)),
        "collision_rate": rate(r["collision"] for r in rows),
        "success_rate": rate(r["success"] for r in rows),
        "time_to_goal": mean(r["time_to_goal"] for r in rows if r["success"]),
        "decelerations": mean(r["decelerations"] for r in rows),
        "decision_ms": mean(r["decision_ms_mean"] for r in rows),
        "decision_ms_p95": mean(r["decision_ms_p95"] for r in rows),
        "trials_per_decision": mean(r.get("trials_per_decision") for r in rows),
        # SUMO studies (letsdrive evaluate --study) only:
        "vehicle_collision_rate": rate(r.get("vehicle_collisions", 0) > 0 for r in rows),
        "red_light_violations": mean(r.get("red_light_violations") for r in rows),
        "arrived_rate": rate(bool(r.get("arrived")) for r in rows),
    }
