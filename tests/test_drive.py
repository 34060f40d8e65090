import math
from dataclasses import replace

import numpy as np
import pytest

from letsdrive_plugin.physics.collision import car_discs
from letsdrive_plugin.physics.vehicle import VehicleParams
from letsdrive_plugin.planners import Command, Planner
from letsdrive_plugin.sim.crowd import (
    ROUND_CAR_TURN,
    Crowd,
    CrowdConfig,
    crowd_config,
    preferred_velocities,
    walk_round_car,
)
from letsdrive_plugin.sim.drive import DriveConfig, run_drive
from letsdrive_plugin.sim.world import World
from sumo_scenarios import UserError, load_scenario

SHORT = DriveConfig(map="t-12", seed=3, max_time=25.0, mirror="none")


def test_same_seed_gives_the_same_drive_bit_for_bit():
    a = run_drive(replace(SHORT, record=True))
    b = run_drive(replace(SHORT, record=True))
    assert [f.car.tobytes() for f in a.frames] == [f.car.tobytes() for f in b.frames]
    assert [f.ped_pos.tobytes() for f in a.frames] == [f.ped_pos.tobytes() for f in b.frames]
    other = run_drive(replace(SHORT, seed=4, record=True))
    assert other.frames[-1].ped_pos.tobytes() != a.frames[-1].ped_pos.tobytes()


def test_sumo_mirror_does_not_change_the_drive():
    a = run_drive(SHORT).row()
    b = run_drive(replace(SHORT, mirror="sumo")).row()
    for key in ("decision_ms_mean", "decision_ms_p95"):
        a.pop(key), b.pop(key)
    assert a == b


def test_crowd_stays_on_the_road_and_keeps_its_density():
    r = run_drive(replace(SHORT, max_time=40.0, record=True))
    sc = load_scenario(SHORT.map)
    for f in r.frames[::10]:
        inside = np.all(np.abs(f.ped_pos) < sc.half, axis=1)
        clear = [sc.clearance_at(x, y) for x, y in f.ped_pos[inside]]
        assert min(clear) > 0.0  # nobody inside a building
        assert len(f.ped_pos) == CrowdConfig().n_peds
    assert r.mean_peds_near >= 20  # the POMDP's 20 nearest are close by


def test_drive_ends_at_the_goal_and_records_the_outcome():
    r = run_drive(DriveConfig(map="cross-10", seed=0, mirror="none", crowd=CrowdConfig(n_peds=0)))
    assert r.outcome == "success" and r.success and r.time_to_goal == r.time
    assert not r.collision and r.decisions > 0
    assert 10.0 < r.time < 40.0
    assert r.end_goal_m <= 2.0 and r.end_still_s == 0.0 and r.end_ped_m is None


class Parked(Planner):
    def act(self, obs):
        return Command(0.0, 0.0)


def test_a_timeout_records_where_the_car_stood_and_for_how_long():
    world = World(load_scenario(SHORT.map), SHORT.seed, mirror="none")
    start = world.goal_distance()
    world.close()
    r = run_drive(replace(SHORT, max_time=5.0), Parked())
    assert r.outcome == "timeout" and r.end_still_s == pytest.approx(5.0)
    assert r.end_goal_m == pytest.approx(start, abs=1e-3) and 0.0 < r.end_ped_m < 60.0
    assert r.row()["end_still_s"] == r.end_still_s


def test_stop_on_collision_ends_the_drive():
    # A wall of standing pedestrians right in front of the car's start.
    r = run_drive(DriveConfig(map="cross-10", seed=0, mirror="none", stop_on_collision=True,
                              crowd=CrowdConfig(n_peds=300, spawn_clearance=0.0)))
    assert r.outcome == "collision" and r.collision


