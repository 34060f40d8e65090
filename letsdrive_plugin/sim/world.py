"""The simulated world of one drive: a map, the car, a PORCA crowd and, optionally, SUMO.

Our state is the source of truth; :meth:`World.step` advances it by one simulator step
(``sim_dt``, SUMO's 0.1 s) under a held command and mirrors it into SUMO.  The drive loop
(:mod:`letsdrive_plugin.sim.drive`) and the gymnasium env (:mod:`letsdrive_plugin.envs`) both run
on it, so an env episode with seed S starts exactly like ``letsdrive drive --seed S``.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from sumo_scenarios import Scenario, UserError
from sumo_scenarios.scenario import RASTER_RES

from ..physics.collision import car_discs, hits_building, pedestrians_hit
from ..physics.porca import PorcaParams
from ..physics.vehicle import CarState, VehicleParams
from ..planners import Observation, Task
from .crowd import Crowd, CrowdConfig

MIRRORS = ("sumo", "none")
MIN_COLLISION_SPEED = 1e-3  # m/s; a pedestrian walking into a standing car is not counted (authors' rule)


@dataclass(frozen=True)
class Contact:
    """What one step's collision check found: the car touches a pedestrian (while moving) or
    a building."""

    pedestrian: bool
    building: bool

    @property
    def any(self) -> bool:
        return self.pedestrian or self.building


def choose_start_goal(scenario: Scenario, rng: np.random.Generator) -> tuple[int, int, np.ndarray]:
    """A start arm, a different goal arm and the start pose (x, y, yaw), yaw jittered by up
    to 10 degrees as the paper randomises the car's initial direction."""
    n = len(scenario.spec.arms)
    start = int(rng.integers(n))
    goal = int((start + 1 + rng.integers(n - 1)) % n)
    x, y, yaw = scenario.ego_starts[start]
    yaw += math.radians(rng.uniform(-10.0, 10.0))
    return start, goal, np.array([x, y, yaw])


class World:
    """One seeded drive's world.  ``seed`` fixes the start, the goal, the crowd and the seed
    handed to the planner (:meth:`task`); ``mirror`` is "sumo" (libsumo) or "none"."""

    def __init__(self, scenario: Scenario, seed: int, crowd: CrowdConfig = CrowdConfig(),
                 porca: PorcaParams = PorcaParams(), vehicle: VehicleParams = VehicleParams(),
                 mirror: str = "sumo", sim_dt: float = 0.1):
        if mirror not in MIRRORS:
            raise UserError(f"mirror must be one of {', '.join(MIRRORS)}, got {mirror!r}")
        self.scenario, self.vehicle, self.porca, self.sim_dt = scenario, vehicle, porca, sim_dt
        seeds = np.random.SeedSequence(seed).spawn(3)
        self.start_arm, self.goal_arm, pose = choose_start_goal(scenario, np.random.default_rng(seeds[0]))
        self.planner_seed = int(seeds[2].generate_state(1)[0])
        self.car = CarState(*pose, v=0.0)
        self.goal = scenario.ego_goals[self.goal_arm]
        self.offsets, self.radii = vehicle.discs()
        disc_pos, _, _ = car_discs(self.car.x, self.car.y, self.car.yaw, self.car.v, self.offsets, self.radii)
        self.crowd = Crowd(scenario, np.random.default_rng(seeds[1]), crowd, porca, keep_clear=disc_pos)
        self.steps = 0
        self.mirror = None
        if mirror == "sumo":
            from .sumo_bridge import SumoMirror  # libsumo loads only when mirroring

            self.mirror = SumoMirror(scenario.sumocfg, crowd.n_peds, seed, vehicle.front, vehicle.rear,
                                     2 * vehicle.half_width)

    def task(self) -> Task:
        """What a planner is told before the drive."""
        return Task(self.scenario, self.vehicle, self.goal.copy(), self.scenario.ego_goal_node(self.goal_arm),
                    self.planner_seed)

    @property
    def time(self) -> float:
        """s since the start (counted in whole steps, so it never drifts)."""
        return self.steps * self.sim_dt

    def observation(self) -> Observation:
        return Observation(self.time, self.car.as_array(), self.crowd.pos.copy(), self.crowd.vel.copy(),
                           self.goal.copy())

    def step(self, steer: float, accel: float) -> Contact:
        """Advance ``sim_dt`` s: the crowd reacts to the car where it is, then the car moves
        under (steer rad, accel m/s^2); returns the contacts after the move."""
        car, veh = self.car, self.vehicle
        disc_pos, disc_vel, _ = car_discs(car.x, car.y, car.yaw, car.v, self.offsets, self.radii)
        self.crowd.step(self.sim_dt, disc_pos, disc_vel, self.radii)
        car.step(steer, accel, self.sim_dt, veh)
        if self.mirror is not None:
            self.mirror.push(car.x, car.y, car.yaw, self.crowd.pos)
        self.steps += 1
        hit_ped = car.v > MIN_COLLISION_SPEED and len(
            pedestrians_hit(car.x, car.y, car.yaw, veh.front, veh.rear, veh.half_width, self.crowd.pos,
                            self.porca.radius)) > 0
        hit_building = hits_building(car.x, car.y, car.yaw, veh.front, veh.rear, veh.half_width,
                                     self.scenario.clearance, self.scenario.half, RASTER_RES)
        return Contact(bool(hit_ped), bool(hit_building))

    def goal_distance(self) -> float:
        """m from the car's rear axle to its goal."""
        return math.hypot(self.car.x - self.goal[0], self.car.y - self.goal[1])

    def off_map(self) -> bool:
        return abs(self.car.x) > self.scenario.half or abs(self.car.y) > self.scenario.half

    def close(self) -> None:
        if self.mirror is not None:
            self.mirror.close()
            self.mirror = None
