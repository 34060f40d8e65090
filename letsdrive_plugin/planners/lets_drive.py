"""LeTS-Drive (paper §IV): the joint-action DESPOT guided by the learned policy and value nets,
and LeTS-Drive-Imitation, the policy net alone.

- ``lets-drive``: the joint planner's model and reward (45 actions); every expansion's new belief
  nodes are drawn as history images (each node's first scenario, its ancestors' states of that
  scenario, then the real history before the search) and go through the nets in one batch, with
  the car's speed in each node for nets that take it; the
  policy is the PUCT prior (c = 2, the RSS code's form with scenario-weighted counts) and the
  value (x 10) each new node's lower bound and default value, with the prior's best action as
  its default move (eq. 6); the root action is the best lower bound plus the RSS code's visit
  tie-break 0.5 sqrt(N_a / N).  The RSS code also steers along the path within 10 m of the goal
  (``goal_follow=10``, any joint planner; off by default until measured).  ``prior=False`` /
  ``value=False`` switch either part off;
  ``value_depth=d`` gives the value only to nodes at depth >= d and the default policy's
  rollouts to those above (the authors' later code queries it at the depth-5 frontier only).
  With ``leaf_distance="drive"`` (any joint planner) each learned value also pays the model's
  detour, the longer forward drive round the buildings that progress along the path misses.
  ``value_off_path=m`` leaves a node whose car is more than m metres from its path point to the
  rollouts too: the expert's drives, the value net's labels, kept within 0.3 m of their path,
  and a car past a turn or out round a pedestrian is in states no label valued (default: no
  limit).  ``value_min_speed=v`` leaves a node whose car moves slower than v m/s to the rollouts:
  the net's values at a standstill were the expert's short waits (off by 20 on LeTS-Drive's own
  standing states), and a search that trusts them stands until the timeout (default 0: every
  node).
  The default is d = 2 (the root and its children roll out), not the paper's 0 (every new
  node): the value net learned from collision-free drives cannot see a crash a step ahead,
  and on both map sets the search with rollouts near the root collides far less
  (BENCHMARKS.md, Tables I and II).
  In a tight turn (the path turning by more than ``EXPERT_TURN`` = 80 degrees within 15 m of
  the car: every right turn round a kerb on our maps, no left turn) the Decoupled expert
  decides (``expert_turn``, :class:`~.pomdp.POMDPPlannerConfig`; ``expert_turn=inf`` for the
  search alone): there the joint search swerved past the turn and stood boxed in at the
  corner, and the expert arrives (BENCHMARKS.md, Table II, "Tight turns").
  Its command then passes the check of :mod:`~letsdrive_plugin.driving.safe_stop`
  (``safe_stop``, :class:`~.pomdp.POMDPPlannerConfig`; ``safe_stop=false`` for the paper's
  planner): where it would leave the car unable to stop before a walker walking on (one beside
  the car yielding half of her approach to its side), the car accelerates less or brakes.  Over
  600 drives: 4 collision drives where 0.2.0's planner has 19, at 1.02-1.03x its time
  (BENCHMARKS.md, "Walkers the scenarios miss" and "Walkers who yield").
- ``lets-drive-imitation``: at 3 Hz, the policy net's most likely steering bin (its centre
  angle) and acceleration, on the same Hybrid A* path input.

Both take ``checkpoint`` (a folder from ``letsdrive train``; default: the one shipped with the
package).  The nets run in ONNX Runtime on one thread (:mod:`letsdrive_plugin.nets.runtime`): a
planner process serves its own search.  The guided search is lazy (``DespotConfig.lazy``): a
node's images go through the nets when a trial first takes the action leading to it, so a
batch is the handful of observation branches of one action rather than all 45 actions'.
"""
from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import replace

import numpy as np

from ..despot.tree import BLOCK, PARENT, Q_PARENT, START
from ..driving.actions import ACC, CUR, DEC, acceleration
from ..driving.layout import CAR_PATH_INDEX, CAR_V, CAR_X, CAR_Y, state_history
from ..driving.params import check_distance
from ..features.raster import History, HistoryRaster
from ..nets.heads import STEER_BINS, VALUE_SCALE, joint_prior
from ..nets.runtime import NetRunner, checkpoint_layout, load_runner
from .base import Command, Observation, Planner, Task
from .pomdp import JOINT_SEARCH, POMDPPlanner, POMDPPlannerConfig

GUIDED_SEARCH = replace(JOINT_SEARCH, puct=2.0, puct_form="numerator", visit_bonus=0.5)
VALUE_DEPTH = 2  # the shallowest depth whose new nodes take the value net's bound (module docstring)
EXPERT_TURN = 80.0  # deg: the path's turn near the car beyond which the Decoupled expert decides (module docstring)


