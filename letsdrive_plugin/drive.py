"""One seeded drive: a car, a planner and a PORCA crowd on a map, mirrored into SUMO.

The world advances in 0.1 s steps (SUMO's step length).  The planner decides every
``planner.decision_period`` seconds; its command holds in between.  A drive ends when the
car's rear axle is within ``goal_tolerance`` of its goal (success), after ``max_time``
(timeout), when the rear axle leaves the map square (left_map), or — only if
``stop_on_collision`` — at the first collision.  As in the paper's tables, a collision is
otherwise recorded and the drive goes on.

Decision times exclude the first decision, which also loads compiled code.

Decelerations are braking onsets: decisions whose commanded acceleration is negative while
the car moves, after a decision that did not brake.  Holding a brake counts once, so the
figure does not depend on the planner's decision rate.
"""
from __future__ import annotations

import math
import time
from dataclasses import asdict, dataclass, field

import numpy as np

from sumo_scenarios import MapSpec, UserError, load_scenario
from sumo_scenarios.scenario import RASTER_RES

from .collision import car_discs, hits_building, pedestrians_hit
from .crowd import Crowd, CrowdConfig
from .planners import Observation, Planner, Task, make_planner
from .porca import PorcaParams
from .vehicle import CarState, VehicleParams

MIRRORS = ("sumo", "none")
NEAR_RADIUS = 20.0  # m; "pedestrians near the car" in the drive statistics
MIN_COLLISION_SPEED = 1e-3  # m/s; a pedestrian walking into a standing car is not counted (authors' rule)


@dataclass(frozen=True)
class DriveConfig:
    """Everything that defines a drive; with the same values the drive is the same.

    map: a shipped map name, a JSON description path, or a :class:`MapSpec`.  planner: a name from
    ``letsdrive_plugin.planners.PLANNERS``.  mirror: "sumo" (libsumo mirror) or "none".
    Times in s, distances in m.
    """

    map: str | MapSpec = "cross-10"
    planner: str = "nh-porca"
    seed: int = 0
    mirror: str = "sumo"
    max_time: float = 120.0
    goal_tolerance: float = 2.0
    stop_on_collision: bool = False
    sim_dt: float = 0.1
    record: bool = False
    crowd: CrowdConfig = field(default_factory=CrowdConfig)
    porca: PorcaParams = field(default_factory=PorcaParams)
    vehicle: VehicleParams = field(default_factory=VehicleParams)

    def __post_init__(self):
        if self.mirror not in MIRRORS:
            raise UserError(f"mirror must be one of {', '.join(MIRRORS)}, got {self.mirror!r}")
        if not (self.max_time > 0 and self.goal_tolerance > 0 and 0 < self.sim_dt <= 1):
            raise UserError("max_time and goal_tolerance must be positive and sim_dt in (0, 1] s")
        if int(self.seed) != self.seed or self.seed < 0:
            raise UserError(f"seed must be a non-negative integer, got {self.seed!r}")


@dataclass
class Frame:
    """One recorded instant, for rendering: time, car (x, y, yaw, v), pedestrian positions and
    intentions, and whether the car was in collision."""

    t: float
    car: np.ndarray
    ped_pos: np.ndarray
    intention: np.ndarray
    colliding: bool


@dataclass
class DriveResult:
    """The outcome of a drive; :meth:`row` is the JSON line the evaluation stores."""

    map: str
    planner: str
    seed: int
    outcome: str
    success: bool
    collision: bool
    ped_collisions: int
    building_collisions: int
    time: float
    time_to_goal: float | None
    decelerations: int
    decisions: int
    decision_ms_mean: float
    decision_ms_p95: float
    path_length: float
    mean_peds_near: float
    start_arm: int
    goal_arm: int
    frames: list[Frame] = field(default_factory=list, repr=False)

    def row(self) -> dict:
        d = asdict(self)
        d.pop("frames")
        return d


def _choose_start_goal(scenario, rng: np.random.Generator) -> tuple[int, int, np.ndarray]:
    n = len(scenario.spec.arms)
    start = int(rng.integers(n))
    goal = int((start + 1 + rng.integers(n - 1)) % n)
    x, y, yaw = scenario.ego_starts[start]
    # The paper randomises the car's initial direction too: a few degrees either way.
    yaw += math.radians(rng.uniform(-10.0, 10.0))
    return start, goal, np.array([x, y, yaw])


