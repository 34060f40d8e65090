"""The crowd-driving POMDP, its belief, Hybrid A* and the two POMDP planners."""
import math

import numpy as np
import pytest

from letsdrive_plugin.driving.actions import ACC, CUR, DEC
from letsdrive_plugin.driving.belief import CrowdBelief
from letsdrive_plugin.driving.goal import goal_reached
from letsdrive_plugin.driving.hybrid_astar import NoPathError, plan_path
from letsdrive_plugin.driving.intended_path import IntendedPath
from letsdrive_plugin.driving.layout import (
    ATTENTIVE,
    CAR_COLS,
    DISTRACTED,
    PED_COLS,
    PED_X,
    PED_Y,
    ped_base,
)
from letsdrive_plugin.driving.model import CrowdDrivingPOMDP
from letsdrive_plugin.driving.params import ModelParams
from letsdrive_plugin.driving.rewards import Rewards
from letsdrive_plugin.physics.vehicle import VehicleParams
from letsdrive_plugin.planners import Observation, Task, make_planner
from sumo_scenarios import LetsDriveError, UserError, load_scenario

SC = load_scenario("cross-10")
VEH = VehicleParams()


def particle(car, peds=(), n=20):
    """One state row: car (x, y, yaw, v), path index 0; peds (x, y, speed, intention, mode)."""
    row = np.zeros(CAR_COLS + PED_COLS * n)
    row[:4] = car
    row[CAR_COLS + 3::PED_COLS] = -1
    for j, p in enumerate(peds):
        row[CAR_COLS + PED_COLS * j: CAR_COLS + PED_COLS * (j + 1)] = p
    return row[None]


def model(rewards=Rewards(), motion="goal", joint=False, upper="goal", wall_front=ModelParams.wall_front,
          wall_creep=ModelParams.wall_creep, ped_margin="always"):
    m = CrowdDrivingPOMDP(SC, VEH, joint, ModelParams(motion_model=motion, speed_noise=0.0, upper_bound=upper,
                                                      wall_front=wall_front, wall_creep=wall_creep,
                                                      ped_margin=ped_margin), rewards)
    path = np.stack([np.linspace(15, -15, 121), np.full(121, 2.5), np.full(121, math.pi)], 1)
    m.set_context(path, np.array([-15.0, 2.5]), np.zeros((20, len(SC.ped_goals), 2)))
    return m


def test_reward_table():
    m = model()
    free = particle((14.0, 2.5, math.pi, 1.0))
    u = np.array([0.5])
    assert m.step(free, CUR, u)[1][0] == pytest.approx(-0.1)
    assert m.step(free, DEC, u)[1][0] == pytest.approx(-0.2)
    assert m.step(free, ACC, u)[1][0] == pytest.approx(-0.1)  # authors' code: Decelerate only
    assert model(Rewards(charge_accelerate=True)).step(free, ACC, u)[1][0] == pytest.approx(-0.2)  # the paper's text
    # A pedestrian standing right in front of the bumper: collision, terminal, -1000 (v^2 + 0.5).
    hit = particle((14.0, 2.5, math.pi, 1.0), [(14.0 - 3.9, 2.5, 1.0, len(SC.ped_goals), 0)])
    _, r, _, t = m.step(hit, CUR, u)
    v = 1.0
    assert t[0] and r[0] == pytest.approx(-0.1 - 1000 * (v * v + 0.5))
    # Reaching the goal ends the episode with no extra reward.
    near_goal = particle((-13.5, 2.5, math.pi, 1.0))
    _, r, _, t = m.step(near_goal, CUR, u)
    assert t[0] and r[0] == pytest.approx(-0.1)
    # The joint planner pays for leaving the path: steering hard left costs more than straight.
    j = model(joint=True)
    straight, left = 7 * 3 + CUR, 14 * 3 + CUR
    assert j.step(free, left, u)[1][0] < j.step(free, straight, u)[1][0] < -0.1 + 1e-9


