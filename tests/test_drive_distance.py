"""The forward drive distance to the goal that values the joint planners' leaves."""
import math

import numpy as np
import pytest

from letsdrive_plugin.driving.drive_distance import (
    STRANDED,
    drive_distance,
    solved_field,
)
from letsdrive_plugin.driving.goal import goal_gap
from letsdrive_plugin.driving.hybrid_astar import plan_path
from letsdrive_plugin.driving.layout import CAR_COLS, CAR_PATH_INDEX, PED_COLS
from letsdrive_plugin.driving.model import CrowdDrivingPOMDP
from letsdrive_plugin.driving.params import ModelParams
from letsdrive_plugin.physics.vehicle import VehicleParams
from letsdrive_plugin.planners import Observation, Task, make_planner
from sumo_scenarios import UserError, load_scenario

SC = load_scenario("test-five-arm")
VEH = VehicleParams()
P = ModelParams()
# The right turn from the east-north-east arm into the north arm (108°), where LeTS-Drive's
# timeouts were: the car at the turn, the car that drove straight on past it, and the car that
# then faced the western building.
START, GOAL = SC.ego_starts[4], SC.ego_goals[0]
HEADING = math.atan2(GOAL[1], GOAL[0])
AT_TURN, PAST_TURN, FACING_WALL = (3.5, 4.6, 176.0), (0.9, 4.8, 175.0), (-7.3, 1.5, -122.0)


def field():
    return solved_field(SC, GOAL, HEADING, P.goal_tolerance, VEH, (P.front, P.rear, P.half_width))


def dist(pose):
    return drive_distance(field(), pose[0], pose[1], math.radians(pose[2]))


def test_a_turn_driven_past_is_a_loop_and_a_car_facing_a_wall_is_stranded():
    assert dist(AT_TURN) < 14.0
    assert dist(PAST_TURN) > 2 * dist(AT_TURN)  # no reverse gear: round the junction and back
    assert dist(FACING_WALL) == STRANDED
    assert dist((GOAL[0], GOAL[1], 90.0)) == 0.0
    assert dist((30.0, 0.0, 0.0)) == STRANDED  # beyond the map
    rng = np.random.default_rng(0)
    poses = rng.uniform((-20, -20, -180), (20, 20, 180), (400, 3))
    d = np.array([dist(p) for p in poses])
    gap = goal_gap(poses[:, 0], poses[:, 1], GOAL[0], GOAL[1], HEADING, P.goal_tolerance)
    assert np.all(d >= gap - 0.75)  # never shorter than the straight line, but for the cells either end
    assert 0.1 < np.mean(d < STRANDED) < 0.6  # the roads, headed somewhere the car can still turn from
    assert field() is field()  # solved once per map and goal


def rows_at(poses, path):
    rows = np.zeros((len(poses), CAR_COLS + PED_COLS * P.n_peds))
    rows[:, CAR_COLS + 3::PED_COLS] = -1  # no pedestrians
    for row, (x, y, h) in zip(rows, poses):
        row[:4] = x, y, math.radians(h), 1.5
        row[CAR_PATH_INDEX] = np.argmin(np.hypot(path[:, 0] - x, path[:, 1] - y))
    return rows


@pytest.mark.parametrize("leaf", ["path", "drive"])
def test_leaves_pay_for_the_longer_way_round_only_with_the_drive_distance(leaf):
    path = plan_path(SC, tuple(START), tuple(GOAL), VEH)
    m = CrowdDrivingPOMDP(SC, VEH, True, ModelParams(leaf_distance=leaf))
    m.set_context(path, GOAL, np.zeros((P.n_peds, len(SC.ped_goals), 2)), HEADING)
    rows = rows_at([AT_TURN, PAST_TURN, FACING_WALL], path)
    detour = m.detour(rows)
    lower, _ = m.lower_bound(rows)
    assert np.all(detour <= 0.0)
    if leaf == "path":
        assert np.all(detour == 0.0)
        assert lower[1] > lower[0]  # past the turn its nearest path point is nearer the goal
    else:
        assert detour[0] > -1.0 and detour[1] < -2.0 and detour[2] < -30.0
        assert lower[1] < lower[0] - 2.0 and lower[2] < lower[1] - 30.0
        assert np.all(m.upper_bound(rows) >= lower)


def test_the_joint_planners_take_the_leaf_distance_and_check_it():
    assert make_planner("lets-drive").config.leaf_distance == "path"
    assert make_planner("lets-drive", leaf_distance="drive").config.leaf_distance == "drive"
    assert make_planner("joint-pomdp", leaf_distance="drive").config.leaf_distance == "drive"
    with pytest.raises(UserError, match="leaf_distance must be one of"):
        make_planner("lets-drive", leaf_distance="straight")


def test_the_shield_forbids_the_step_past_a_turn_while_the_turn_can_still_be_made():
    from letsdrive_plugin.driving.actions import N_STEER, joint_command
    from letsdrive_plugin.driving.drive_distance import keeps_goal_in_reach

    commands = np.array([joint_command(a, VEH) for a in range(3 * N_STEER)])
    car = np.array([2.4, 4.6, math.radians(176.0), 1.5])  # just before the point of no return
    ok = keeps_goal_in_reach(field(), car, commands, 0.3, VEH, 5.0)
    full_right, straight, full_left = 0, N_STEER // 2, N_STEER - 1
    assert all(ok[3 * full_right + acc] for acc in range(3)) and ok[3 * straight + 2]  # turn, or brake
    assert not any(ok[3 * full_left + acc] for acc in range(3))  # swerving left commits to the loop
    past = np.array([1.2, 4.6, math.radians(176.0), 1.5])  # committed already: nothing left to forbid
    assert keeps_goal_in_reach(field(), past, commands, 0.3, VEH, 5.0).all()
    for name, shield in [("joint-pomdp", 5.0), ("joint-pomdp", 0.0), ("decoupled-pomdp", 5.0)]:
        planner = make_planner(name, shield=shield, trials=2)
        planner.reset(Task(SC, VEH, GOAL, SC.ego_goal_node(0), 0, goal_heading=HEADING))
        planner.act(Observation(0.0, car, np.zeros((0, 2)), np.zeros((0, 2)), GOAL))
        mask = planner._shield(car)  # what the planner hands its search
        assert (mask is not None and np.array_equal(mask, ok)) == (name == "joint-pomdp" and shield > 0)
    with pytest.raises(UserError, match="shield must be a distance"):
        make_planner("lets-drive", shield=-1)
