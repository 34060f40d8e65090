"""The crowd-driving gymnasium env: the ego car among a PORCA crowd on a SUMO map.

Configured like highway-env: :meth:`CrowdDrivingEnv.default_config` returns a plain dict,
``gymnasium.make(id, config={...})`` or :meth:`configure` override it, and observations and
actions are ``{"type": ...}`` dicts (:mod:`.observation`, :mod:`.action`).

One env step is one decision: the command holds for ``simulation_frequency /
policy_frequency`` simulator steps of ``1 / simulation_frequency`` s (3 steps of 0.1 s by
default, the paper's rate).  The reward is the paper's (:meth:`Rewards.of_step`): -0.1 per
step, -0.1 for braking, and -1000 (v^2 + 0.5) on a collision's onset.  Episodes end as drives
do (:class:`~letsdrive_plugin.sim.world.World`): terminated at the goal, on a collision (with
``terminate_on_collision``) or when the car leaves the map, truncated after ``duration`` s;
``info["collisions"]`` counts collisions as ``letsdrive drive`` does.  ``reset(seed=S)`` gives
the drive ``letsdrive drive --seed S`` starts from (same start, goal and crowd);
``options={"map": name}`` picks the map of one episode.

Every env owns at most one SUMO simulation (libsumo allows one per process), so vectorise
with ``gymnasium.vector.AsyncVectorEnv``: one process, one SUMO.
"""
from __future__ import annotations

import copy
from dataclasses import fields

import gymnasium as gym

from sumo_scenarios import MapSpec, load_scenario, resolve_maps

from ..driving.intended_path import IntendedPath
from ..driving.rewards import Rewards
from ..features.raster import History
from ..physics.vehicle import VehicleParams
from ..sim.crowd import CrowdConfig
from ..sim.world import World, check_settings
from .action import action_factory
from .observation import observation_factory