def test_a_car_within_the_margin_of_a_wall_may_drive_out_but_not_into_it():
    """cross-10's north-east block reaches y = 5.0 in the clearance grid's 0.1 m cells: a car
    heading west at y = 4.05 has its body just clear of it and its box with the search's margins
    inside it: driving on along the wall is allowed, closing in is a crash (steering away too,
    this close: the rear overhang swings out)."""
    j = model(joint=True)
    u = np.array([0.5])
    straight, toward_wall = 7 * 3 + CUR, 0 * 3 + CUR  # the wall is on the car's right
    inside = particle((12.0, 4.05, math.pi, 1.0))
    assert not j.step(inside, straight, u)[3][0]
    assert j.step(inside, toward_wall, u)[3][0]
    assert not j.step(particle((12.0, 4.05, math.pi, 0.0)), straight, u)[3][0]  # waiting there
    # Coming from outside the margins, the margin box is what counts.
    assert j.step(particle((12.0, 3.7, math.pi, 1.0)), toward_wall, u)[3][0]  # its body would pass


def test_the_margin_ahead_against_walls_is_wall_front():
    """A car standing with its bumper 0.3 m short of cross-10's north-east block (y = 5.0),
    heading into it: within the 0.4 m margin ahead every move forward closes in on the wall, a
    crash; with wall_front 3.7 m (0.1 m ahead) it may creep on, not drive into the wall."""
    u = np.array([0.5])
    creep, straight_on = 7 * 3 + ACC, 7 * 3 + CUR
    standing = particle((12.0, 5.0 - VEH.front - 0.3, math.pi / 2, 0.0))
    moving = particle((12.0, 5.0 - VEH.front - 0.3, math.pi / 2, 1.5))
    assert model(joint=True).step(standing, creep, u)[3][0]
    near = model(joint=True, wall_front=VEH.front + 0.1)
    assert not near.step(standing, creep, u)[3][0]
    assert near.step(moving, straight_on, u)[3][0]
    with pytest.raises(UserError, match="wall_front must be a distance"):
        make_planner("lets-drive", wall_front=0)


def test_wall_creep_lets_a_car_inside_the_margin_close_on_the_wall_down_to_it():
    """The car of the test above, bumper 0.3 m short of the wall inside the 0.4 m margin ahead
    (its body 0.4 m clear by the clearance grid, 0.2 m after 0.15 m on): by default any move
    closer is a crash; with wall_creep it may close on the wall while its body keeps that much
    clearance, and still crashes by closing further or driving into the wall."""
    u = np.array([0.5])
    creep, straight_on = 7 * 3 + ACC, 7 * 3 + CUR
    heading_north = math.pi / 2

    def car(gap, v):
        return particle((12.0, 5.0 - VEH.front - gap, heading_north, v))

    default, creeping = model(joint=True), model(joint=True, wall_creep=0.1)
    assert default.step(car(0.3, 0.0), creep, u)[3][0]
    assert default.step(car(0.3, 0.5), straight_on, u)[3][0]  # 0.15 m on: closer, a crash
    assert not creeping.step(car(0.3, 0.0), creep, u)[3][0]
    assert not creeping.step(car(0.3, 0.5), straight_on, u)[3][0]  # the body keeps 0.2 m
    assert model(joint=True, wall_creep=0.3).step(car(0.3, 0.5), straight_on, u)[3][0]  # 0.2 m left
    assert creeping.step(car(0.3, 1.5), straight_on, u)[3][0]  # 0.45 m on: into the wall
    with pytest.raises(UserError, match="wall_creep must be a distance"):
        make_planner("lets-drive", wall_creep=-1)


def test_ped_margin_closing_charges_only_the_cars_own_approach():
    """A pedestrian standing 1.25 m beside the axis of a car driving west at 0.5 m/s: inside the
    box's margin (1.05 + 0.25 m), clear of its footprint (0.95 + 0.25 m).  Always a crash by
    default; with "closing", driving straight on is not (the box keeps its distance), steering
    toward her is, and so is a pedestrian touching the footprint."""
    u = np.array([0.5])
    stop = len(SC.ped_goals)
    beside = particle((0.0, 2.5, math.pi, 0.5), [(-1.5, 2.5 - 1.25, 0.0, stop, 0)])
    touching = particle((0.0, 2.5, math.pi, 0.5), [(-1.5, 2.5 - 1.1, 0.0, stop, 0)])
    straight, toward = 7 * 3 + CUR, 14 * 3 + CUR
    assert model(joint=True).step(beside, straight, u)[3][0]
    closing = model(joint=True, ped_margin="closing")
    assert not closing.step(beside, straight, u)[3][0]
    assert closing.step(beside, toward, u)[3][0]
    assert closing.step(touching, straight, u)[3][0]
    with pytest.raises(UserError, match="ped_margin must be one of"):
        make_planner("joint-pomdp", ped_margin="never")


