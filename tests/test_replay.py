"""Committed results rows replay bit for bit with today's code (the results tables stay valid)."""
import json
from pathlib import Path

import pytest

from letsdrive_plugin.planners import make_planner
from letsdrive_plugin.sim.drive import DriveConfig, run_drive

ROWS = Path(__file__).parent.parent / "results" / "train-table" / "episodes.jsonl"
SAME = ("outcome", "time", "decelerations", "decisions", "path_length", "ped_collisions", "building_collisions",
        "mean_peds_near", "start_arm", "goal_arm")


def _row(planner: str, map_name: str, seed: int) -> dict:
    for line in ROWS.read_text().splitlines():
        row = json.loads(line)
        if (row["planner"], row["map"], row["seed"]) == (planner, map_name, seed):
            return row
    raise LookupError((planner, map_name, seed))


@pytest.mark.parametrize("planner, map_name, seed", [
    ("nh-porca", "cross-08", 0),  # a collision, then a timeout
    ("nh-porca", "cross-12", 14),  # a collision, then the goal
    ("decoupled-pomdp", "cross-16", 52),
    ("joint-pomdp", "cross-16", 4),
])
def test_committed_row_replays(planner, map_name, seed):
    row = _row(planner, map_name, seed)
    assert row["settings"].startswith("peds=30,max_time=120")
    result = run_drive(DriveConfig(map=map_name, planner=planner, seed=seed, mirror="none"),
                       make_planner(planner, **row["planner_config"]))
    assert {k: result.row()[k] for k in SAME} == {k: row[k] for k in SAME}
