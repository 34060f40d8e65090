import math

import numpy as np
import pytest

from letsdrive_plugin.physics.orca import agent_line
from letsdrive_plugin.physics.porca import (
    PorcaParams,
    crowd_step,
    pedestrian_responses,
    pedestrian_share,
    vehicle_velocity,
)
from sumo_scenarios.geometry import polygon_obstacles

NO_OBSTACLES = polygon_obstacles([])


def test_responsibility_split_follows_the_gap():
    assert pedestrian_share(-0.1, 0.95, 0.05, 10.0) == 0.95
    assert pedestrian_share(12.0, 0.95, 0.05, 10.0) == 0.05
    assert pedestrian_share(5.0, 0.95, 0.05, 10.0) == pytest.approx(0.5)
    assert pedestrian_share(2.0, 0.95, 0.05, 10.0) == pytest.approx(0.05 + 0.9 * 0.8)


def test_shares_of_one_pair_sum_to_the_whole_correction():
    args = (0.0, 0.0, 3.0, 0.3, 1.0, 0.0, 1.5, 0.1, 10.0)
    full, ped, car = (np.array(agent_line(*args, share)) for share in (1.0, 0.8, 0.2))
    assert ped[:2] + car[:2] == pytest.approx(full[:2])
    assert ped[2:] == pytest.approx(full[2:])


def car_discs_at(x, v):
    pos = np.array([[x + 0.55, 0.0], [x + 1.65, 0.0], [x + 2.75, 0.0], [x + 3.85, 0.0]])
    return pos, np.tile([v, 0.0], (4, 1)), np.full(4, 1.2)


def step_one(ped, vel, pref, params, car_x, car_v, steps=1):
    pos, velo, patience = np.array([ped], float), np.array([vel], float), np.ones(1)
    for _ in range(steps):
        dp, dv, dr = car_discs_at(car_x, car_v)
        crowd_step(pos, velo, np.array([pref], float), patience, 1, dp, dv, dr, NO_OBSTACLES, params.as_array(), 0.1)
        car_x += car_v * 0.1
    return pos[0], velo[0]


def test_vehicles_are_avoided_over_a_longer_horizon():
    # A pedestrian walking at a car 5 m away reacts only through the 10x vehicle horizon.
    _, v_long = step_one((0.0, 0.0), (1.2, 0.0), (1.2, 0.0), PorcaParams(), 4.5, 0.0)
    _, v_short = step_one((0.0, 0.0), (1.2, 0.0), (1.2, 0.0), PorcaParams(vehicle_horizon_factor=1.0), 4.5, 0.0)
    assert v_short == pytest.approx([1.2, 0.0], abs=1e-3)
    assert np.linalg.norm(v_long - [1.2, 0.0]) > 0.1


def test_patient_pedestrian_does_not_walk_backwards():
    # An approaching car pushes a pedestrian who wants to cross in front of it.
    pos, vel = np.array([0.0, 0.0]), np.array([0.0, 1.2])
    for k in range(10):
        pos, vel = step_one(pos, vel, (0.0, 1.2), PorcaParams(), 1.0 - 0.15 * k, -1.5)
        assert vel[1] >= -1e-9


def test_standing_pedestrian_steps_out_of_the_cars_way():
    pos, _ = step_one((5.0, 0.3), (0.0, 0.0), (0.0, 0.0), PorcaParams(), 0.0, 1.5, steps=10)
    assert pos[1] > 0.6  # moved sideways, away from the car's centre line


def test_parameters_are_validated():
    with pytest.raises(ValueError):
        PorcaParams(time_horizon=0.0)
    with pytest.raises(ValueError):
        PorcaParams(rho_far=0.9, rho_near=0.5)
    with pytest.raises(ValueError):
        PorcaParams(radius=math.nan)


def test_pedestrian_responses_are_the_crowd_steps_velocities_for_each_preference():
    rng = np.random.default_rng(0)
    pos, vel = rng.uniform(-3, 3, (6, 2)), rng.uniform(-1, 1, (6, 2))
    patience = rng.uniform(0.2, 1.0, 6)
    dp, dv, dr = car_discs_at(-2.0, 1.0)
    cfg, i = PorcaParams().as_array(), 2
    prefs = np.array([[1.2, 0.0], [0.0, -1.2], [-0.8, 0.9]])
    before = patience.copy()
    out = pedestrian_responses(i, prefs, pos, vel, patience, 6, dp, dv, dr, NO_OBSTACLES, cfg, 0.1)
    assert np.array_equal(patience, before)  # the prediction changes nobody's state
    for g, pref in enumerate(prefs):
        p, v, pat, pr = pos.copy(), vel.copy(), patience.copy(), np.zeros((6, 2))
        pr[i] = pref
        crowd_step(p, v, pr, pat, 6, dp, dv, dr, NO_OBSTACLES, cfg, 0.1)
        assert np.array_equal(out[g], v[i])
    assert not np.allclose(out[0], out[1])


def test_the_car_keeps_its_preferred_velocity_in_its_cone_and_yields_to_a_pedestrian():
    dp, dv, dr = car_discs_at(0.0, 1.0)
    cfg, cone = PorcaParams().as_array(), math.radians(30.0)
    none = np.zeros((0, 2))

    def velocity(pref, ped_pos=none, ped_vel=none):
        return np.array(vehicle_velocity(dp, dr, dv[0], *pref, 0.0, cone, 1.5, ped_pos, ped_vel, len(ped_pos),
                                         NO_OBSTACLES, cfg, 0.1))

    assert velocity((1.5, 0.0)) == pytest.approx([1.5, 0.0], abs=1e-9)  # nothing in the way
    turned = velocity((0.0, 1.5))  # wants to turn 90 degrees left: held to the cone's edge
    assert math.degrees(math.atan2(turned[1], turned[0])) == pytest.approx(30.0, abs=1e-6)
    ahead = velocity((1.5, 0.0), np.array([[6.0, 0.0]]), np.zeros((1, 2)))  # standing 2 m ahead
    assert np.linalg.norm(ahead) < 1.0