def test_a_pedestrian_contact_says_where_and_who_closed_on_whom():
    world = World(load_scenario("cross-10"), 0, CrowdConfig(n_peds=1), mirror="none")
    car = world.car
    car.v = 1.0
    c, s = math.cos(car.yaw), math.sin(car.yaw)
    world.crowd.pos[0] = car.x + 3.4 * c, car.y + 3.4 * s  # just inside the front bumper
    world.crowd.vel[0] = 0.0
    outcome = world.advance(Command(0.0, 0.0))
    world.close()
    assert outcome.new_pedestrian and len(world.ped_contacts) == 1
    contact = world.ped_contacts[0].row()
    assert contact["side"] == "front" and contact["car_speed"] == pytest.approx(1.0)
    assert contact["car_closing"] == pytest.approx(1.0, abs=1e-6)
    assert abs(contact["ped_closing"]) <= contact["ped_speed"] + 1e-3


def test_bad_drive_settings_are_rejected():
    with pytest.raises(UserError, match="mirror"):
        DriveConfig(mirror="traci")
    with pytest.raises(UserError, match="seed"):
        DriveConfig(seed=-1)
    with pytest.raises(UserError, match="unknown planner"):
        run_drive(replace(SHORT, planner="magic"))


@pytest.mark.parametrize("dt", [0.05, 0.2])
def test_every_step_length_comes_from_sim_dt(dt):
    base = run_drive(replace(SHORT, max_time=6.0))
    result = run_drive(replace(SHORT, max_time=6.0, sim_dt=dt, mirror="sumo"))
    assert result.time == pytest.approx(6.0) and result.outcome == "timeout"
    # The same car and crowd at another step length: about the same progress in 6 s.
    assert result.path_length == pytest.approx(base.path_length, rel=0.1)
    world = World(load_scenario("t-12"), 3, mirror="sumo", sim_dt=dt)
    try:
        for _ in range(7):
            world.advance(Command(0.0, 1.0))
        # SUMO's clock runs one step ahead: the mirror steps once to insert the car and persons.
        assert world.mirror.time - dt == pytest.approx(7 * dt) == world.time
    finally:
        world.close()


def test_walkers_slow_down_to_reach_a_target_within_one_step():
    pos, targets = np.array([[0.0, 0.0], [0.0, 0.0]]), np.array([[0.1, 0.0], [5.0, 0.0]])
    pref = np.zeros((2, 2))
    for dt in (0.05, 0.2):
        preferred_velocities(pos, targets, np.array([True, True]), 1.2, dt, pref)
        assert pref[0] == pytest.approx([min(1.2, 0.1 / dt), 0.0]) and pref[1] == pytest.approx([1.2, 0.0])


def _walk_beside_a_standing_car(walk_round_car: bool, seconds: float) -> np.ndarray:
    """Where a walker ends who starts beside the middle of a car standing across her way: the
    car's rear axle at (3.1, 0) heading east, she 1.9 m south of its middle, bound for cross-10's
    goal straight north of her at (4.5, 20)."""
    sc = load_scenario("cross-10")
    offsets, radii = VehicleParams().discs()
    disc_pos, disc_vel, _ = car_discs(3.1, 0.0, 0.0, 0.0, offsets, radii)
    crowd = Crowd(sc, np.random.default_rng(0), CrowdConfig(n_peds=1, walk_round_car=walk_round_car))
    crowd.pos[0], crowd.intention[0] = (4.5, -1.9), int(np.argmin(np.hypot(*(sc.ped_goals - (4.5, 20.0)).T)))
    crowd._reroute()  # her way from there, not from where she was spawned
    for _ in range(int(round(seconds / 0.05))):
        crowd.step(0.05, disc_pos, disc_vel, radii)
    return crowd.pos[0]


def test_walkers_go_round_a_standing_car_with_walk_round_car():
    """PORCA alone slides her to the car's front corner and holds her there (its local
    minimum); walking round, she is well past the car after 10 s."""
    assert _walk_beside_a_standing_car(False, 10.0)[1] < 0.0
    assert _walk_beside_a_standing_car(True, 10.0)[1] > 3.0


