"""Every packed array and particle row is read with the names it was written with."""
import math
from dataclasses import fields

import numpy as np

from letsdrive_plugin.driving import layout, params
from letsdrive_plugin.driving.belief import CrowdBelief
from letsdrive_plugin.driving.layout import (
    ATTENTIVE,
    CAR_COLS,
    DISTRACTED,
    EMPTY,
    PED_INTENTION,
    PED_MODE,
    PED_SPEED,
    PED_X,
    PED_Y,
    ped_base,
    state_history,
)
from letsdrive_plugin.driving.params import SLOTS, ModelParams, pack
from letsdrive_plugin.driving.rewards import Rewards
from letsdrive_plugin.physics import porca
from letsdrive_plugin.physics.porca import PorcaParams
from letsdrive_plugin.physics.vehicle import VehicleParams
from sumo_scenarios import load_scenario


def _constants(module, prefix):
    return {k: v for k, v in vars(module).items() if k.startswith(prefix) and isinstance(v, int)}


def test_model_settings_land_in_the_slots_named_for_them():
    # Distinct values everywhere, so a slot holding another setting's value shows.
    p = ModelParams(dt=0.31, speed_noise=0.07, heading_noise=0.33, lookahead=3.1, goal_tolerance=2.3, pos_res=0.41,
                    vel_res=0.29, front=4.1, rear=0.93, half_width=1.17, wall_front=3.77, wall_creep=0.13,
                    in_front_deg=71.0,
                    stop_dist=0.53, slow_dist=2.11, ped_margin="closing")
    r = Rewards(crash=-999.0, crash_base=0.51, time=-0.11, accel=-0.13, charge_accelerate=True, path_weight=0.17)
    v = VehicleParams(wheelbase=2.71, max_steer=0.61, max_speed=1.49, max_accel=1.47, front=3.61, rear=0.81,
                      half_width=0.96)
    prm = pack(p, r, v, ped_radius=0.27, gamma=0.97)
    expected = {
        "dt": p.dt, "speed_noise": p.speed_noise, "heading_noise": p.heading_noise, "lookahead": p.lookahead,
        "goal_tolerance": p.goal_tolerance, "pos_res": p.pos_res, "vel_res": p.vel_res, "front": p.front,
        "rear": p.rear, "half_width": p.half_width, "in_front": math.radians(71.0), "stop_dist": p.stop_dist,
        "slow_dist": p.slow_dist, "crash": r.crash, "crash_base": r.crash_base, "time": r.time, "accel": r.accel,
        "path_weight": r.path_weight, "wheelbase": v.wheelbase, "max_steer": v.max_steer, "max_speed": v.max_speed,
        "max_accel": v.max_accel, "ped_radius": 0.27, "gamma": 0.97, "charge_accelerate": 1.0,
        "body_front": v.front, "body_rear": v.rear, "body_half_width": v.half_width, "wall_front": p.wall_front,
        "wall_creep": p.wall_creep, "ped_margin_closing": 1.0,
    }
    assert set(expected) == set(SLOTS) and len(prm) == len(SLOTS)
    assert all(prm[SLOTS.index(name)] == value for name, value in expected.items())
    k = _constants(params, "K_")
    assert sorted(k.values()) == list(range(len(SLOTS)))  # one constant per slot, none shared


def test_porca_constants_name_the_fields_they_read():
    values = {f.name: 0.5 + i for i, f in enumerate(fields(PorcaParams))}
    values["rho_far"], values["rho_near"] = 0.1, 0.9  # the checks PorcaParams makes
    cfg = PorcaParams(**values).as_array()
    k = _constants(porca, "P_")
    assert sorted(k.values()) == list(range(len(porca.SLOTS)))
    for const, index in k.items():
        assert cfg[index] == values[porca.SLOTS[index]], const
    assert cfg[porca.P_RADIUS] == values["radius"] and cfg[porca.P_CAR_TAU_OBST] == values["car_time_horizon_obst"]


def test_sampled_scenarios_use_the_layout_the_model_reads():
    sc = load_scenario("cross-10")
    belief = CrowdBelief(sc)
    pos = np.array([[1.0, 2.0], [-3.0, 4.0], [60.0, 60.0]])  # the third is out of range
    belief.update(0.0, np.array([0.0, 0.0, 0.0, 0.0]), pos, np.zeros_like(pos))
    belief.probs[0] = 0.0
    belief.probs[0, 3, DISTRACTED] = 1.0  # sure: goal 3, distracted
    belief.probs[1] = 0.0
    belief.probs[1, sc.n_intentions - 1, ATTENTIVE] = 1.0  # sure: stops, attentive
    car = np.array([0.5, -0.5, 0.3, 1.2, 7.0])
    states, _ = belief.sample(car, 4, 3, np.random.default_rng(0))
    assert states.shape == (4, layout.width(3)) and np.all(states[:, :CAR_COLS] == car)
    a, b, c = ped_base(0), ped_base(1), ped_base(2)
    assert np.all(states[:, a + PED_X] == 1.0) and np.all(states[:, a + PED_Y] == 2.0)
    assert np.all(states[:, a + PED_INTENTION] == 3) and np.all(states[:, a + PED_MODE] == DISTRACTED)
    assert np.all(states[:, b + PED_INTENTION] == sc.n_intentions - 1) and np.all(states[:, b + PED_MODE] == ATTENTIVE)
    assert np.all(states[:, a + PED_SPEED] >= belief.params.min_walking_speed)
    assert np.all(states[:, c + PED_INTENTION] == EMPTY)
    cars, peds = state_history(states[:1], 3)
    assert np.array_equal(cars[0], car[:3]) and np.array_equal(peds[0, :2], pos[:2]) and np.all(np.isinf(peds[0, 2]))
