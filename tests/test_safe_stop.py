"""The check that the car can still stop before it touches a pedestrian (``safe_stop``)."""
import json

import numpy as np
import pytest

from letsdrive_plugin.driving.safe_stop import safe_acceleration, stops_clear, yielding
from letsdrive_plugin.physics.vehicle import VehicleParams
from letsdrive_plugin.planners import Observation, Task, make_planner
from sumo_scenarios import load_scenario

VEH = VehicleParams()
R = 0.25  # m, a pedestrian's radius


def ahead(gap, vx=0.0, vy=0.0):
    """One agent row: standing (or walking at vx, vy) ``gap`` m beyond the bumper of a car at
    the origin heading +x."""
    return np.array([[VEH.front + gap, 0.0, vx, vy]])


@pytest.mark.parametrize("accel, gap, clear", [
    # At 1.5 m/s: 0.3 s held (0.45 m) and 0.75-0.9 m of braking, plus radius and margin.
    (0.0, 5.0, True), (0.0, 1.5, False), (-VEH.max_accel, 1.5, True), (VEH.max_accel, 1.5, False),
    (-VEH.max_accel, 0.5, False),
])
def test_a_car_stops_clear_only_where_holding_the_command_then_braking_leaves_room(accel, gap, clear):
    car = np.array([0.0, 0.0, 0.0, 1.5])
    assert stops_clear(car, 0.0, accel, 0.3, ahead(gap), R, VEH) == clear


def test_walkers_are_met_where_they_will_be_and_a_standing_car_touches_nobody():
    car = np.array([0.0, 0.0, 0.0, 1.5])
    assert not stops_clear(car, 0.0, 0.0, 0.3, ahead(3.0, vx=-1.5), R, VEH)  # walking towards the car
    assert stops_clear(car, 0.0, 0.0, 0.3, ahead(1.5, vx=1.5), R, VEH)  # walking on ahead of it
    crossing = np.array([[VEH.front + 1.0, -4.5, 0.0, 1.5]])  # from the right, at the car's side + margin in 2.1 s
    assert stops_clear(car, 0.0, 0.0, 0.3, crossing, R, VEH)
    assert not stops_clear(car, 0.0, 0.0, 0.3, crossing + [0, 1.7, 0, 0], R, VEH)  # there in 1 s
    standing = np.array([0.0, 0.0, 0.0, 0.0])
    assert stops_clear(standing, 0.0, 0.0, 0.3, ahead(0.0, vx=-1.0), R, VEH)
    assert not stops_clear(standing, 0.0, VEH.max_accel, 0.3, ahead(0.3), R, VEH)  # setting off into her


def test_the_side_of_a_turning_car_sweeps_into_a_walker_beside_it():
    car = np.array([0.0, 0.0, 0.0, 1.5])
    beside = np.array([[2.0, -(VEH.half_width + 0.45), 0.0, 0.0]])  # 0.2 m clear of the margin, on the right
    assert stops_clear(car, 0.0, 0.0, 0.3, beside, R, VEH)
    assert stops_clear(car, VEH.max_steer, 0.0, 0.3, beside, R, VEH)  # turning away from her
    assert not stops_clear(car, -VEH.max_steer, 0.0, 0.3, beside, R, VEH)  # turning into her


@pytest.mark.parametrize("gap, accel", [(2.0, VEH.max_accel), (1.2, 0.0), (0.9, -VEH.max_accel), (0.2, -VEH.max_accel)])
def test_the_safe_acceleration_brakes_the_least_that_still_stops_clear(gap, accel):
    # At 1 m/s a standing walker needs 1.46 m beyond the bumper to Accelerate, 1.03 m to
    # Maintain, 0.73 m to Decelerate; nearer, braking is all that is left.
    car = np.array([0.0, 0.0, 0.0, 1.0])
    assert safe_acceleration(car, 0.0, VEH.max_accel, 0.3, ahead(gap), R, VEH) == accel
    assert safe_acceleration(car, 0.0, 0.0, 0.3, ahead(2.0), R, VEH) == 0.0  # never stronger than asked


@pytest.mark.parametrize("name", ["decoupled-pomdp", "lets-drive"])
def test_the_planner_brakes_for_a_walker_it_could_not_stop_for_and_is_unchanged_otherwise(name):
    sc = load_scenario("cross-10")
    x, y, yaw = sc.ego_starts[0]
    task = Task(sc, VEH, sc.ego_goals[2].copy(), sc.ego_goal_node(2), seed=3)  # straight across
    heading = np.array([np.cos(yaw), np.sin(yaw)])
    car = np.array([x, y, yaw, 1.5])

    def command(safe_stop, gap, speed, closing=1.0):
        planner = make_planner(name, trials=5, safe_stop=safe_stop, safe_stop_closing=closing)
        planner.reset(task)
        at = np.array([x, y]) + heading * (VEH.front + gap)
        c = planner.act(Observation(0.0, car, at[None], -speed * heading[None], task.goal))
        return c, planner.stats().get("safe_stop", False)

    # Walking at the car from 3 m ahead: the search, whose walkers walk to their goals and
    # yield, does not brake; walking straight on, she meets the car before it could stop ...
    plain, _ = command(False, 3.0, 1.5)
    near, braked = command(True, 3.0, 1.5)
    assert plain.accel > near.accel == -VEH.max_accel and near.steer == plain.steer and braked
    # ... and so she does where the check's walkers yield half of their approach to the car's
    # sides (the default): ahead of the car, the car is what closes on her.
    assert command(True, 3.0, 1.5, closing=0.5) == (near, True)
    far, braked = command(True, 8.0, 0.0)
    assert not braked and far == command(False, 8.0, 0.0)[0]
    with pytest.raises(ValueError, match="safe_stop must be true or false"):
        make_planner(name, safe_stop="yes")
    with pytest.raises(ValueError, match=r"safe_stop_closing must be a share in \[0, 1\]"):
        make_planner(name, safe_stop_closing=1.5)
    with pytest.raises(ValueError, match="safe_stop_margin must be a distance"):
        make_planner(name, safe_stop_margin=-0.1)