def test_leaving_the_map_is_a_crash():
    """cross-10 is 40 m square: a car heading out of it at x = 19.9 crosses its edge this step."""
    m = model()
    u = np.array([0.5])
    _, r, _, t = m.step(particle((19.9, -2.5, 0.0, 1.0)), CUR, u)
    assert t[0] and r[0] < -1000
    assert not m.step(particle((19.0, -2.5, 0.0, 1.0)), CUR, u)[3][0]


def test_the_goal_is_its_disc_or_its_line_on_the_arm():
    """The test path runs west along y = 2.5 to its goal at x = -15: crossing x = -15 within
    8 m of the goal reaches it (2.7 m aside on the road, or through the disc), the upper bound
    counts the steps to that region, and a car still east of the line has not arrived."""
    m = model(joint=True)
    u = np.array([0.5])
    straight = 7 * 3 + CUR
    for y in (-0.2, 1.5):
        _, r, _, t = m.step(particle((-14.9, y, math.pi, 1.0)), straight, u)
        assert t[0] and r[0] > -100  # the goal: time and path penalties only
    assert not m.step(particle((-12.0, -0.2, math.pi, 1.0)), straight, u)[3][0]
    # 3 m short of the line and 7 m aside: the line is 3 m away, the disc 5.6 m; 0.45 m a step.
    assert m.upper_bound(particle((-12.0, -4.5, math.pi, 1.0)))[0] == pytest.approx(-0.1 * math.ceil(3.0 / 0.45))
    assert goal_reached(-15.5, -5.0, -15.0, 2.5, math.pi, 2.0) and not goal_reached(-15.5, -6.0, -15.0, 2.5, math.pi, 2.0)


def test_bounds_are_ordered():
    m = model()
    rng = np.random.default_rng(0)
    rows = np.concatenate([particle((rng.uniform(-10, 14), 2.5, math.pi, rng.uniform(0, 1.5)),
                                    [(rng.uniform(-15, 15), rng.uniform(-4, 4), 1.0, 2, 0)]) for _ in range(50)])
    lower, _ = m.lower_bound(rows)
    assert np.all(m.upper_bound(rows) >= lower - 1e-9)
    trivial = model(upper="zero").upper_bound(rows)
    assert np.all(trivial == 0.0) and np.all(m.upper_bound(rows) < 0)
    with pytest.raises(ValueError, match="upper_bound must be one of"):
        ModelParams(upper_bound="tight")


def test_belief_concentrates_on_the_goal_a_pedestrian_walks_to():
    belief = CrowdBelief(SC)
    goal = 2
    start = np.array([2.0, 10.0])
    target = SC.ped_goals[goal]
    step = (target - start) / np.linalg.norm(target - start) * 1.2 * 0.3
    car = np.array([15.0, -2.5, math.pi, 0.0])
    pos = start.copy()
    for k in range(12):
        belief.update(0.3 * k, car, pos[None], (step / 0.3)[None])
        pos = pos + step
    marginal = belief.probs[0].sum(axis=1)
    assert marginal.argmax() == goal and marginal[goal] > 0.5


def test_standing_pedestrians_are_believed_to_stop():
    belief = CrowdBelief(SC)
    car = np.array([15.0, -2.5, math.pi, 0.0])
    for k in range(8):
        belief.update(0.3 * k, car, np.array([[0.0, 0.0]]), np.zeros((1, 2)))
    assert belief.probs[0].sum(axis=1).argmax() == SC.n_intentions - 1


