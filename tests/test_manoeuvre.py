"""Backing out of a dead end: the reverse gear, Hybrid A* with reverse arcs, the manoeuvre and
the planners' ``reverse`` option."""
import math

import numpy as np
import pytest

from letsdrive_plugin.driving.hybrid_astar import NoPathError, plan_manoeuvre, plan_path
from letsdrive_plugin.physics.collision import hits_building
from letsdrive_plugin.physics.porca import PorcaParams
from letsdrive_plugin.physics.vehicle import CarState, VehicleParams
from letsdrive_plugin.planners import Observation, Task, make_planner
from letsdrive_plugin.planners.manoeuvre import Manoeuvre
from sumo_scenarios import load_scenario

SC = load_scenario("test-five-arm")
VEH = VehicleParams()
PED_RADIUS = PorcaParams().radius
# A car that ran past its turn into the west-north-west arm, heading out of the map, 7.5 m
# beyond where its path to the north arm's goal turned (test-five-arm seed 70, Table II).
DEAD_END = np.array([-14.96, 4.33, math.radians(160.2), 0.0])
GOAL = SC.ego_goals[0]
START = np.array([*SC.ego_starts[4], 0.0])  # the east arm, whence a forward path exists


def test_reverse_gear_backs_up_and_brakes_to_a_stop_never_forward():
    car = CarState(0.0, 0.0, 0.0, 0.0)
    for _ in range(10):
        car.step(0.0, -VEH.max_accel, 0.1, VEH, gear=-1)
    assert car.v == pytest.approx(-VEH.max_speed) and car.x < -0.5 and abs(car.y) < 1e-9
    for _ in range(20):
        car.step(0.0, VEH.max_accel, 0.1, VEH, gear=-1)
    assert car.v == 0.0
    x = car.x
    car.step(0.0, VEH.max_accel, 0.1, VEH, gear=-1)
    assert car.x == x and car.v == 0.0


def test_backing_up_with_the_wheel_left_turns_the_nose_right():
    car = CarState(0.0, 0.0, 0.0, -1.0)
    car.step(VEH.max_steer, 0.0, 0.5, VEH, gear=-1)
    assert car.yaw < 0 and car.x < 0


def test_a_dead_end_has_no_forward_path_but_a_manoeuvre_that_backs_out_of_it():
    with pytest.raises(NoPathError):
        plan_path(SC, tuple(DEAD_END[:3]), tuple(GOAL))
    path, gear = plan_manoeuvre(SC, tuple(DEAD_END[:3]), tuple(GOAL))
    assert gear[0] == -1.0 and (gear > 0).any()
    assert math.hypot(*(path[-1, :2] - GOAL)) <= 1.0
    assert not any(hits_building(x, y, yaw, VEH.front, VEH.rear, VEH.half_width, SC.grid) for x, y, yaw in path)
    assert plan_path(SC, tuple(START[:3]), tuple(GOAL)).shape[1] == 3  # forward-only search as before


def drive(manoeuvre, car, peds=np.zeros((0, 2)), seconds=40.0):
    """Run the manoeuvre's commands at 3 Hz, the car stepped at 10 Hz; returns the car, how
    far it backed up (m) and whether the manoeuvre ended."""
    state, backed = CarState(*car), 0.0
    for _ in range(int(seconds * 3)):
        command = manoeuvre.command(state.as_array(), peds, 1 / 3)
        if command is None:
            return state, backed, True
        for _ in range(3):
            x, y = state.x, state.y
            state.step(command.steer, command.accel, 0.1, VEH, command.gear)
            backed += math.hypot(state.x - x, state.y - y) if state.v < 0 else 0.0
            assert not hits_building(state.x, state.y, state.yaw, VEH.front, VEH.rear, VEH.half_width, SC.grid)
    return state, backed, False


def test_the_manoeuvre_backs_out_and_stops_where_a_forward_path_begins():
    manoeuvre = Manoeuvre.plan(SC, VEH, DEAD_END, GOAL, PED_RADIUS)
    car, backed, ended = drive(manoeuvre, DEAD_END)
    assert ended and backed > 2.0 and car.v == 0.0
    plan_path(SC, (car.x, car.y, car.yaw), tuple(GOAL))  # no NoPathError: the way on is forward


def test_the_manoeuvre_waits_for_a_pedestrian_behind_but_not_for_one_it_moves_away_from():
    c, s = math.cos(DEAD_END[2]), math.sin(DEAD_END[2])
    behind = DEAD_END[:2] - (VEH.rear + 0.6) * np.array([c, s])
    car, backed, ended = drive(Manoeuvre.plan(SC, VEH, DEAD_END, GOAL, PED_RADIUS), DEAD_END, behind[None], seconds=5.0)
    assert not ended and backed == 0.0
    ahead = DEAD_END[:2] + (VEH.front + 0.4) * np.array([c, s])
    car, backed, ended = drive(Manoeuvre.plan(SC, VEH, DEAD_END, GOAL, PED_RADIUS), DEAD_END, ahead[None])
    assert ended and backed > 2.0


def test_planners_back_out_of_a_dead_end_only_with_reverse():
    task = Task(SC, VEH, GOAL, SC.ego_goal_node(0), seed=0)
    none = np.zeros((0, 2))
    for reverse in (False, True):
        planner = make_planner("joint-pomdp", trials=3, reverse=reverse)
        planner.reset(task)
        planner.act(Observation(0.0, START, none, none, GOAL))  # a path from the east arm
        command = planner.act(Observation(0.3, DEAD_END, none, none, GOAL))
        assert (command.gear == -1) == reverse
        assert ("manoeuvre" in planner.stats()) == reverse


def test_reverse_must_be_a_boolean():
    with pytest.raises(ValueError, match="reverse must be true or false"):
        make_planner("joint-pomdp", reverse="yes")
