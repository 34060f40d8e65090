"""The crowd-driving POMDP of the paper's §IV-A behind the solver's :class:`POMDP` interface.

State: a particle row (:mod:`.layout`): the car (pose, speed, path index) and the N = 20
nearest pedestrians (position, walking speed, intention, mode).  Actions (:mod:`.actions`):
decoupled {Maintain, Accelerate, Decelerate} with steering by pure pursuit along the intended
path (the expert), or joint 15 steering angles x those three.  One step is 0.3 s
(:mod:`.transition`).  Rewards (:mod:`.rewards`): collision crash x (v^2 + base), terminal;
-0.1 per step; -0.1 for Decelerate (and Accelerate, optionally); goal 0, terminal; the joint
planner also pays ``path_weight`` per metre off the intended path.  Bounds and the default
policy: :mod:`.policy`.

The discount is 1 by default, as in the authors' RSS code: with -0.1 per step and a 9-step
tree, gamma = 0.95 leaves almost no difference between driving on and waiting (a step of
progress is worth 0.005, an Accelerate costs 0.1), and the car stalls.  Leaves are valued
with the time penalty of the remaining path at full speed (:func:`.policy.cost_to_go`).
"""
from __future__ import annotations

import numpy as np

from sumo_scenarios import Scenario

from ..despot.model import POMDP
from ..physics.porca import PorcaParams
from ..physics.vehicle import VehicleParams
from .actions import DEC, N_JOINT, N_STEER
from .drive_distance import NO_FIELD, DriveDistance, solved_field
from .goal import goal_gap
from .layout import CAR_X, CAR_Y
from .params import ModelParams, pack
from .policy import braking_bound, detours, rollouts, smart_action
from .rewards import Rewards
from .transition import Context, step_all, step_every_action


class CrowdDrivingPOMDP(POMDP):
    """The driving POMDP on a map; :meth:`set_context` gives it each decision's intended path,
    goal and the pedestrians' walking directions per goal."""

    def __init__(self, scenario: Scenario, vehicle: VehicleParams = VehicleParams(), joint: bool = False,
                 params: ModelParams = ModelParams(), rewards: Rewards = Rewards(), porca: PorcaParams = PorcaParams(),
                 discount: float = 1.0):
        self.scenario, self.vehicle, self.joint, self.params, self.rewards = scenario, vehicle, joint, params, rewards
        self.discount = discount
        self.n_actions = N_JOINT if joint else 3
        self.stop_id = len(scenario.ped_goals)
        self.prm = pack(params, rewards, vehicle, porca.radius, discount)
        self.porca_cfg = porca.as_array()
        self.discs = vehicle.discs()
        self.ctx: Context | None = None
        self._field: tuple[tuple, DriveDistance] | None = None  # the last goal's, so a decision does not look it up again

    def set_context(self, path: np.ndarray, goal: np.ndarray, ped_dirs: np.ndarray,
                    goal_heading: float | None = None) -> None:
        """path (P, 3) intended path; goal (2,); ped_dirs (n_peds, G, 2) unit walking
        directions of each state pedestrian toward each goal; goal_heading: rad, the direction
        the car leaves its goal along (:mod:`.goal`; None: the path's final heading)."""
        sc, p = self.scenario, self.params
        path = np.ascontiguousarray(path, float)
        heading = float(path[-1, 2] if goal_heading is None else goal_heading)
        goal = np.asarray(goal, float)
        field = NO_FIELD if p.leaf_distance == "path" else self.drive_field(goal, heading)
        self.ctx = Context(bool(self.joint), p.motion_model == "porca", int(p.n_peds), int(self.stop_id), path, goal,
                           heading, np.ascontiguousarray(ped_dirs, float), self.prm, self.porca_cfg, *self.discs,
                           sc.obstacles, sc.grid, field)

    def drive_field(self, goal: np.ndarray, goal_heading: float) -> DriveDistance:
        """The forward drive distance to ``goal`` left along ``goal_heading`` (rad) for the
        search's collision box (:mod:`.drive_distance`; solved once per map and goal)."""
        key = (float(goal[0]), float(goal[1]), float(goal_heading))
        if self._field is None or self._field[0] != key:
            p = self.params
            self._field = key, solved_field(self.scenario, goal, goal_heading, p.goal_tolerance, self.vehicle,
                                            (p.wall_front, p.rear, p.half_width))
        return self._field[1]

    @property
    def path(self) -> np.ndarray:
        return self.ctx.path

    @property
    def goal(self) -> np.ndarray:
        return self.ctx.goal

    def step(self, states, action, randoms):
        return step_all(states, int(action), randoms, self.ctx)

    def step_all(self, states, randoms):
        return step_every_action(np.ascontiguousarray(states), randoms, self.n_actions, self.ctx)

    def upper_bound(self, states):
        """Every step until the goal costs at least the time penalty, and the car covers at
        most v_max dt per step: the time penalty of the straight-line distance to the goal
        region at full speed (``upper_bound="zero"``: no reward is positive)."""
        if self.params.upper_bound == "zero":
            return np.zeros(len(states))
        d = goal_gap(states[:, CAR_X], states[:, CAR_Y], self.goal[0], self.goal[1], self.ctx.goal_heading,
                     self.params.goal_tolerance)
        n = np.ceil(d / (self.vehicle.max_speed * self.params.dt))
        if self.discount >= 1.0:
            return self.rewards.time * n
        return self.rewards.time * (1.0 - self.discount ** n) / (1.0 - self.discount)

    def lower_bound(self, states):
        values = np.array([braking_bound(row, self.params.n_peds, self.path, self.ctx.field, self.prm) for row in states])
        return values, (DEC if not self.joint else (N_STEER // 2) * 3 + DEC)

    def detour(self, states: np.ndarray) -> np.ndarray:
        """(K,) what valuing the states' progress along the path misses (<= 0): the longer
        forward drive round the buildings (:func:`.policy.detours`; 0 with leaf_distance="path")."""
        return detours(np.ascontiguousarray(states), self.path, self.ctx.field, self.prm)

    def default_action(self, states, weights):
        return int(smart_action(states[0], self.params.n_peds, self.joint, self.path, self.prm))

    def rollout(self, states, streams, scenarios, depth, horizon):
        first = self.default_action(states, None)
        return float(rollouts(states, streams, scenarios, depth, horizon, first, self.ctx).sum()), first
