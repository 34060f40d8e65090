"""One seeded drive: a car, a planner and a PORCA crowd on a map, mirrored into SUMO.

The world advances in ``sim_dt`` steps (0.1 s by default, SUMO's step length too).  The
planner decides every ``planner.decision_period`` seconds, rounded to whole steps; its command
holds in between.  How a drive ends and what counts as a collision is the world's
(:class:`~letsdrive_plugin.sim.world.World`): success, timeout, left_map, or, only with
``stop_on_collision``, collision; otherwise a collision is recorded and the drive goes on.

Decision times exclude the first decision, which also loads compiled code.

Decelerations are braking onsets: decisions whose commanded acceleration is negative while
the car moves, after a decision that did not brake.  Holding a brake counts once, so the
figure does not depend on the planner's decision rate.
"""
from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field, fields

import numpy as np

from sumo_scenarios import MapSpec, Scenario, UserError, load_scenario

from ..physics.porca import PorcaParams
from ..physics.vehicle import VehicleParams
from ..planners import Observation, Planner, make_planner
from .crowd import CrowdConfig
from .world import StepOutcome, World, check_settings

NEAR_RADIUS = 20.0  # m; "pedestrians near the car" in the drive statistics
STILL_SPEED = 0.05  # m/s; slower is standing, for the drive's ``end_still_s``