class NetGuidance:
    """The nets as the solver's :class:`~letsdrive_plugin.despot.Guidance`: one forward pass
    per expansion, over all of its new nodes (``calls`` counts them).  ``detour`` (states (n, D)
    -> (n,)) adds to each node's learned value what valuing progress along the path misses
    (:meth:`~letsdrive_plugin.driving.model.CrowdDrivingPOMDP.detour`): the value net learned
    from an expert that kept to its path and has never seen a turn overshot.  Nodes whose car
    is more than ``value_off_path`` m from its path point, or moves slower than
    ``value_min_speed`` m/s, get no learned value (NaN), so the solver rolls them out."""

    def __init__(self, net: NetRunner, raster: HistoryRaster, n_peds: int, prior: bool = True, value: bool = True,
                 value_depth: int = VALUE_DEPTH, detour: Callable[[np.ndarray], np.ndarray] | None = None,
                 value_off_path: float = math.inf, value_min_speed: float = 0.0):
        self.net, self.raster, self.n_peds, self.detour = net, raster, n_peds, detour
        self.use_prior, self.use_value, self.value_depth = prior, value, value_depth
        self.value_off_path, self.value_min_speed = value_off_path, value_min_speed
        self.calls = 0
        self.raster_s = self.nets_s = 0.0  # wall seconds drawing images / in the nets since set_context
        self._last = None

    def set_context(self, cars: np.ndarray, peds: np.ndarray, path: np.ndarray) -> None:
        """The real history before the search, newest first (cars (T, 3), peds (T, M, 2)), and
        the intended path (P, >=2) the nodes' path indices point into."""
        self.cars, self.peds, self.path = cars, peds, np.ascontiguousarray(path[:, :2])
        self.raster_s = self.nets_s = 0.0

    def images(self, nodes) -> tuple[np.ndarray, np.ndarray]:
        """(n, 9, 32, 32) history images of the nodes and their first scenarios' states (n, D):
        each node's first scenario, at the node and its ancestors (the nodes of one call mostly
        share them), then the real history."""
        tree, frames = nodes[0].tree, self.raster.layout.frames
        bi, qi = tree.bi, tree.qi
        index = np.array([b.index for b in nodes])
        scenario = np.array([tree.blocks[bi[i, BLOCK]][1][bi[i, START]] for i in index])
        rows = np.empty((len(index), frames, tree.blocks[0][0].shape[1]))
        depth = np.zeros(len(index), np.int64)  # frames the tree gives each node
        at = index.copy()
        for t in range(frames):
            alive = at >= 0
            if not alive.any():
                break
            for node in np.unique(at[alive]):
                mine = at == node
                states, scenarios = tree.particles(int(node))
                where = np.empty(max(scenarios.max(), scenario.max()) + 1, np.int64)
                where[scenarios] = np.arange(len(scenarios))
                rows[mine, t] = states[where[scenario[mine]]]
            depth[alive] += 1
            q = bi[at, PARENT]
            at = np.where(alive & (q >= 0), qi[np.maximum(q, 0), Q_PARENT], -1)
        width = max(self.n_peds, self.peds.shape[1])
        cars = np.empty((len(index), frames, 3))
        peds = np.full((len(index), frames, width, 2), np.inf)
        for k in np.unique(depth):
            mine = depth == k
            c, p = state_history(rows[mine, :k].reshape(-1, rows.shape[2]), self.n_peds)
            cars[mine, :k] = c.reshape(-1, k, 3)
            peds[mine, :k, :self.n_peds] = p.reshape(-1, k, self.n_peds, 2)
            older = np.minimum(np.arange(1, frames - k + 1), len(self.cars) - 1)  # the real frames before the root
            cars[mine, k:] = self.cars[older]
            peds[mine, k:, :self.peds.shape[1]] = self.peds[older]
        starts = rows[:, 0, CAR_PATH_INDEX].astype(np.int64)
        return self.raster.images(cars, peds, self.path, starts), rows[:, 0]

    def _outputs(self, nodes) -> tuple[np.ndarray, np.ndarray]:
        # The solver asks for the value, then the prior, of the same new nodes: one pass serves both.
        key = (nodes[0].tree, nodes[0].index, len(nodes))
        if self._last is None or self._last[0][0] is not key[0] or self._last[0][1:] != key[1:]:
            t0 = time.perf_counter()
            images, states = self.images(nodes)
            t1 = time.perf_counter()
            steer, accel, value = self.net(images, states[:, CAR_V])
            self.raster_s += t1 - t0
            self.nets_s += time.perf_counter() - t1
            value = value.astype(float) * VALUE_SCALE
            if self.detour is not None:
                value = value + self.detour(states)
            if self.use_value and self.value_off_path < math.inf:
                near = self.path[states[:, CAR_PATH_INDEX].astype(np.int64)]
                off = np.hypot(states[:, CAR_X] - near[:, 0], states[:, CAR_Y] - near[:, 1]) > self.value_off_path
                value[off] = np.nan  # the expert's drives kept within 0.3 m of their path: no label out here
            if self.use_value and self.value_min_speed > 0:
                value[states[:, CAR_V] < self.value_min_speed] = np.nan  # its waits were the expert's short ones
            self._last = (key, joint_prior(steer, accel), value)
            self.calls += 1
        return self._last[1], self._last[2]

    def prior(self, nodes):
        return self._outputs(nodes)[0] if self.use_prior else None

    def value(self, nodes):
        if not self.use_value or nodes[0].depth < self.value_depth:  # one expansion's nodes share a depth
            return None
        prior, value = self._outputs(nodes)
        return value, prior.argmax(axis=1)


