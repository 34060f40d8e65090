"""The paper's two POMDP planners, both DESPOT on the crowd-driving POMDP.

- ``decoupled-pomdp`` (the expert the networks imitate): a Hybrid A* path, steering by pure
  pursuit along it, DESPOT over {Maintain, Accelerate, Decelerate}.
- ``joint-pomdp``: DESPOT over the 45 joint steering x acceleration actions, with a reward term
  that keeps the car near the Hybrid A* path.

Both decide at 3 Hz with a 0.3 s CPU budget per search, or a fixed trial count
(``trials``) for drives that replay bit for bit.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, fields, replace

import numpy as np

from ..despot import Despot, DespotConfig, Guidance
from ..driving.actions import acceleration, joint_command
from ..driving.belief import BeliefParams, CrowdBelief
from ..driving.drive_distance import keeps_goal_in_reach
from ..driving.intended_path import IntendedPath
from ..driving.model import CrowdDrivingPOMDP
from ..driving.params import ModelParams, check_distance
from ..driving.rewards import Rewards
from ..driving.safe_stop import CLOSING, MARGIN, safe_acceleration
from ..physics.porca import PorcaParams
from ..physics.pursuit import path_target, pursuit_steer
from .base import Command, Observation, Planner, Task
from .manoeuvre import STOPPED, Manoeuvre

# The authors' RSS search settings, except K (5 there) and a CPU budget that leaves room for
# the belief update inside the 0.3 s decision.
DRIVING_SEARCH = DespotConfig(scenarios=20, depth=9, xi=0.95, pruning=0.0, time=0.27, max_policy_sim_len=5)
# The 45 joint actions make an eager expansion bound ~45 x K new nodes, most of them never
# visited: the joint planners bound them lazily (DespotConfig.lazy).
JOINT_SEARCH = replace(DRIVING_SEARCH, lazy=True)
EXPERT_TURN_REACH = (5.0, 10.0)  # m behind and ahead of the car over which expert_turn measures the path's turn


@dataclass(frozen=True)
class POMDPPlannerConfig:
    """search: the DESPOT settings (``trials`` there makes decisions reproducible).  rate_hz:
    decisions per second.  replan_offset: m off the path that triggers a new Hybrid A*
    search.  motion_model: "porca" or "goal" inside the tree.  upper_bound: the new nodes'
    upper bound, "goal" or "zero", leaf_distance: the progress left at a leaf, "path" or
    "drive", ped_margin: when a pedestrian in the box's margins is a crash, "always" or
    "closing", wall_front: m, the front of the search's box against buildings, and wall_creep:
    m, how near a car inside that margin may still close on the wall
    (:class:`~letsdrive_plugin.driving.params.ModelParams`).
    goal_follow: m from the goal point within which a joint-action planner steers along the
    path and takes only its acceleration from the search (the authors' RSS LeTS-Drive: 10 m;
    0: never).  shield: m; with a joint-action planner, the final action may not lengthen
    the car's forward drive around the buildings to its goal by more than this in one decision
    (:func:`~letsdrive_plugin.driving.drive_distance.keeps_goal_in_reach`) while another
    action does not: braking for a pedestrian at a tight turn, not swerving past the turn into
    a dead end (there is no reverse gear); 0: off.  reverse: a car standing where no forward
    path leads to its goal backs out of the dead end (:mod:`.manoeuvre`), then searches on;
    off (the paper's car, which has no reverse gear) by default.  belief_smoothing: the
    probability each belief update spreads evenly over every pedestrian's intentions and modes,
    in [0, 1] (the authors' 0.05; :class:`~letsdrive_plugin.driving.belief.BeliefParams`).
    expert_turn: degrees; a joint-action planner decides as the Decoupled expert does (pure
    pursuit along the path, DESPOT over the three accelerations, on the same belief and budget)
    wherever its path turns by more than this between ``EXPERT_TURN_REACH`` m behind and ahead
    of the car: in a tight turn (a right turn round a kerb) the joint search swerves past the
    walkers on the inside of the turn and past the turn itself, where the expert brakes on its
    path (BENCHMARKS.md, Table II, "Tight turns"); inf (default): never; LeTS-Drive's default is
    80 (:data:`~.lets_drive.EXPERT_TURN`).  safe_stop: where the command chosen would leave the
    car unable to stop before it touches a pedestrian walking on, it takes the
    strongest gentler acceleration that can, or brakes
    (:mod:`~letsdrive_plugin.driving.safe_stop`); off (the paper's planners) by default,
    LeTS-Drive's default is on.  safe_stop_margin: m the check grows the car's footprint by;
    safe_stop_closing: the share of her speed towards the car's side that the check keeps of a
    walker beside the car, in [0, 1] (1 and a margin of 0.1: 0.3.0's check, every walker
    walking straight on)."""

    search: DespotConfig = DRIVING_SEARCH
    rate_hz: float = 3.0
    replan_offset: float = 3.0
    motion_model: str = "porca"
    upper_bound: str = "goal"
    leaf_distance: str = "path"
    ped_margin: str = "always"
    wall_front: float = ModelParams.wall_front
    wall_creep: float = ModelParams.wall_creep
    goal_follow: float = 0.0
    shield: float = 0.0
    reverse: bool = False
    belief_smoothing: float = BeliefParams.smoothing
    expert_turn: float = math.inf
    safe_stop: bool = False
    safe_stop_margin: float = MARGIN
    safe_stop_closing: float = CLOSING

    def __post_init__(self):
        self.model_params()  # a bad name or value fails here, not mid-drive
        self.belief_params()
        for name in ("goal_follow", "shield", "safe_stop_margin"):
            check_distance(name, getattr(self, name))
        check_distance("expert_turn", self.expert_turn, unit="deg")
        if isinstance(self.safe_stop_closing, bool) or not (isinstance(self.safe_stop_closing, (int, float))
                                                            and 0 <= self.safe_stop_closing <= 1):
            raise ValueError(f"safe_stop_closing must be a share in [0, 1], got {self.safe_stop_closing!r}")
        for name in ("reverse", "safe_stop"):
            if not isinstance(getattr(self, name), bool):
                raise ValueError(f"{name} must be true or false, got {getattr(self, name)!r}")

    def model_params(self, **overrides) -> ModelParams:
        """The crowd-driving model's settings this configuration names."""
        return ModelParams(motion_model=self.motion_model, upper_bound=self.upper_bound,
                           leaf_distance=self.leaf_distance, ped_margin=self.ped_margin, wall_front=self.wall_front,
                           wall_creep=self.wall_creep, **overrides)

    def belief_params(self) -> BeliefParams:
        """The pedestrian belief's settings this configuration names."""
        return BeliefParams(smoothing=self.belief_smoothing)

    @classmethod
    def from_flat(cls, base: DespotConfig = DRIVING_SEARCH, **options) -> "POMDPPlannerConfig":
        """Build from flat options, e.g. ``trials=100, scenarios=5, motion_model="goal"``, the
        search's overriding those of ``base``."""
        search = {k: options.pop(k) for k in list(options) if k in {f.name for f in fields(DespotConfig)}}
        return cls(search=replace(base, **search), **options)


class POMDPPlanner(Planner):
    def __init__(self, joint: bool, config: POMDPPlannerConfig = POMDPPlannerConfig(), rewards: Rewards = Rewards(),
                 porca: PorcaParams = PorcaParams()):
        self.joint = joint
        self.name = "joint-pomdp" if joint else "decoupled-pomdp"
        self.config, self.rewards, self.porca = config, rewards, porca
        self.decision_period = 1.0 / config.rate_hz
        self._stats: dict = {}

    def reset(self, task: Task) -> None:
        super().reset(task)
        c = self.config
        self.params = c.model_params(dt=self.decision_period)
        self.model = CrowdDrivingPOMDP(task.scenario, task.vehicle, self.joint, self.params, self.rewards, self.porca)
        self.solver = Despot(self.model, c.search, self.guidance(task))
        self.belief = CrowdBelief(task.scenario, self.porca, task.vehicle, c.belief_params())
        self.rng = np.random.default_rng(task.seed)
        self.intended = IntendedPath(task.scenario, task.vehicle, task.goal, c.replan_offset, task.path, self.params.lookahead)
        self.manoeuvre: Manoeuvre | None = None
        self._manoeuvre_from = None  # the dead end a manoeuvre was last planned from
        self.expert: tuple[CrowdDrivingPOMDP, Despot] | None = None  # for a joint planner's tight turns
        if self.joint and c.expert_turn < math.inf:
            model = CrowdDrivingPOMDP(task.scenario, task.vehicle, False, self.params, self.rewards, self.porca)
            self.expert = model, Despot(model, replace(DRIVING_SEARCH, time=c.search.time, trials=c.search.trials))

    def guidance(self, task: Task) -> Guidance | None:
        """What guides the search (none: plain DESPOT)."""
        return None

    def observe(self, obs: Observation, path: np.ndarray) -> None:
        """What a decision learns before its search: the belief over the pedestrians."""
        self.belief.update(obs.time, obs.car, obs.ped_pos, obs.ped_vel, obs.ped_ids)

    def act(self, obs: Observation) -> Command:
        car = obs.car
        backing_out = self._update_path(obs)
        path, idx = self.intended.path, self.intended.index
        self.observe(obs, path)
        if backing_out is not None:
            self._stats = {"manoeuvre": True}
            return backing_out
        expert = self.expert is not None and math.degrees(
            self.intended.turn_near(*EXPERT_TURN_REACH)) > self.config.expert_turn
        model, solver = self.expert if expert else (self.model, self.solver)
        row = np.array([car[0], car[1], car[2], car[3], idx], float)
        states, dirs = self.belief.sample(row, self.config.search.scenarios, self.params.n_peds, self.rng, obs.others)
        model.set_context(path, self.task.goal, dirs, self.task.goal_heading)
        result = solver.search(states, self.rng, None if expert else self._shield(car))
        s = result.stats
        self._stats = {"trials": s.trials, "nodes": s.nodes, "overruled": s.overruled, "expert": expert,
                       "unvalued": s.unvalued, "max_depth": s.max_depth,
                       "mean_depth": s.mean_depth,
                       "root_lower": s.root_lower, "root_upper": s.root_upper, "search_s": s.time_total,
                       "model_s": s.time_model, "bounds_s": s.time_bounds, "tree_s": s.time_tree}
        command = self._command(result.action, expert, car, path, idx)
        if not self.config.safe_stop:
            return command
        c = self.config
        accel = safe_acceleration(car, command.steer, command.accel, self.decision_period, obs.pedestrians(),
                                  self.porca.radius, self.task.vehicle, c.safe_stop_margin, c.safe_stop_closing,
                                  obs.others)
        self._stats["safe_stop"] = accel != command.accel
        return Command(command.steer, accel)

    def _command(self, action: int, expert: bool, car: np.ndarray, path: np.ndarray, idx: int) -> Command:
        """The search's ``action`` as the car's command."""
        veh = self.task.vehicle
        if self.joint and not expert:
            steer, accel = joint_command(action, veh)
            if np.hypot(car[0] - self.task.goal[0], car[1] - self.task.goal[1]) >= self.config.goal_follow:
                return Command(steer, accel)
            return Command(self._path_steer(car, path, idx), accel)
        return Command(self._path_steer(car, path, idx), acceleration(action, veh))

    def _update_path(self, obs: Observation) -> Command | None:
        """Follow the intended path to the car; with ``reverse``, where the car stands in a dead
        end, or while it backs out of one, the manoeuvre's command instead (None: the search
        decides)."""
        car = obs.car
        if self.manoeuvre is None:
            self.intended.update(car)
            if not (self.config.reverse and abs(car[3]) < STOPPED and self.intended.stranded(car)):
                return None
            if self.intended.no_path_from is self._manoeuvre_from:  # one try per dead end: none is found again
                return None
            self._manoeuvre_from = self.intended.no_path_from
            self.manoeuvre = Manoeuvre.plan(self.task.scenario, self.task.vehicle, car, self.task.goal,
                                            self.porca.radius)
            if self.manoeuvre is None:
                return None
        command = self.manoeuvre.command(car, obs.agents()[:, :2], self.decision_period)
        if command is None:  # out: on from the manoeuvre's end
            self.manoeuvre = None
            self.intended.update(car)
        return command

    def _shield(self, car: np.ndarray) -> np.ndarray | None:
        """(A,) the actions that keep the goal within reach (``config.shield``), or None."""
        if not (self.joint and self.config.shield > 0):
            return None
        m, veh = self.model, self.task.vehicle
        field = m.drive_field(m.goal, m.ctx.goal_heading)
        commands = np.array([joint_command(a, veh) for a in range(m.n_actions)])
        return keeps_goal_in_reach(field, car, commands, self.decision_period, veh, self.config.shield)

    def _path_steer(self, car: np.ndarray, path: np.ndarray, idx: int) -> float:
        """Pure pursuit along the intended path (the expert's steering)."""
        _, tx, ty = path_target(path, car[0], car[1], idx, self.params.lookahead)
        return float(pursuit_steer(car[0], car[1], car[2], tx, ty, self.task.vehicle.wheelbase,
                                   self.task.vehicle.max_steer))

    def intended_path(self) -> np.ndarray | None:
        return None if self.intended.path is None else self.intended.remaining()

    def believed_intentions(self) -> tuple[np.ndarray, np.ndarray] | None:
        if self.belief.probs is None:
            return None
        marginal = self.belief.probs.sum(axis=2)  # over the modes
        return marginal.argmax(axis=1), marginal.max(axis=1)

    def stats(self) -> dict:
        return dict(self._stats)


def decoupled(**options) -> POMDPPlanner:
    return POMDPPlanner(False, POMDPPlannerConfig.from_flat(**options))


def joint(**options) -> POMDPPlanner:
    return POMDPPlanner(True, POMDPPlannerConfig.from_flat(JOINT_SEARCH, **options))
