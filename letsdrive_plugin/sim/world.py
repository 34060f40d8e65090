"""The simulated world of one drive: a map, the car, a PORCA crowd and, optionally, SUMO.

Our state is the source of truth; :meth:`World.advance` moves it by one simulator step
(``sim_dt`` s, the one step length everything here takes: crowd, car and SUMO) under a held
command, mirrors it into SUMO and says how the drive stands (:class:`StepOutcome`).  The drive
loop (:mod:`letsdrive_plugin.sim.drive`) and the gymnasium env (:mod:`letsdrive_plugin.envs`)
both run on it, so they end drives and count collisions alike, and an env episode with seed S
starts exactly like ``letsdrive drive --seed S``.

A drive ends when the car's rear axle reaches its goal ("success": within ``goal_tolerance``
of it, or across the goal's line beside it, :mod:`~letsdrive_plugin.driving.goal`),
when it leaves the map square ("left_map"), at ``max_time`` ("timeout"), or — only with
``stop_on_collision`` — while the car touches a pedestrian or a building ("collision").
Otherwise a collision is counted at its onset and the drive goes on, as in the paper's tables.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from sumo_scenarios import Scenario, UserError

from ..driving.goal import goal_reached
from ..physics.collision import (
    MIN_COLLISION_SPEED,
    car_discs,
    hits_building,
    pedestrians_hit,
    touched_side,
)
from ..physics.porca import PorcaParams
from ..physics.vehicle import CarState, VehicleParams, wrap_angle
from ..planners import Command, Observation, Task
from .crowd import Crowd, CrowdConfig

MIRRORS = ("sumo", "gui", "none")  # libsumo, sumo-gui (watch it live), no SUMO
RUNNING = "running"


@dataclass(frozen=True)
class Contact:
    """What one step's collision check found: the car touches a pedestrian (while moving) or
    a building."""

    pedestrian: bool
    building: bool

    @property
    def any(self) -> bool:
        return self.pedestrian or self.building


@dataclass(frozen=True)
class PedestrianContact:
    """How one pedestrian collision began, to tell a car that drove into a walker from a
    walker who walked into a slow car: the step's time (s), the car's speed (m/s, negative
    reversing), the side of its footprint she touched (front, rear, left, right), her speed,
    and how fast each closed on the other along the contact normal (m/s; positive: toward
    the other).  The car's closing speed is its velocity at the touched point, turning
    included."""

    time: float
    car_speed: float
    side: str
    ped_speed: float
    ped_closing: float
    car_closing: float

    def row(self) -> dict:
        return {"time": round(self.time, 6), "car_speed": round(self.car_speed, 3), "side": self.side,
                "ped_speed": round(self.ped_speed, 3), "ped_closing": round(self.ped_closing, 3),
                "car_closing": round(self.car_closing, 3)}


@dataclass(frozen=True)
class StepOutcome:
    """One world step's result: what touches the car after the move (``contact``), which
    collisions began on this step (a contact that was not there the step before), and the
    drive's ``status``: "running", or how it ended ("success", "collision", "left_map",
    "timeout")."""

    contact: Contact
    new_pedestrian: bool
    new_building: bool
    status: str

    @property
    def new_collision(self) -> bool:
        return self.new_pedestrian or self.new_building

    @property
    def done(self) -> bool:
        return self.status != RUNNING


def check_settings(mirror: str, sim_dt: float, max_time: float, goal_tolerance: float) -> None:
    """Raise a :class:`UserError` naming the first bad world setting."""
    if mirror not in MIRRORS:
        raise UserError(f"mirror must be one of {', '.join(MIRRORS)}, got {mirror!r}")
    if not (max_time > 0 and goal_tolerance > 0 and 0 < sim_dt <= 1):
        raise UserError("max_time and goal_tolerance must be positive and sim_dt in (0, 1] s")


def choose_start_goal(scenario: Scenario, rng: np.random.Generator) -> tuple[int, int, np.ndarray]:
    """A start arm, a different goal arm and the start pose (x, y, yaw), yaw jittered by up
    to 10 degrees as the paper randomises the car's initial direction."""
    n = len(scenario.ego_starts)
    start = int(rng.integers(n))
    goal = int((start + 1 + rng.integers(n - 1)) % n)
    x, y, yaw = scenario.ego_starts[start]
    yaw += math.radians(rng.uniform(-10.0, 10.0))
    return start, goal, np.array([x, y, yaw])