@pytest.mark.parametrize("name", ["cross-08", "t-08", "y-12", "test-curved-skew"])
def test_hybrid_astar_paths_are_collision_free_and_feasible(name):
    from letsdrive_plugin.physics.collision import hits_building

    sc = load_scenario(name)
    for a in range(len(sc.ego_starts)):
        b = (a + 1) % len(sc.ego_goals)
        path = plan_path(sc, sc.ego_starts[a], sc.ego_goals[b])
        assert np.hypot(*(path[-1, :2] - sc.ego_goals[b])) <= 1.0
        assert np.allclose(path[0], sc.ego_starts[a])
        for x, y, yaw in path:
            assert not hits_building(x, y, yaw, VEH.front, VEH.rear, VEH.half_width, sc.grid)
        seg = np.hypot(*np.diff(path[:, :2], axis=0).T)
        dyaw = np.abs((np.diff(path[:, 2]) + np.pi) % (2 * np.pi) - np.pi)
        # Curvature never beyond the steering limit: |dyaw| <= ds tan(35 deg) / L.
        assert np.all(dyaw <= 1.001 * seg * math.tan(VEH.max_steer) / VEH.wheelbase)  # chord vs arc
        # And the heading follows the direction of travel (no sideways jumps).
        travel = np.arctan2(*np.diff(path[:, :2], axis=0).T[::-1])
        assert np.all(np.abs((travel - path[1:, 2] + np.pi) % (2 * np.pi) - np.pi) < math.radians(10))


def observation(car, peds, goal):
    peds = np.asarray(peds, float).reshape(-1, 2)
    return Observation(0.0, np.asarray(car, float), peds, np.zeros_like(peds), goal)


def task(planner_seed=7, arm_from=0, arm_to=2):
    return Task(SC, VEH, SC.ego_goals[arm_to].copy(), SC.ego_goal_node(arm_to), planner_seed)


def test_a_decision_with_a_trial_budget_is_repeatable():
    t = task()
    x, y, yaw = SC.ego_starts[0]
    rng = np.random.default_rng(3)
    peds = rng.uniform(-15, 15, (30, 2))
    out = []
    for _ in range(2):
        p = make_planner("decoupled-pomdp", trials=40)
        p.reset(t)
        c = p.act(observation((x, y, yaw, 1.0), peds, t.goal))
        out.append((c, p.stats()["nodes"], p.stats()["root_lower"]))
    assert out[0] == out[1]


@pytest.mark.parametrize("smoothing", [0.05, 0.005])
def test_the_planners_belief_smoothing_is_a_yielding_walkers_chance_of_walking_on_distracted(smoothing):
    """A walker standing beside a standing car: had she been distracted she would have walked
    on, so the belief's mass on her walking distracted is what ``belief_smoothing`` puts back
    at each update, and nothing else."""
    t = task(arm_to=2)
    x, y, yaw = SC.ego_starts[0]
    p = make_planner("decoupled-pomdp", trials=1, belief_smoothing=smoothing)
    p.reset(t)
    for k in range(8):
        p.act(Observation(0.3 * k, np.array([x, y, yaw, 0.0]), np.array([[x - 1.0, y + 1.6]]), np.zeros((1, 2)),
                          t.goal))
    walking_distracted = p.belief.probs[0][:-1, DISTRACTED].sum()
    assert smoothing / 2 < walking_distracted < 2 * smoothing


def test_decoupled_planner_stops_for_a_pedestrian_standing_on_its_path():
    # (The joint planner, at the trial budgets affordable here, does not always: BENCHMARKS.md.)
    name = "decoupled-pomdp"
    from letsdrive_plugin.physics.collision import pedestrians_hit
    from letsdrive_plugin.physics.vehicle import CarState

    t = task(arm_to=2)  # east start, west goal: straight through the junction
    x, y, yaw = SC.ego_starts[0]
    ped = np.array([[x - 3.6 - 5.0, y]])  # standing 5 m in front of the bumper
    p = make_planner(name, trials=100)
    p.reset(t)
    car = CarState(x, y, yaw, v=1.5)
    braked = False
    for k in range(20):
        c = p.act(Observation(0.3 * k, car.as_array(), ped, np.zeros((1, 2)), t.goal))
        braked |= c.accel < 0
        for _ in range(3):
            car.step(c.steer, c.accel, 0.1, VEH)
            assert car.v < 1e-3 or not len(pedestrians_hit(car.x, car.y, car.yaw, VEH.front, VEH.rear,
                                                           VEH.half_width, ped, 0.25))
    assert braked and car.v < 0.2  # waiting in front of her


def _walker(x, y, mode, speed=1.2, goal=0):
    return (x, y, speed, goal, mode)