def test_the_checks_walkers_beside_the_car_keep_a_share_of_their_approach_to_its_side():
    car = np.array([0.0, 0.0, 0.0, 1.5])
    peds = np.array([[VEH.front + 2.0, 0.0, -1.2, 0.4],  # ahead, walking at the car and to its left
                     [1.0, -VEH.half_width - 1.0, 0.3, 1.0],  # at its right side, walking into it
                     [1.0, VEH.half_width + 1.0, 1.2, 0.5],  # at its left side, walking along and away
                     [-VEH.rear - 1.0, 0.5, 1.0, -0.5]])  # behind it
    np.testing.assert_allclose(yielding(car, peds, VEH, 0.5)[:, 2:], [[-1.2, 0.4], [0.3, 0.5], [1.2, 0.5], [1, -0.5]])
    np.testing.assert_array_equal(yielding(car, peds, VEH, 1.0), peds)
    turned = np.array([3.0, -2.0, 0.7, 1.5])  # the same, in a car turned and moved
    rot = np.array([[np.cos(0.7), -np.sin(0.7)], [np.sin(0.7), np.cos(0.7)]])
    moved = np.hstack([peds[:, :2] @ rot.T + turned[:2], peds[:, 2:] @ rot.T])
    np.testing.assert_allclose(yielding(turned, moved, VEH, 0.5)[:, 2:], yielding(car, peds, VEH, 0.5)[:, 2:] @ rot.T)
    drifting = np.array([[1.0, -VEH.half_width - 0.6, 0.0, 0.3]])  # 0.6 m off the right side, 0.3 m/s towards it
    assert not stops_clear(car, 0.0, 0.0, 0.3, drifting, R, VEH)
    assert stops_clear(car, 0.0, 0.0, 0.3, yielding(car, drifting, VEH, 0.5), R, VEH)


def test_lets_drive_checks_its_commands_by_default_and_the_papers_planners_do_not():
    assert make_planner("lets-drive").config.safe_stop and make_planner("lets-drive-prior").config.safe_stop
    assert not make_planner("lets-drive", safe_stop=False).config.safe_stop
    assert not (make_planner("joint-pomdp").config.safe_stop or make_planner("decoupled-pomdp").config.safe_stop)


def test_the_world_rolled_on_is_a_copy_and_a_car_at_a_walkers_toes_touches_her():
    from evaluation.stop_check import world_stops_clear
    from letsdrive_plugin.sim.crowd import CrowdConfig
    from letsdrive_plugin.sim.world import World

    world = World(load_scenario("cross-10"), seed=0, crowd=CrowdConfig(n_peds=1), mirror="none")
    car = world.car
    car.v = 1.5
    heading = np.array([np.cos(car.yaw), np.sin(car.yaw)])
    world.crowd.pos[0] = np.array([car.x, car.y]) + heading * (VEH.front + 0.3)
    world.crowd.vel[0] = world.crowd.pref[0] = 0.0
    world.crowd.intention[0] = world.crowd.stop  # she stands
    before = (world.steps, car.x, car.v, world.crowd.pos.copy())
    assert not world_stops_clear(world, 0.0, 0.0, 3)  # 5 cm clear of her: met before she steps aside
    assert (world.steps, car.x, car.v) == before[:3] and np.array_equal(world.crowd.pos, before[3])
    world.crowd.pos[0] += heading * 4.0
    assert world_stops_clear(world, 0.0, -VEH.max_accel, 3)


def test_stop_check_scores_each_variant_on_the_same_decisions_and_resumes(tmp_path):
    from evaluation.stop_check import main, parse_variants
    from sumo_scenarios import UserError

    argv = ["--maps", "cross-10", "--episodes", "1", "--trials", "5", "--max-time", "6", "--variants", "1:0.1,0:0",
            "--no-progress", "--out", str(tmp_path)]
    assert main(argv) == 0
    rows = [json.loads(line) for line in (tmp_path / "episodes.jsonl").read_text().splitlines()]
    (row,) = rows
    straight, stepping_aside = row["variants"]["closing=1,margin=0.1"], row["variants"]["closing=0,margin=0"]
    assert straight["decisions"] == stepping_aside["decisions"] > 10  # 6 s at 3 Hz, but the first
    assert straight["unsafe"] + straight["safe"] == stepping_aside["unsafe"] + stepping_aside["safe"]
    assert stepping_aside["false_alarms"] <= straight["false_alarms"]
    assert main(argv) == 0 and len((tmp_path / "episodes.jsonl").read_text().splitlines()) == 1  # nothing redriven
    assert "closing=1,margin=0.1" in (tmp_path / "summary.md").read_text()
    for bad in ("1:0.1:3", "2:0", "x", ""):
        with pytest.raises(UserError, match="--variants takes CLOSING:MARGIN"):
            parse_variants(bad)