def seed_streams(seed: int) -> list[np.random.SeedSequence]:
    """A drive seed's three independent streams: the start and goal, the crowd, the planner."""
    return np.random.SeedSequence(seed).spawn(3)


def drive_arms(scenario: Scenario, seed: int) -> tuple[int, int]:
    """The start and goal arms the drive with ``seed`` takes on ``scenario``, without driving it."""
    start, goal, _ = choose_start_goal(scenario, np.random.default_rng(seed_streams(seed)[0]))
    return start, goal


class World:
    """One seeded drive's world.  ``seed`` fixes the start, the goal, the crowd and the seed
    handed to the planner (:meth:`task`); ``mirror`` is "sumo" (libsumo), "gui" (sumo-gui) or "none".  Times in
    s, distances in m.  Counters: ``pedestrian_collisions``, ``building_collisions`` (onsets)
    and ``path_length`` (m the rear axle travelled; ``reverse_length`` of it backing up);
    ``ped_contacts`` describes each pedestrian collision's onset.  ``turn``: rad from the start
    arm's heading to the goal arm's (negative: a right turn)."""

    def __init__(self, scenario: Scenario, seed: int, crowd: CrowdConfig = CrowdConfig(),
                 porca: PorcaParams = PorcaParams(), vehicle: VehicleParams = VehicleParams(),
                 mirror: str = "sumo", sim_dt: float = 0.1, max_time: float = 120.0, goal_tolerance: float = 2.0,
                 stop_on_collision: bool = False, sumo_args: tuple[str, ...] = ()):
        check_settings(mirror, sim_dt, max_time, goal_tolerance)
        self.scenario, self.vehicle, self.porca, self.sim_dt = scenario, vehicle, porca, sim_dt
        self.goal_tolerance, self.stop_on_collision = goal_tolerance, stop_on_collision
        self.max_steps = int(round(max_time / sim_dt))
        seeds = seed_streams(seed)
        self.start_arm, self.goal_arm, pose = choose_start_goal(scenario, np.random.default_rng(seeds[0]))
        self.planner_seed = int(seeds[2].generate_state(1)[0])
        self.car = CarState(*pose, v=0.0)
        self.goal = scenario.ego_goals[self.goal_arm]
        # The car leaves its goal arm outward, opposite to a start on that arm facing the junction.
        self.goal_heading = float(wrap_angle(scenario.ego_starts[self.goal_arm][2] + math.pi))
        self.turn = scenario.arm_turn(self.start_arm, self.goal_arm)
        self.offsets, self.radii = vehicle.discs()
        disc_pos, _, _ = car_discs(self.car.x, self.car.y, self.car.yaw, self.car.v, self.offsets, self.radii)
        self.crowd = Crowd(scenario, np.random.default_rng(seeds[1]), crowd, porca, keep_clear=disc_pos)
        self.steps = 0
        self.contact = Contact(False, False)
        self.pedestrian_collisions = self.building_collisions = 0
        self.ped_contacts: list[PedestrianContact] = []
        self.path_length = self.reverse_length = 0.0
        self.mirror = None
        if mirror != "none":
            from .sumo_bridge import SumoMirror  # libsumo loads only when mirroring

            self.mirror = SumoMirror(scenario.sumocfg, crowd.n_peds, seed, vehicle.front, vehicle.rear,
                                     2 * vehicle.half_width, step_length=sim_dt, extra_args=tuple(sumo_args),
                                     backend="gui" if mirror == "gui" else "auto")

    def task(self) -> Task:
        """What a planner is told before the drive."""
        return Task(self.scenario, self.vehicle, self.goal.copy(), self.scenario.ego_goal_node(self.goal_arm),
                    self.planner_seed, goal_heading=self.goal_heading)

    @property
    def time(self) -> float:
        """s since the start (counted in whole steps, so it never drifts)."""
        return self.steps * self.sim_dt

    def observation(self) -> Observation:
        return Observation(self.time, self.car.as_array(), self.crowd.pos.copy(), self.crowd.vel.copy(),
                           self.goal.copy())

    def advance(self, command: Command) -> StepOutcome:
        """Advance ``sim_dt`` s: the crowd reacts to the car where it is, then the car moves
        under ``command``; returns the contacts after the move and the drive's status."""
        car, veh = self.car, self.vehicle
        x0, y0, yaw0 = car.x, car.y, car.yaw
        disc_pos, disc_vel, _ = car_discs(car.x, car.y, car.yaw, car.v, self.offsets, self.radii)
        self.crowd.step(self.sim_dt, disc_pos, disc_vel, self.radii)
        car.step(command.steer, command.accel, self.sim_dt, veh, command.gear)
        if self.mirror is not None:
            self.mirror.push(car.x, car.y, car.yaw, self.crowd.pos)
        self.steps += 1
        moved = math.hypot(car.x - x0, car.y - y0)
        self.path_length += moved
        self.reverse_length += moved if car.v < 0 else 0.0
        hit = pedestrians_hit(car.x, car.y, car.yaw, veh.front, veh.rear, veh.half_width, self.crowd.pos,
                              self.porca.radius) if abs(car.v) > MIN_COLLISION_SPEED else []
        hit_ped = len(hit) > 0
        hit_building = hits_building(car.x, car.y, car.yaw, veh.front, veh.rear, veh.half_width, self.scenario.grid)
        before, contact = self.contact, Contact(bool(hit_ped), bool(hit_building))
        self.contact = contact
        new_ped, new_building = contact.pedestrian and not before.pedestrian, contact.building and not before.building
        self.pedestrian_collisions += int(new_ped)
        if new_ped:
            self.ped_contacts.append(self._describe_contact(hit[0], wrap_angle(car.yaw - yaw0) / self.sim_dt))
        self.building_collisions += int(new_building)
        return StepOutcome(contact, new_ped, new_building, self._status())

    def _describe_contact(self, ped: int, yaw_rate: float) -> PedestrianContact:
        car, veh = self.car, self.vehicle
        side, point, normal = touched_side(*self.crowd.pos[ped], car.x, car.y, car.yaw, veh.front, veh.rear,
                                           veh.half_width)
        c, s = math.cos(car.yaw), math.sin(car.yaw)
        vx, vy = self.crowd.vel[ped]
        ped_vel = np.array([c * vx + s * vy, -s * vx + c * vy])  # in the car's frame
        point_vel = np.array([car.v - yaw_rate * point[1], yaw_rate * point[0]])
        return PedestrianContact(self.time, float(car.v), side, float(math.hypot(vx, vy)),
                                 float(-ped_vel @ normal), float(point_vel @ normal))

    def _status(self) -> str:
        if self.contact.any and self.stop_on_collision:
            return "collision"
        if goal_reached(self.car.x, self.car.y, self.goal[0], self.goal[1], self.goal_heading, self.goal_tolerance):
            return "success"
        if self.off_map():
            return "left_map"
        return "timeout" if self.steps >= self.max_steps else RUNNING

    def goal_distance(self) -> float:
        """m from the car's rear axle to its goal."""
        return math.hypot(self.car.x - self.goal[0], self.car.y - self.goal[1])

    def off_map(self) -> bool:
        return abs(self.car.x) > self.scenario.half or abs(self.car.y) > self.scenario.half

    def close(self) -> None:
        if self.mirror is not None:
            self.mirror.close()
            self.mirror = None