def test_in_tree_porca_moves_attentive_pedestrians_around_the_car():
    m = model(motion="porca")
    heading = np.zeros((20, len(SC.ped_goals), 2))
    heading[:, 0] = (1.0, 0.0)  # every slot's goal 0 lies due east
    m.set_context(m.path, m.goal, heading)
    car = (14.0, 2.5, math.pi, 1.0)  # heading west at 1 m/s
    far = particle(car, [_walker(-12.0, 0.0, ATTENTIVE)])  # mid-road in the west arm
    nxt, *_ = m.step(far, CUR, np.array([0.5]))
    b = ped_base(0)
    # Nobody near: PORCA keeps the preferred velocity, 1.2 m/s due east for 0.3 s.
    assert nxt[0, b + PED_X: b + PED_Y + 1] == pytest.approx([-12.0 + 1.2 * 0.3, 0.0], abs=1e-9)
    # Walking head-on at the car 2 m ahead of its bumper: the attentive pedestrian gives way,
    # while in the goal-directed model she walks on into it.
    ahead = particle(car, [_walker(14.0 - 3.6 - 2.0, 2.5, ATTENTIVE)])
    porca_next, *_ = m.step(ahead, CUR, np.array([0.5]))
    straight = 14.0 - 3.6 - 2.0 + 1.2 * 0.3
    # (The goal-directed model's heading noise alone moves her about 0.06 m off that line.)
    assert math.hypot(porca_next[0, b + PED_X] - straight, porca_next[0, b + PED_Y] - 2.5) > 0.2
    distracted = particle(car, [_walker(14.0 - 3.6 - 2.0, 2.5, DISTRACTED)])
    moved, *_ = m.step(distracted, CUR, np.array([0.5]))  # ignores the car: walks east (heading noise only)
    assert moved[0, b + PED_X] - (14.0 - 3.6 - 2.0) > 0.3


def test_no_path_is_a_planning_failure_and_the_intended_path_falls_back_to_a_line():
    block = (-12.0, -12.0)  # inside a building of cross-10
    with pytest.raises(NoPathError) as err:
        plan_path(SC, SC.ego_starts[0], block)
    assert isinstance(err.value, LetsDriveError) and not isinstance(err.value, UserError)
    intended = IntendedPath(SC, VEH, np.array(block))
    car = np.array([*SC.ego_starts[0], 0.0])
    assert intended.update(car) == 0
    assert np.allclose(intended.path[0, :2], car[:2]) and np.allclose(intended.path[-1, :2], block)
    assert len(intended.remaining()) == 40


@pytest.mark.parametrize("joint", [False, True])
@pytest.mark.parametrize("motion", ["porca", "goal"])
def test_one_call_steps_every_action_exactly_as_stepping_each(joint, motion):
    m = model(motion=motion, joint=joint)
    rng = np.random.default_rng(11)
    heading = rng.normal(size=(20, len(SC.ped_goals), 2))
    m.set_context(m.path, m.goal, heading / np.linalg.norm(heading, axis=2, keepdims=True))
    rows = []
    for _ in range(12):  # pedestrians around the car (within reach of its discs) and far from it
        car = (rng.uniform(6, 14), rng.uniform(1.5, 3.5), math.pi + rng.uniform(-0.3, 0.3), rng.uniform(0, 1.5))
        near = [(car[0] - rng.uniform(-2, 7), car[1] + rng.uniform(-3, 3), rng.uniform(0.5, 1.5),
                 rng.integers(len(SC.ped_goals) + 1), rng.integers(2)) for _ in range(8)]
        far = [(rng.uniform(-15, 0), rng.uniform(-4, 4), 1.2, rng.integers(len(SC.ped_goals)), rng.integers(2))
               for _ in range(6)]
        rows.append(particle(car, near + far))
    states, randoms = np.concatenate(rows), rng.random(12)
    together = m.step_all(states, randoms)
    each = [m.step(states, a, randoms) for a in range(m.n_actions)]
    for part, separately in zip(together, zip(*each)):
        assert np.array_equal(part, np.stack(separately))


def right_turn() -> tuple[IntendedPath, np.ndarray]:
    """A fresh intended path from the east arm to the north arm (a right turn), and its path."""
    intended = IntendedPath(SC, VEH, np.array(SC.ego_goals[1]))
    intended.update(np.array([*SC.ego_starts[0], 0.0]))
    return intended, intended.path


