"""The gymnasium envs: registration, the env checker, seeding, rewards, vector envs with SUMO."""
import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import letsdrive_plugin.envs  # noqa: F401  (registers the ids)
from letsdrive_plugin.envs import ENVS
from letsdrive_plugin.envs.crowd_env import CrowdDrivingEnv
from letsdrive_plugin.planners import Command, Planner
from letsdrive_plugin.sim.crowd import CrowdConfig
from letsdrive_plugin.sim.drive import DriveConfig, run_drive
from letsdrive_plugin.sim.world import World
from sumo_scenarios import load_scenario


def test_ids_are_registered_on_import():
    for env_id in ENVS:
        assert env_id in gym.registry
    assert gym.spec("letsdrive/Map-v0").max_episode_steps is None  # the env truncates after `duration` s


def test_episode_is_truncated_after_its_duration():
    env = CrowdDrivingEnv({"mirror": "none", "peds": 0, "duration": 1.5, "action": {"type": "Continuous"}})
    env.reset(seed=0)
    for n in range(1, 10):
        _, _, term, trunc, info = env.step(np.array([-1.0, 0.0]))  # stand still
        if term or trunc:
            break
    assert (n, term, trunc, info["outcome"]) == (5, False, True, "timeout") and info["time"] == pytest.approx(1.5)


@pytest.mark.parametrize("mirror", ["none", "sumo"])
def test_env_checker_passes(mirror):
    env = gym.make("letsdrive/Map-v0", map="t-12", render_mode="rgb_array", config={"mirror": mirror})
    check_env(env.unwrapped)
    env.close()


def test_kinematics_and_continuous_types_pass_the_checker():
    env = gym.make("letsdrive/Junction-v0", config={"mirror": "none", "observation": {"type": "Kinematics"},
                                                    "action": {"type": "Continuous"}})
    check_env(env.unwrapped, skip_render_check=True)
    obs, _ = env.reset(seed=4)
    assert obs.shape == (22, 7) and obs[0, 0] == 1.0 and obs[1, 0] == 1.0  # the car, its goal
    assert np.all(np.abs(obs) <= 1.0)
    assert env.unwrapped.world.scenario.spec.family == "junction"
    env.close()


def test_reset_seed_starts_the_drive_of_that_seed():
    env = gym.make("letsdrive/Map-v0", map="cross-12", config={"mirror": "none"})
    env.reset(seed=17)
    world = World(load_scenario("cross-12"), 17, mirror="none")
    assert np.array_equal(env.unwrapped.world.car.as_array(), world.car.as_array())
    assert np.array_equal(env.unwrapped.world.crowd.pos, world.crowd.pos)
    env.close()


def test_same_seed_and_actions_give_the_same_episode():
    def run():
        env = gym.make("letsdrive/Crossroad-v0", config={"mirror": "none"})
        env.action_space.seed(5)
        obs, info = env.reset(seed=5)
        total, frames = 0.0, [obs]
        for _ in range(40):
            obs, r, term, trunc, info = env.step(env.action_space.sample())
            total += r
            frames.append(obs)
            if term or trunc:
                break
        env.close()
        return total, np.stack(frames), info

    a, b = run(), run()
    assert a[0] == b[0] and np.array_equal(a[1], b[1]) and a[2] == b[2]


def test_rewards_follow_the_paper():
    env = CrowdDrivingEnv({"mirror": "none", "peds": 0, "action": {"type": "Continuous"}})
    env.reset(seed=0)
    _, r_keep, *_ = env.step(np.array([0.0, 0.0]))
    _, r_accel, *_ = env.step(np.array([1.0, 0.0]))
    _, r_brake, *_ = env.step(np.array([-1.0, 0.0]))
    assert (r_keep, r_accel, r_brake) == pytest.approx((-0.1, -0.1, -0.2))



def test_a_collision_is_paid_and_counted_once():
    env = CrowdDrivingEnv({"mirror": "none", "peds": 5, "action": {"type": "Continuous"}})
    env.reset(seed=0)
    w = env.world
    veh = w.vehicle
    # A pedestrian under the middle of the car cannot leave its footprint within 0.1 s.
    mid = (veh.front - veh.rear) / 2
    w.crowd.pos[0] = (w.car.x + mid * np.cos(w.car.yaw), w.car.y + mid * np.sin(w.car.yaw))
    _, r, term, trunc, info = env.step(np.array([1.0, 0.0]))
    v = veh.max_accel * 0.1  # the car's speed after the first 0.1 s step, when the contact begins
    assert r == pytest.approx(-0.1 - 1000.0 * (v * v + 0.5))
    assert (term, trunc, info["outcome"], info["collisions"]) == (True, False, "collision", 1)


class _FullThrottle(Planner):
    """A planner that drives straight on at full throttle, at the env's 0.3 s decisions."""

    name, decision_period = "full-throttle", 0.3

    def act(self, obs):
        return Command(0.0, self.task.vehicle.max_accel)