def test_a_walker_held_going_round_the_car_turns_back():
    """Beside a car on the x axis, heading into it: she goes round the way her preferred
    velocity leans (east: clockwise), at full speed, and the other way once held for
    ROUND_CAR_TURN s (a wall beyond the car's front)."""
    disc_pos, disc_r = np.array([[0.0, 0.0], [3.0, 0.0]]), np.array([1.0, 1.0])
    pos, still = np.array([[1.5, -1.5]]), np.zeros((1, 2))
    sense, held = np.zeros(1, np.int64), np.zeros(1)
    pref = np.array([[0.3, 1.0]])
    walk_round_car(pos, still, pref, disc_pos, disc_r, 0.25, 0.05, sense, held)
    assert sense[0] == 1 and pref[0] == pytest.approx([np.hypot(0.3, 1.0), 0.0])
    for _ in range(int(round(ROUND_CAR_TURN / 0.05))):
        pref[:] = (0.3, 1.0)
        walk_round_car(pos, still, pref, disc_pos, disc_r, 0.25, 0.05, sense, held)
    assert sense[0] == -1 and pref[0, 0] < 0
    pref[:] = (0.0, -1.0)  # her way leads off the car: she walks it
    walk_round_car(pos, still, pref, disc_pos, disc_r, 0.25, 0.05, sense, held)
    assert sense[0] == 0 and pref[0] == pytest.approx([0.0, -1.0])


def test_crowd_settings_are_checked():
    assert crowd_config(12, "walk_round_car=true,respawn_prob=0.25") == CrowdConfig(
        n_peds=12, walk_round_car=True, respawn_prob=0.25)
    assert crowd_config() == CrowdConfig()
    for spec, needle in (("n_peds=3", "--peds"), ("walk_round_car=2", "true or false"), ("respawn_prob=x", "--crowd"),
                         ("wings", "NAME=VALUE")):
        with pytest.raises(UserError, match=needle):
            crowd_config(None, spec)


def test_renders_show_a_belief_where_the_planner_has_one():
    from letsdrive_plugin.planners import make_planner
    from letsdrive_plugin.sim.render import drive_frames

    pomdp = run_drive(replace(SHORT, max_time=3.0, record=True), make_planner("decoupled-pomdp", trials=5))
    goals, probs = pomdp.frames[-1].believed
    assert goals.shape == probs.shape == (30,) and np.all((probs > 0) & (probs <= 1))
    assert np.all(goals < pomdp.scenario.n_intentions)
    assert run_drive(replace(SHORT, max_time=1.0, record=True)).frames[-1].believed is None  # NH-PORCA has none
    with_belief, without = drive_frames(pomdp, every=10**6)[-1], None
    pomdp.frames[-1].believed = None
    without = drive_frames(pomdp, every=10**6)[-1]
    assert with_belief.shape == without.shape and np.any(with_belief != without)


def test_renders_show_the_executed_command():
    from letsdrive_plugin.sim.render import drive_frames

    result = run_drive(replace(SHORT, max_time=2.0, record=True))
    last = result.frames[-1]
    assert last.command is not None and len(last.command) == 2
    shown = drive_frames(result, every=10**6)[-1]
    last.command = (0.5, -1.5)  # another command: another arrow and caption
    other = drive_frames(result, every=10**6)[-1]
    assert np.any(shown != other)


def test_a_long_drive_makes_a_gif_of_at_most_300_frames_in_real_time():
    from letsdrive_plugin.sim.drive import Frame
    from letsdrive_plugin.sim.render import MAX_GIF_FRAMES, animation_fps, every_for

    frames = [Frame(0.1 * k, np.zeros(4), np.zeros((0, 2)), np.zeros(0, int), False) for k in range(1201)]
    fps = animation_fps("long.gif", frames, 10.0)
    kept = len(range(0, len(frames), every_for(frames, fps)))
    assert kept <= MAX_GIF_FRAMES + 1 and kept / fps == pytest.approx(120.0, rel=0.05)  # still real time
    assert animation_fps("long.mp4", frames, 10.0) == 10.0  # MP4 keeps every frame asked for
    assert animation_fps("short.gif", frames[:100], 10.0) == 10.0