def run_drive(config: DriveConfig, planner: Planner | None = None) -> DriveResult:
    """Run one drive.  ``planner`` overrides ``config.planner`` (its name is still recorded)."""
    scenario = load_scenario(config.map)
    planner = planner or make_planner(config.planner)
    seeds = np.random.SeedSequence(config.seed).spawn(3)
    rng_task, rng_crowd = np.random.default_rng(seeds[0]), np.random.default_rng(seeds[1])
    start_arm, goal_arm, pose = _choose_start_goal(scenario, rng_task)
    veh = config.vehicle
    car = CarState(*pose, v=0.0)
    goal = scenario.ego_goals[goal_arm]
    offsets, radii = veh.discs()
    disc_pos, disc_vel, _ = car_discs(car.x, car.y, car.yaw, car.v, offsets, radii)
    crowd = Crowd(scenario, rng_crowd, config.crowd, config.porca, keep_clear=disc_pos)
    planner.reset(Task(scenario, veh, goal.copy(), scenario.ego_goal_node(goal_arm), int(seeds[2].generate_state(1)[0])))

    mirror = None
    if config.mirror == "sumo":
        from .sumo_bridge import SumoMirror  # libsumo loads only when mirroring

        mirror = SumoMirror(scenario.sumocfg, config.crowd.n_peds, config.seed, veh.front, veh.rear, 2 * veh.half_width)
    try:
        return _loop(config, scenario, planner, car, crowd, goal, mirror, start_arm, goal_arm)
    finally:
        if mirror is not None:
            mirror.close()


def _loop(config, scenario, planner, car, crowd, goal, mirror, start_arm, goal_arm) -> DriveResult:
    veh = config.vehicle
    offsets, radii = veh.discs()
    steps_per_decision = max(1, int(round(planner.decision_period / config.sim_dt)))
    max_steps = int(round(config.max_time / config.sim_dt))
    command = None
    decision_ms: list[float] = []
    near_counts: list[int] = []
    braking = False
    decelerations = ped_hits = building_hits = 0
    was_ped, was_building = False, False
    path_length = 0.0
    frames: list[Frame] = []
    outcome, t = "timeout", 0.0
    for step in range(max_steps):
        t = step * config.sim_dt
        if step % steps_per_decision == 0:
            obs = Observation(t, car.as_array(), crowd.pos.copy(), crowd.vel.copy(), goal.copy())
            t0 = time.perf_counter()
            command = planner.act(obs)
            decision_ms.append((time.perf_counter() - t0) * 1e3)
            brake = command.accel < 0 and car.v > 1e-3
            decelerations += int(brake and not braking)
            braking = brake
            near_counts.append(int(np.sum(np.hypot(*(crowd.pos - car.as_array()[:2]).T) < NEAR_RADIUS)))
        disc_pos, disc_vel, _ = car_discs(car.x, car.y, car.yaw, car.v, offsets, radii)
        crowd.step(config.sim_dt, disc_pos, disc_vel, radii)
        x0, y0 = car.x, car.y
        car.step(command.steer, command.accel, config.sim_dt, veh)
        path_length += math.hypot(car.x - x0, car.y - y0)
        if mirror is not None:
            mirror.push(car.x, car.y, car.yaw, crowd.pos)
        hit_ped = car.v > MIN_COLLISION_SPEED and len(
            pedestrians_hit(car.x, car.y, car.yaw, veh.front, veh.rear, veh.half_width, crowd.pos, config.porca.radius)) > 0
        hit_building = hits_building(car.x, car.y, car.yaw, veh.front, veh.rear, veh.half_width,
                                     scenario.clearance, scenario.half, RASTER_RES)
        ped_hits += int(hit_ped and not was_ped)
        building_hits += int(hit_building and not was_building)
        was_ped, was_building = hit_ped, hit_building
        t = (step + 1) * config.sim_dt
        if config.record:
            frames.append(Frame(t, car.as_array(), crowd.pos.copy(), crowd.intention.copy(), hit_ped or hit_building))
        if (hit_ped or hit_building) and config.stop_on_collision:
            outcome = "collision"
            break
        if math.hypot(car.x - goal[0], car.y - goal[1]) <= config.goal_tolerance:
            outcome = "success"
            break
        if abs(car.x) > scenario.half or abs(car.y) > scenario.half:
            outcome = "left_map"
            break
    # The first decision also loads the planner's compiled code; it is not a planning time.
    ms = np.asarray(decision_ms[1:] or decision_ms)
    return DriveResult(
        map=scenario.name, planner=planner.name, seed=config.seed, outcome=outcome,
        success=outcome == "success", collision=ped_hits + building_hits > 0,
        ped_collisions=ped_hits, building_collisions=building_hits, time=round(t, 6),
        time_to_goal=round(t, 6) if outcome == "success" else None, decelerations=decelerations,
        decisions=len(ms), decision_ms_mean=float(ms.mean()), decision_ms_p95=float(np.percentile(ms, 95)),
        path_length=path_length, mean_peds_near=float(np.mean(near_counts)),
        start_arm=start_arm, goal_arm=goal_arm, frames=frames,
    )