class CrowdDrivingEnv(gym.Env):
    metadata = {"render_modes": ["rgb_array"], "render_fps": 3}

    def __init__(self, config: dict | None = None, render_mode: str | None = None, map: str | None = None) -> None:
        super().__init__()
        self.config = self.default_config()
        self.configure({**(config or {}), **({"maps": [map]} if map is not None else {})})
        if render_mode not in (None, "rgb_array"):
            raise ValueError(f"render_mode must be None or 'rgb_array', got {render_mode!r}")
        self.render_mode = render_mode
        self.world: World | None = None
        self._view = None

    @classmethod
    def default_config(cls) -> dict:
        """maps: names drawn from at each reset (or "train" / "test" / "all").  peds: crowd size.
        mirror: "sumo" or "none".  simulation_frequency / policy_frequency: Hz.  duration: s per
        episode.  goal_tolerance: m.  rewards: overrides of :class:`Rewards` fields.
        render_px_per_m: pixels per m of :meth:`render`."""
        return {
            "maps": ["cross-10"],
            "peds": 30,
            "mirror": "sumo",
            "observation": {"type": "HistoryImage"},
            "action": {"type": "JointDiscrete"},
            "simulation_frequency": 10,
            "policy_frequency": 3,
            "duration": 120.0,
            "goal_tolerance": 2.0,
            "terminate_on_collision": True,
            "rewards": {},
            "render_px_per_m": 10.0,
        }

    def configure(self, config: dict) -> None:
        """Apply overrides (top-level keys; a nested dict such as ``observation`` is replaced
        whole), check them, and rebuild the spaces."""
        unknown = set(config) - set(self.config)
        if unknown:
            raise ValueError(f"unknown config keys {sorted(unknown)}; known keys: {', '.join(sorted(self.config))}")
        cfg = {**self.config, **copy.deepcopy(config)}
        if not cfg["simulation_frequency"] >= cfg["policy_frequency"] > 0:
            raise ValueError("need simulation_frequency >= policy_frequency > 0")
        check_settings(cfg["mirror"], 1.0 / cfg["simulation_frequency"], cfg["duration"], cfg["goal_tolerance"])
        maps = cfg["maps"]
        self.map_specs: list[MapSpec] = resolve_maps(maps) if isinstance(maps, str) else \
            [s for m in maps for s in resolve_maps(m)]
        known = {f.name for f in fields(Rewards)}
        if set(cfg["rewards"]) - known:
            raise ValueError(f"unknown rewards {sorted(set(cfg['rewards']) - known)}; known: {', '.join(sorted(known))}")
        self.rewards = Rewards(**cfg["rewards"])
        self.crowd_config = CrowdConfig(n_peds=int(cfg["peds"]))
        self.vehicle = VehicleParams()
        self.config = cfg
        self.sim_dt = 1.0 / cfg["simulation_frequency"]
        self.sim_steps = max(1, int(round(cfg["simulation_frequency"] / cfg["policy_frequency"])))
        self.observation_type = observation_factory(self, cfg["observation"])
        self.action_type = action_factory(self, cfg["action"])
        self.observation_space = self.observation_type.space()
        self.action_space = self.action_type.space()
        self.metadata = {**self.metadata, "render_fps": cfg["policy_frequency"]}

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        options = options or {}
        drive_seed = int(seed) if seed is not None else int(self.np_random.integers(2 ** 31 - 1))
        if "map" in options:
            spec = resolve_maps(options["map"])[0]
        else:
            spec = self.map_specs[int(self.np_random.integers(len(self.map_specs)))]
        self.close()
        cfg = self.config
        self.world = World(load_scenario(spec), drive_seed, self.crowd_config, vehicle=self.vehicle,
                           mirror=cfg["mirror"], sim_dt=self.sim_dt, max_time=cfg["duration"],
                           goal_tolerance=cfg["goal_tolerance"], stop_on_collision=cfg["terminate_on_collision"])
        self.drive_seed = drive_seed
        self.intended = IntendedPath(self.world.scenario, self.vehicle, self.world.goal)
        self.history = History(self.observation_type.history_frames)
        self._observe_state()
        self._trail = [self.world.car.as_array()[:2]]
        return self.observation_type.observe(), self._info("running")

    def _observe_state(self) -> None:
        car = self.world.car.as_array()
        self.intended.update(car)
        self.history.push(car, self.world.crowd.pos)

    def step(self, action):
        if self.world is None:
            raise RuntimeError("call reset() before step()")
        command = self.action_type.command(action)
        crash_speed = None
        for _ in range(self.sim_steps):
            outcome = self.world.advance(command)
            if outcome.new_collision and crash_speed is None:
                crash_speed = self.world.car.v
            if outcome.done:
                break
        self._trail.append(self.world.car.as_array()[:2])
        self._observe_state()
        reward = self.rewards.of_step(command.accel, crash_speed)
        terminated = outcome.done and outcome.status != "timeout"
        truncated = outcome.status == "timeout"
        return self.observation_type.observe(), float(reward), terminated, truncated, self._info(outcome.status)

    def _info(self, outcome: str) -> dict:
        w = self.world
        return {"outcome": outcome, "time": w.time, "speed": w.car.v, "goal_distance": w.goal_distance(),
                "collisions": w.pedestrian_collisions + w.building_collisions, "map": w.scenario.name, "seed": self.drive_seed}

    def render(self):
        if self.render_mode != "rgb_array" or self.world is None:
            return None
        from ..sim.drive import Frame
        from ..sim.render import TopDownView

        w = self.world
        if self._view is None or self._view.scenario is not w.scenario:
            self._view = TopDownView(w.scenario, self.vehicle, self.config["render_px_per_m"])
        frame = Frame(w.time, w.car.as_array(), w.crowd.pos, w.crowd.intention, w.contact.any)
        return self._view.draw(frame, w.goal, self._trail, f"{w.scenario.name} seed {self.drive_seed}")

    def close(self) -> None:
        if self.world is not None:
            self.world.close()
            self.world = None


def _family(family: str) -> list[str]:
    return [s.name for s in resolve_maps("train") if s.family == family]


class CrossroadEnv(CrowdDrivingEnv):
    """The training crossroads, one drawn per episode."""

    @classmethod
    def default_config(cls) -> dict:
        return {**super().default_config(), "maps": _family("crossroad")}


class JunctionEnv(CrowdDrivingEnv):
    """The training T and Y junctions, one drawn per episode."""

    @classmethod
    def default_config(cls) -> dict:
        return {**super().default_config(), "maps": _family("junction")}