class LetsDrive(POMDPPlanner):
    """The guided joint-action planner; ``prior`` / ``value`` switch the nets' parts and
    ``value_depth`` is the shallowest depth whose new nodes take the value net's bound."""

    def __init__(self, config: POMDPPlannerConfig, checkpoint: str | None = None, prior: bool = True,
                 value: bool = True, value_depth: int = VALUE_DEPTH, value_off_path: float = math.inf,
                 value_min_speed: float = 0.0):
        super().__init__(True, config)
        if int(value_depth) != value_depth or value_depth < 0:
            raise ValueError(f"value_depth must be a non-negative integer, got {value_depth!r}")
        check_distance("value_off_path", value_off_path)
        check_distance("value_min_speed", value_min_speed, unit="m/s")
        self.net, self.manifest = load_runner(checkpoint)
        self.layout = checkpoint_layout(self.manifest)  # the images the nets were trained on
        self.use_prior, self.use_value, self.value_depth = prior, value, int(value_depth)
        self.value_off_path, self.value_min_speed = float(value_off_path), float(value_min_speed)

    def guidance(self, task: Task) -> NetGuidance:
        self.history = History(self.layout.frames)
        self.nets = NetGuidance(self.net, HistoryRaster(task.scenario, self.layout, task.vehicle), self.params.n_peds,
                                self.use_prior, self.use_value, self.value_depth, self.model.detour,
                                self.value_off_path, self.value_min_speed)
        return self.nets

    def observe(self, obs: Observation, path: np.ndarray) -> None:
        super().observe(obs, path)
        self.history.push(obs.car, obs.ped_pos)
        self.nets.set_context(*self.history.arrays(), path)

    def stats(self) -> dict:
        """The search's statistics; its bounds' time splits into ``raster_s`` (history images)
        and ``nets_s`` (the forward passes)."""
        return {**super().stats(), "raster_s": self.nets.raster_s, "nets_s": self.nets.nets_s}


class LetsDriveImitation(Planner):
    """The policy net alone: its most likely steering bin and acceleration, at 3 Hz."""

    name = "lets-drive-imitation"

    def __init__(self, checkpoint: str | None = None, rate_hz: float = 3.0):
        self.net, self.manifest = load_runner(checkpoint)
        self.layout = checkpoint_layout(self.manifest)  # the images the net was trained on
        self.decision_period = 1.0 / rate_hz

    def reset(self, task: Task) -> None:
        from ..driving.intended_path import IntendedPath

        super().reset(task)
        self.raster = HistoryRaster(task.scenario, self.layout, task.vehicle)
        self.history = History(self.layout.frames)
        self.intended = IntendedPath(task.scenario, task.vehicle, task.goal, reference=task.path)

    def act(self, obs: Observation) -> Command:
        self.history.push(obs.car, obs.ped_pos)
        self.intended.update(obs.car)
        image = self.raster.image(*self.history.arrays(), self.intended.remaining())
        steer, accel, _ = self.net(image[None], np.array([obs.car[3]]))
        veh = self.task.vehicle
        k = int(steer.argmax())
        angle = ((k + 0.5) / STEER_BINS * 2.0 - 1.0) * veh.max_steer
        acc_id = (CUR, ACC, DEC)[int(accel.argmax())]
        return Command(float(angle), acceleration(acc_id, veh))

    def intended_path(self) -> np.ndarray | None:
        return self.intended.remaining()


def lets_drive(checkpoint: str | None = None, prior: bool = True, value: bool = True, value_depth: int = VALUE_DEPTH,
               value_off_path: float = math.inf, value_min_speed: float = 0.0, expert_turn: float = EXPERT_TURN,
               safe_stop: bool = True, **options) -> LetsDrive:
    config = POMDPPlannerConfig.from_flat(GUIDED_SEARCH, expert_turn=expert_turn, safe_stop=safe_stop, **options)
    planner = LetsDrive(config, checkpoint, prior, value, value_depth, value_off_path, value_min_speed)
    planner.name = "lets-drive" if prior and value else ("lets-drive-prior" if prior else "lets-drive-value")
    return planner


def prior_only(**options) -> LetsDrive:
    """The ablation with the policy prior and without the value net."""
    return lets_drive(value=False, **options)


def value_only(**options) -> LetsDrive:
    """The ablation with the value net and without the policy prior."""
    return lets_drive(prior=False, **options)


def imitation(checkpoint: str | None = None, **options) -> LetsDriveImitation:
    return LetsDriveImitation(checkpoint, **options)
