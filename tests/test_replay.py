"""Committed results rows replay bit for bit with today's code (the results tables stay valid)."""
import json
from pathlib import Path

import pytest

from letsdrive_plugin.planners import make_planner
from letsdrive_plugin.sim.drive import DriveConfig, run_drive

RESULTS = Path(__file__).parent.parent / "results"
TABLE = RESULTS / "train-table" / "episodes.jsonl"
# The joint planner's lazy search under a trial budget.
JOINT = RESULTS / "joint-lazy-trials10" / "episodes.jsonl"
SAME = ("outcome", "time", "decelerations", "decisions", "path_length", "ped_collisions", "building_collisions",
        "mean_peds_near", "start_arm", "goal_arm")


def _row(rows: Path, planner: str, map_name: str, seed: int) -> dict:
    for line in rows.read_text().splitlines():
        row = json.loads(line)
        if (row["planner"], row["map"], row["seed"]) == (planner, map_name, seed):
            return row
    raise LookupError((planner, map_name, seed))


@pytest.mark.parametrize("rows, planner, map_name, seed", [
    (TABLE, "nh-porca", "cross-08", 0),  # a collision, then a timeout
    (TABLE, "nh-porca", "cross-12", 14),  # a collision, then the goal
    (TABLE, "decoupled-pomdp", "cross-16", 52),
    (JOINT, "joint-pomdp", "cross-16", 4),
])
def test_committed_row_replays(rows, planner, map_name, seed):
    row = _row(rows, planner, map_name, seed)
    assert row["settings"].startswith("peds=30,max_time=120")
    result = run_drive(DriveConfig(map=map_name, planner=planner, seed=seed, mirror="none"),
                       make_planner(planner, **row["planner_config"]))
    assert {k: result.row()[k] for k in SAME} == {k: row[k] for k in SAME}