def test_env_and_drive_end_and_count_collisions_alike():
    seed, peds, seconds = 1, 120, 12.0
    env = CrowdDrivingEnv({"mirror": "none", "peds": peds, "maps": ["cross-08"], "duration": seconds,
                           "terminate_on_collision": False, "action": {"type": "Continuous"}})
    env.reset(seed=seed)
    while True:
        _, _, term, trunc, info = env.step(np.array([1.0, 0.0]))
        if term or trunc:
            break
    drive = run_drive(DriveConfig(map="cross-08", seed=seed, mirror="none", max_time=seconds,
                                  crowd=CrowdConfig(n_peds=peds)), _FullThrottle())
    assert drive.ped_collisions + drive.building_collisions >= 1  # the case is not vacuous
    assert info["collisions"] == drive.ped_collisions + drive.building_collisions
    assert (info["outcome"], info["time"]) == (drive.outcome, drive.time)


def test_bad_config_is_one_clear_error():
    with pytest.raises(ValueError, match="unknown config keys"):
        CrowdDrivingEnv({"pedestrians": 3})
    with pytest.raises(ValueError, match="unknown observation type"):
        CrowdDrivingEnv({"observation": {"type": "Lidar"}})
    with pytest.raises(ValueError, match="mirror"):
        CrowdDrivingEnv({"mirror": "traci"})
    # A typo in an observation's or action's options names the options there are.
    with pytest.raises(ValueError, match="no option 'frame'; its options: frames, size, levels"):
        CrowdDrivingEnv({"observation": {"type": "HistoryImage", "frame": 3}})
    with pytest.raises(ValueError, match="no option 'pedestrian_count'.*pedestrians_count"):
        CrowdDrivingEnv({"observation": {"type": "Kinematics", "pedestrian_count": 5}})
    with pytest.raises(ValueError, match="Continuous has no option 'scale'; its options: none"):
        CrowdDrivingEnv({"action": {"type": "Continuous", "scale": 2}})


def test_async_vector_env_runs_one_sumo_per_worker():
    envs = gym.vector.AsyncVectorEnv(
        [lambda: gym.make("letsdrive_plugin.envs:letsdrive/Map-v0", map="t-12", config={"mirror": "sumo"})] * 2,
        context="spawn")
    try:
        obs, _ = envs.reset(seed=[0, 1])
        assert obs.shape == (2, 9, 32, 32)
        for _ in range(5):
            obs, rewards, term, trunc, infos = envs.step(envs.action_space.sample())
        assert obs.shape == (2, 9, 32, 32) and rewards.shape == (2,)
        assert not np.array_equal(obs[0], obs[1])  # different seeds, different drives
    finally:
        envs.close()


@pytest.mark.parametrize("hz", [20, 5])  # simulation steps of 0.05 s and 0.2 s
def test_env_runs_at_other_simulation_steps(hz):
    env = CrowdDrivingEnv({"mirror": "sumo", "simulation_frequency": hz, "policy_frequency": 5})
    env.reset(seed=2)
    for n in range(1, 6):
        _, _, term, trunc, info = env.step(env.action_space.sample())
        assert not (term or trunc)
    assert info["time"] == pytest.approx(n * 0.2) == env.world.mirror.time - 1.0 / hz  # SUMO: one insertion step
    env.close()


def test_highway_envs_own_observation_types_observe_our_crowd():
    pytest.importorskip("highway_env")
    import gymnasium as gym

    kin = {"type": "Kinematics", "vehicles_count": 6, "features": ["presence", "x", "y"], "absolute": True,
           "normalize": False, "see_behind": True}
    env = gym.make("letsdrive/Map-v0", config={"mirror": "none", "observation": {"type": "Highway", "observation": kin}})
    obs, _ = env.reset(seed=3)
    world = env.unwrapped.world
    assert env.observation_space.contains(obs) and obs[:, 0].sum() == 6
    # Every observed walker is one of our pedestrians, where our crowd has it.
    dist = np.hypot(*(obs[1:, None, 1:] - world.crowd.pos[None]).transpose(2, 0, 1))
    assert np.all(dist.min(axis=1) < 1e-3)
    grid = {"type": "OccupancyGrid", "grid_size": [[-20, 20], [-20, 20]], "grid_step": [2, 2], "features": ["presence"]}
    env = gym.make("letsdrive/Map-v0", config={"mirror": "none", "observation": {"type": "Highway", "observation": grid}})
    obs, _ = env.reset(seed=3)
    assert obs.shape == (1, 20, 20) and 5 <= obs.sum() <= 30  # the 30 pedestrians, some sharing cells
    with pytest.raises(ValueError, match="has no option"):
        gym.make("letsdrive/Map-v0", config={"observation": {"type": "Highway", "cells": 3}})
