"""Belief over the pedestrians' hidden intentions (goal or stop) and modes (attentive or
distracted), updated by Bayes' rule from each observed displacement (authors' RSS tracker,
``authors-code-facts.md`` §2.7), and the K scenarios DESPOT plans with.

Likelihood of a displacement d over one decision for goal g, mode m:
[N(angle(d, e); 0, sigma_angle) + floor] x [N(|d| - |e|; 0, sigma_dist) + floor], where the
expected displacement e is straight toward g at the pedestrian's speed (distracted) or the
PORCA step toward g with the car and the others present (attentive); "stop" has likelihood
``stop_likelihood`` if the pedestrian moved less than ``stop_move``, else 0.  A constant
``smoothing / (2 (G + 1))`` keeps the belief from collapsing.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from sumo_scenarios import Scenario
from sumo_scenarios.visibility import route_target

from ..physics.collision import car_discs
from ..physics.porca import PorcaParams, pedestrian_responses
from ..physics.vehicle import VehicleParams
from .layout import (
    ATTENTIVE,
    CAR_COLS,
    DISTRACTED,
    PED_INTENTION,
    PED_MODE,
    PED_SPEED,
    PED_X,
    PED_Y,
    empty_states,
    ped_base,
)


@dataclass(frozen=True)
class BeliefParams:
    """Angles in rad, distances in m, speeds in m/s."""

    sigma_angle: float = math.radians(45.0)
    sigma_dist: float = 0.1
    floor: float = 0.001
    stop_likelihood: float = 0.4
    stop_move: float = 0.02
    smoothing: float = 0.05
    speed_gain: float = 0.9
    respawn_jump: float = 2.0
    min_walking_speed: float = 0.5
    range: float = 50.0

    def __post_init__(self):
        b = self.smoothing
        if isinstance(b, bool) or not isinstance(b, (int, float)) or not 0 <= b <= 1:
            raise ValueError(f"belief_smoothing must be a probability in [0, 1], got {b!r}")


@njit(cache=True)
def _walking_directions(pos, goal_nodes, grid, roadmap, min_clear):
    """(N, G, 2) unit vectors from each pedestrian toward each goal along the roadmap."""
    out = np.zeros((pos.shape[0], goal_nodes.shape[0], 2))
    for i in range(pos.shape[0]):
        for g in range(goal_nodes.shape[0]):
            tx, ty = route_target(grid, roadmap, pos[i, 0], pos[i, 1], goal_nodes[g], min_clear)
            dx, dy = tx - pos[i, 0], ty - pos[i, 1]
            d = math.hypot(dx, dy)
            if d > 1e-9:
                out[i, g, 0], out[i, g, 1] = dx / d, dy / d
    return out


def _normal_pdf(x, sigma: float):
    return np.exp(-0.5 * (np.asarray(x) / sigma) ** 2) / (sigma * math.sqrt(2 * math.pi))


class CrowdBelief:
    """probs: (N, G + 1, 2) joint probabilities of (intention, mode) per world pedestrian,
    modes indexed as in :mod:`.layout` (ATTENTIVE, DISTRACTED)."""

    def __init__(self, scenario: Scenario, porca: PorcaParams = PorcaParams(), vehicle: VehicleParams = VehicleParams(),
                 params: BeliefParams = BeliefParams()):
        self.scenario, self.porca, self.vehicle, self.params = scenario, porca, vehicle, params
        self.cfg = porca.as_array()
        self.goal_nodes = np.array([scenario.goal_node(g) for g in range(len(scenario.ped_goals))], np.int64)
        self.n_int = scenario.n_intentions
        self.probs = None

    def directions(self, pos: np.ndarray) -> np.ndarray:
        sc = self.scenario
        return _walking_directions(pos, self.goal_nodes, sc.grid, sc.roadmap, self.porca.radius + 0.1)

    def _reset(self, idx) -> None:
        self.probs[idx] = 1.0 / (2 * self.n_int)

    def _follow(self, ids: np.ndarray, ped_pos: np.ndarray, ped_vel: np.ndarray) -> np.ndarray:
        """Re-order the belief to this observation's pedestrian ``ids``: those seen before keep
        theirs, newcomers start uniform and are not updated until seen twice (returned mask)."""
        if np.array_equal(ids, self.ids):
            return np.zeros(len(ids), bool)
        where = {k: i for i, k in enumerate(self.ids.tolist())}
        old = np.array([where.get(k, -1) for k in ids.tolist()], np.int64)
        fresh = old < 0
        t0, car0, pos0, vel0 = self.prev
        probs = np.full((len(ids), self.n_int, 2), 1.0 / (2 * self.n_int))
        speed = np.full(len(ids), self.porca.pref_speed)
        prev_pos, prev_vel = ped_pos.copy(), ped_vel.copy()
        kept = np.flatnonzero(~fresh)
        probs[kept], speed[kept] = self.probs[old[kept]], self.speed[old[kept]]
        prev_pos[kept], prev_vel[kept] = pos0[old[kept]], vel0[old[kept]]
        self.ids, self.probs, self.speed, self.prev = ids, probs, speed, (t0, car0, prev_pos, prev_vel)
        return fresh

    def update(self, time: float, car: np.ndarray, ped_pos: np.ndarray, ped_vel: np.ndarray,
               ids: np.ndarray | None = None) -> None:
        """Fold in the pedestrians' positions (N, 2) at ``time``; ``car`` is (x, y, yaw, v).
        ``ids`` (N,) name the pedestrians (default: their order), so that pedestrians who enter
        or leave the view do not disturb anyone else's belief."""
        p = self.params
        ids = np.arange(len(ped_pos)) if ids is None else np.asarray(ids)
        if self.probs is None:
            self.ids = ids
            self.probs = np.full((len(ped_pos), self.n_int, 2), 1.0 / (2 * self.n_int))
            self.speed = np.full(len(ped_pos), self.porca.pref_speed)
            self.prev = (time, car.copy(), ped_pos.copy(), ped_vel.copy())
            return
        if time - self.prev[0] <= 0:
            return
        fresh = self._follow(ids, ped_pos, ped_vel)
        t0, car0, pos0, vel0 = self.prev
        dt = time - t0
        disp = ped_pos - pos0
        moved = np.hypot(disp[:, 0], disp[:, 1])
        jumped = moved > p.respawn_jump
        self._reset(jumped)
        self.speed = np.where(jumped, self.porca.pref_speed, (1 - p.speed_gain) * self.speed + p.speed_gain * moved / dt)
        jumped |= fresh
        near = np.flatnonzero(~jumped & (np.hypot(*(pos0 - car0[:2]).T) < p.range))
        dirs = self.directions(pos0[near])
        disc_pos, disc_vel, disc_r = car_discs(*car0, *self.vehicle.discs())
        patience = np.ones(len(pos0))
        walk = self.porca.pref_speed
        for row, i in enumerate(near):
            prefs = dirs[row] * walk
            attentive = pedestrian_responses(i, prefs, pos0, vel0, patience, len(pos0), disc_pos, disc_vel, disc_r,
                                             self.scenario.obstacles, self.cfg, dt) * dt
            lik = np.empty((self.n_int, 2))
            for m, expected in ((ATTENTIVE, attentive), (DISTRACTED, prefs * dt)):
                e_len = np.hypot(expected[:, 0], expected[:, 1])
                ang = np.arctan2(disp[i, 1], disp[i, 0]) - np.arctan2(expected[:, 1], expected[:, 0])
                ang = np.abs((ang + np.pi) % (2 * np.pi) - np.pi) if moved[i] > 1e-6 else np.pi
                lik[:-1, m] = (_normal_pdf(ang, p.sigma_angle) + p.floor) * (_normal_pdf(moved[i] - e_len, p.sigma_dist) + p.floor)
            lik[-1, :] = p.stop_likelihood if moved[i] < p.stop_move else 0.0
            post = self.probs[i] * lik + p.smoothing / (2 * self.n_int)
            self.probs[i] = post / post.sum()
        self.prev = (time, car.copy(), ped_pos.copy(), ped_vel.copy())

    def sample(self, car_row: np.ndarray, k: int, n_slots: int, rng: np.random.Generator,
               others: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        """K scenarios (k, 5 + 5 n_slots) around the car row (x, y, yaw, v, path index): the
        ``n_slots`` nearest agents, pedestrians with intentions and modes drawn from the belief;
        and their walking directions (n_slots, G, 2).  ``others`` (M, 4): x, y, vx, vy (m, m/s)
        of agents nobody tracks (other vehicles' outline points, stop lines), which compete for
        the slots by distance and move on at constant velocity (distracted, any goal) or stand
        (the stop intention) in every scenario."""
        _, _, pos, _ = self.prev
        others = np.zeros((0, 4)) if others is None else np.asarray(others, float).reshape(-1, 4)
        everyone = np.vstack([pos, others[:, :2]])
        dist = np.hypot(*(everyone - car_row[:2]).T)
        order = [i for i in np.argsort(dist, kind="stable") if dist[i] < self.params.range][:n_slots]
        states = empty_states(k, n_slots)
        states[:, :CAR_COLS] = car_row
        dirs = np.zeros((n_slots, len(self.goal_nodes), 2))
        peds = [(j, i) for j, i in enumerate(order) if i < len(pos)]
        if peds:
            dirs[[j for j, _ in peds]] = self.directions(pos[[i for _, i in peds]])
        for j, i in enumerate(order):
            b = ped_base(j)
            if i >= len(pos):  # an untracked agent
                x, y, vx, vy = others[i - len(pos)]
                speed = math.hypot(vx, vy)
                states[:, b + PED_X], states[:, b + PED_Y], states[:, b + PED_SPEED] = x, y, speed
                states[:, b + PED_INTENTION] = 0 if speed > 0.1 else self.n_int - 1
                states[:, b + PED_MODE] = DISTRACTED
                if speed > 0.1:
                    dirs[j] = (vx / speed, vy / speed)
                continue
            flat = self.probs[i].ravel()
            draws = rng.choice(len(flat), size=k, p=flat / flat.sum())
            states[:, b + PED_X], states[:, b + PED_Y] = pos[i]
            states[:, b + PED_SPEED] = max(self.speed[i], self.params.min_walking_speed)
            states[:, b + PED_INTENTION] = draws // 2  # probs are (intention, mode) pairs, flattened
            states[:, b + PED_MODE] = draws % 2
        return states, dirs