def test_the_intended_path_is_replanned_once_the_car_cannot_reach_it_driving_forward():
    intended, path = right_turn()
    for pose in path[:-1]:  # on the path, even through its tightest bend: kept
        intended.update(np.array([*pose, 0.5]))
        assert intended.path is path
    # Past the turn, heading on west within the old replanning offset: the bend is behind the car.
    intended, path = right_turn()
    before_turn = int(np.argmin(np.hypot(*(path[:, :2] - [4.8, 2.3]).T)))
    intended.update(np.array([*path[before_turn], 1.0]))
    car = np.array([1.5, 2.0, math.pi, 0.0])
    assert intended.drift < np.min(np.hypot(*(path[before_turn:, :2] - car[:2]).T)) < intended.replan_offset
    assert intended.update(car) == 0 and intended.path is not path
    assert np.allclose(intended.path[0], car[:3])


def test_a_pose_with_no_path_is_not_searched_again_until_the_car_moves(monkeypatch):
    import letsdrive_plugin.driving.intended_path as ip

    (intended, path), calls = right_turn(), []

    def no_path(*args):
        calls.append(args[1])
        raise NoPathError("boxed in")

    monkeypatch.setattr(ip, "plan_path", no_path)
    car = np.array([1.5, 2.0, math.pi, 0.0])
    for _ in range(3):
        intended.update(car)
    assert len(calls) == 1 and intended.path is path  # the old path kept, searched once
    intended.update(car + [0.0, 0.5, 0.0, 0.0])
    assert len(calls) == 2


def _right_turn_path():
    """(P, 3) 20 m east along y = -2.5, a quarter circle of 5 m radius to the right, 20 m south."""
    east = np.linspace(-30.0, -10.0, 81)
    arc = np.linspace(0.0, -math.pi / 2, 33)[1:]
    cx, cy = -10.0, -7.5
    south = np.linspace(cy - 0.25, cy - 20.0, 80)
    return np.concatenate([np.stack([east, np.full(81, -2.5), np.zeros(81)], 1),
                           np.stack([cx + 5 * np.sin(-arc), cy + 5 * np.cos(arc), arc], 1),
                           np.stack([np.full(80, -5.0), south, np.full(80, -math.pi / 2)], 1)])


def test_the_intended_path_measures_its_turn_near_the_car():
    path = IntendedPath(SC, VEH, np.array([-5.0, -27.5]), reference=_right_turn_path())
    turns = {}
    for x in np.arange(-30.0, -10.9, 0.5):  # the car's nearest point follows it a step at a time
        path.update(np.array([x, -2.5, 0.0, 1.0]))
        turns[x] = math.degrees(path.turn_near(5.0, 10.0))
    # 10 m ahead of x = -15 reaches 5 m into the 7.85 m arc; from x = -11 the whole arc
    assert turns[-30.0] == 0.0 and turns[-15.0] == pytest.approx(57.3, abs=3.0)
    assert turns[-11.0] == pytest.approx(90.0, abs=1.0)


@pytest.mark.parametrize("name, options, expert_from", [
    ("joint-pomdp", {"expert_turn": 80}, -13.0),  # 10 m ahead covers 80 deg of the arc from x = -13
    ("lets-drive", {}, -13.0),  # LeTS-Drive's default
    ("lets-drive", {"expert_turn": math.inf}, math.inf),  # the search alone
])
def test_a_joint_planner_hands_tight_turns_to_the_expert_with_expert_turn(name, options, expert_from):
    reference = _right_turn_path()
    task = Task(SC, VEH, reference[-1, :2], SC.ego_goal_node(0), seed=0, path=reference)
    none = np.zeros((0, 2))
    planner = make_planner(name, trials=3, **options)
    planner.reset(task)
    for t, x in enumerate(np.arange(-30.0, -10.9, 1.0)):
        planner.act(Observation(0.3 * t, np.array([x, -2.5, 0.0, 1.0]), none, none, task.goal))
        assert planner.stats()["expert"] == (x >= expert_from)
    with pytest.raises(ValueError, match="expert_turn must be an angle >= 0 deg"):
        make_planner("joint-pomdp", expert_turn="sharp")


def test_a_drive_counts_the_experts_decisions_apart_from_the_joint_searches():
    from letsdrive_plugin.sim.drive import DriveConfig, run_drive

    config = DriveConfig(map="test-five-arm", seed=61, mirror="none", max_time=15.0)  # a sharp right turn
    r = run_drive(config, make_planner("joint-pomdp", trials=3, expert_turn=80))
    assert 0 < r.expert_decisions < r.decisions and r.trials_per_decision == 3.0