@dataclass(frozen=True)
class DriveConfig:
    """Everything that defines a drive; with the same values the drive is the same.

    map: a shipped map name, a JSON description path, or a :class:`MapSpec`.  planner: a name from
    ``letsdrive_plugin.planners.PLANNERS``.  mirror: "sumo" (libsumo mirror) or "none".
    Times in s, distances in m.  record: keep every step's :class:`Frame` (for rendering);
    log_decisions: keep every decision's :class:`Decision` (for expert data).  sumo_args: more
    options for the mirror's SUMO, e.g. ``("--fcd-output", "drive.xml")`` to have SUMO write the
    drive in its own formats; they do not change the drive.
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
    log_decisions: bool = False
    sumo_args: tuple[str, ...] = ()
    crowd: CrowdConfig = field(default_factory=CrowdConfig)
    porca: PorcaParams = field(default_factory=PorcaParams)
    vehicle: VehicleParams = field(default_factory=VehicleParams)

    def __post_init__(self):
        check_settings(self.mirror, self.sim_dt, self.max_time, self.goal_tolerance)
        if int(self.seed) != self.seed or self.seed < 0:
            raise UserError(f"seed must be a non-negative integer, got {self.seed!r}")


@dataclass
class Frame:
    """One recorded instant, for rendering: time, car (x, y, yaw, v), pedestrian positions and
    intentions, whether the car was in collision, the command it executes (steer rad, accel
    m/s^2), and — for planners with a belief — each pedestrian's most likely intention and its
    probability at the last decision ((N,), (N,))."""

    t: float
    car: np.ndarray
    ped_pos: np.ndarray
    intention: np.ndarray
    colliding: bool
    believed: tuple[np.ndarray, np.ndarray] | None = None
    command: tuple[float, float] | None = None


@dataclass
class Decision:
    """One decision of the planner: what it saw (``obs``), what it commanded, the path it
    intended from there ((P, 2) m, or None), and the first collision until the next decision
    (``crash_speed``: the car's speed then, m/s; None without one)."""

    obs: Observation
    steer: float
    accel: float
    path: np.ndarray | None
    crash_speed: float | None = None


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
    trials_per_decision: float | None  # search planners: mean trials of their own searches (not the expert's)
    path_length: float
    reverse_m: float  # of path_length, backing out of dead ends (planners with reverse=true)
    manoeuvre_decisions: int  # decisions a manoeuvre out of a dead end took instead of a search
    expert_decisions: int  # a joint planner's decisions the Decoupled expert took (expert_turn)
    safe_stop_decisions: int  # decisions whose acceleration safe_stop lowered
    mean_peds_near: float
    start_arm: int
    goal_arm: int
    turn_deg: float  # from the start arm's heading to the goal arm's (negative: right)
    # Where the drive ended, to tell a timeout's kind without replaying it: m from the goal, s
    # the car had stood (< STILL_SPEED) by then, m to the nearest pedestrian (None: nobody).
    end_goal_m: float
    end_still_s: float
    end_ped_m: float | None
    ped_contacts: list[dict]  # each pedestrian collision's onset, PedestrianContact.row()
    frames: list[Frame] = field(default_factory=list, repr=False)
    log: list[Decision] = field(default_factory=list, repr=False)
    scenario: Scenario | None = field(default=None, repr=False)  # the map driven, for renders and samples

    def row(self) -> dict:
        return {f.name: getattr(self, f.name) for f in fields(self) if f.name not in ("frames", "log", "scenario")}


class DecisionStats:
    """A drive's per-decision bookkeeping: planning times, search trials, braking onsets and
    the pedestrians near the car.  :meth:`summary` gives the row's fields."""

    def __init__(self):
        self.ms: list[float] = []
        self.trials: list[int | None] = []
        self.near: list[int] = []
        self.braking = False
        self.decelerations = 0
        self.backing_out = self.by_expert = self.safe_stops = 0

    def add(self, ms: float, planned: dict, accel: float, speed: float, peds_near: int) -> None:
        """One decision: its time (ms), the planner's :meth:`~letsdrive_plugin.planners.Planner.stats`
        for it (its search's ``trials``; whether a manoeuvre out of a dead end gave the command
        instead of a search, the Decoupled expert's search instead of a joint planner's, or
        ``safe_stop`` lowered the acceleration: ``manoeuvre``, ``expert``, ``safe_stop``), the
        commanded acceleration (m/s^2) at the car's speed (m/s), and the pedestrians within
        ``NEAR_RADIUS``."""
        self.ms.append(ms)
        by_expert = planned.get("expert", False)
        self.backing_out += int(planned.get("manoeuvre", False))
        self.by_expert += int(by_expert)
        self.safe_stops += int(planned.get("safe_stop", False))
        self.trials.append(None if by_expert else planned.get("trials"))  # the expert's 3-action trees are no joint search's
        brake = accel < 0 and speed > 1e-3
        self.decelerations += int(brake and not self.braking)
        self.braking = brake
        self.near.append(peds_near)

    def summary(self) -> dict:
        # The first decision also loads the planner's compiled code; it is not a planning time.
        ms = np.asarray(self.ms[1:] or self.ms or [0.0])
        searched = [t for t in self.trials if t is not None]  # a manoeuvre's decisions search nothing
        return {"decelerations": self.decelerations, "decisions": len(ms), "manoeuvre_decisions": self.backing_out,
                "expert_decisions": self.by_expert, "safe_stop_decisions": self.safe_stops,
                "decision_ms_mean": float(ms.mean()),
                "decision_ms_p95": float(np.percentile(ms, 95)),
                "trials_per_decision": float(np.mean(searched)) if searched else None,
                "mean_peds_near": float(np.mean(self.near)) if self.near else 0.0}


def ped_distances(ped_pos: np.ndarray, car: np.ndarray) -> np.ndarray:
    """(N,) m from the car's rear axle (car: x, y, ...) to each pedestrian (N, 2)."""
    return np.hypot(*(ped_pos - car[:2]).T)


def peds_near(ped_pos: np.ndarray, car: np.ndarray) -> int:
    return int(np.sum(ped_distances(ped_pos, car) < NEAR_RADIUS))


def run_drive(config: DriveConfig, planner: Planner | None = None,
              on_step: Callable[[World, StepOutcome], None] | None = None) -> DriveResult:
    """Run one drive.  ``planner`` overrides ``config.planner`` (its name is still recorded);
    ``on_step`` is called after every world step (a progress display, say)."""
    scenario = load_scenario(config.map)
    planner = planner or make_planner(config.planner)
    world = World(scenario, config.seed, config.crowd, config.porca, config.vehicle, config.mirror, config.sim_dt,
                  config.max_time, config.goal_tolerance, config.stop_on_collision, config.sumo_args)
    try:
        planner.reset(world.task())
        return _loop(config, world, planner, on_step)
    finally:
        world.close()


def _loop(config: DriveConfig, world: World, planner: Planner, on_step) -> DriveResult:
    steps_per_decision = max(1, int(round(planner.decision_period / config.sim_dt)))
    car, crowd = world.car, world.crowd
    stats = DecisionStats()
    frames: list[Frame] = []
    log: list[Decision] = []
    step, outcome, moved_at = 0, None, 0.0
    while outcome is None or not outcome.done:
        if step % steps_per_decision == 0:
            obs = world.observation()
            t0 = time.perf_counter()
            command = planner.act(obs)
            planned = planner.stats()
            stats.add((time.perf_counter() - t0) * 1e3, planned, command.accel, car.v,
                      peds_near(crowd.pos, car.as_array()))
            if config.log_decisions:
                log.append(Decision(obs, command.steer, command.accel, planner.intended_path()))
            believed = planner.believed_intentions() if config.record else None
        outcome = world.advance(command)
        step += 1
        if abs(car.v) >= STILL_SPEED:
            moved_at = world.time
        if on_step is not None:
            on_step(world, outcome)
        if log and outcome.new_collision and log[-1].crash_speed is None:
            log[-1].crash_speed = car.v
        if config.record:
            frames.append(Frame(world.time, car.as_array(), crowd.pos.copy(), crowd.intention.copy(), outcome.contact.any,
                                believed, (command.steer, command.accel)))
    t = round(world.time, 6)
    ped_hits, building_hits = world.pedestrian_collisions, world.building_collisions
    return DriveResult(
        map=world.scenario.name, planner=planner.name, seed=config.seed, outcome=outcome.status,
        success=outcome.status == "success", collision=ped_hits + building_hits > 0,
        ped_collisions=ped_hits, building_collisions=building_hits, time=t,
        time_to_goal=t if outcome.status == "success" else None, **stats.summary(),
        path_length=float(world.path_length), reverse_m=round(world.reverse_length, 6), start_arm=world.start_arm, goal_arm=world.goal_arm,
        turn_deg=round(math.degrees(world.turn), 1),
        end_goal_m=round(world.goal_distance(), 3), end_still_s=round(world.time - moved_at, 6),
        end_ped_m=round(float(ped_distances(crowd.pos, car.as_array()).min()), 3) if len(crowd.pos) else None,
        ped_contacts=[c.row() for c in world.ped_contacts], frames=frames, log=log, scenario=world.scenario,
    )
