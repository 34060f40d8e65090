"""The simulated crowd: pedestrians with hidden intentions, moved by PORCA.

Each pedestrian holds an intention: one of the map's goals (``0 .. G-1``) or "stop"
(``G``).  Walkers head for their goal along the roadmap; on reaching it (or leaving the map)
a pedestrian either takes a new intention or respawns elsewhere on the road, so the crowd
keeps its density.  Stoppers stand for a random time, then take a walking goal.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, fields

import numpy as np
from numba import njit

from sumo_scenarios import Scenario, UserError
from sumo_scenarios.visibility import route_target

from ..physics.porca import PorcaParams, crowd_step
from ..settings import parse_settings


@dataclass(frozen=True)
class CrowdConfig:
    """How the crowd is populated.

    n_peds: pedestrians on the map.  The default 30 keeps well over 20 within 20 m of the car
        (all within the 50 m the POMDP's 20-nearest selection looks at), at a density where the
        decoupled expert drives like the paper's (time-to-goal ~30-45 s); 60 is a dense crowd
        (about 21 within 10 m of the car).  goal_reach: m.  stop_time: (min, max) s a
        stopper stands.  respawn_prob: chance that a pedestrian who reached its goal respawns
        elsewhere instead of walking on.  spawn_clearance: m kept free around the car's
        start.  reroute_period: s between roadmap look-ups.  walk_round_car: walkers within
        ``ROUND_CAR_NEAR`` m of a car slower than ``ROUND_CAR_SPEED`` whose way leads into it
        walk round it at full speed; off, PORCA alone keeps them off the car, and one whose goal
        lies straight across a standing car slides along its side to a corner and stays there
        (PORCA's local minimum: only the part of her preferred velocity along the car is left).
    """

    n_peds: int = 30
    goal_reach: float = 1.0
    stop_time: tuple[float, float] = (5.0, 20.0)
    respawn_prob: float = 0.5
    spawn_clearance: float = 4.0
    reroute_period: float = 0.5
    walk_round_car: bool = False

    def __post_init__(self):
        if not 0 <= self.n_peds <= 2000:
            raise ValueError(f"CrowdConfig.n_peds must be in [0, 2000], got {self.n_peds}")
        if not 0 <= self.respawn_prob <= 1:
            raise ValueError("CrowdConfig.respawn_prob must be in [0, 1]")
        if not 0 <= self.stop_time[0] <= self.stop_time[1]:
            raise ValueError("CrowdConfig.stop_time must be (min, max) with 0 <= min <= max")
        if not isinstance(self.walk_round_car, bool):
            raise ValueError(f"CrowdConfig.walk_round_car must be true or false, got {self.walk_round_car!r}")


def crowd_settings(spec: str | None) -> dict:
    """``--crowd NAME=VALUE,...`` as {field: value}, any field of :class:`CrowdConfig` but its
    size (``--peds``), names and values checked ({} for None)."""
    settings = {} if spec is None else parse_settings(spec, "--crowd")
    known = {f.name for f in fields(CrowdConfig)} - {"n_peds", "stop_time"}
    if settings.keys() - known:
        raise UserError(f"--crowd {', '.join(sorted(settings.keys() - known))}: not a crowd setting; "
                        f"known: {', '.join(sorted(known))} (the crowd's size is --peds)")
    try:
        CrowdConfig(**settings)
    except (TypeError, ValueError) as exc:
        raise UserError(f"--crowd: {exc}") from None
    return settings


def crowd_config(n_peds: int | None = None, spec: str | None = None) -> CrowdConfig:
    """The crowd of ``--peds N`` (None: the default) and ``--crowd NAME=VALUE,...``
    (:func:`crowd_settings`, e.g. ``walk_round_car=true``)."""
    settings = crowd_settings(spec)
    try:
        return CrowdConfig(**({} if n_peds is None else {"n_peds": n_peds}), **settings)
    except ValueError as exc:
        raise UserError(str(exc)) from None


@njit(cache=True)
def preferred_velocities(pos, targets, walking, speed, dt, pref):
    """pref[i] = speed * unit(targets[i] - pos[i]) for walkers, 0 for the others (in place);
    slower where the target is less than one ``dt`` s step away, so nobody overshoots it."""
    for i in range(pos.shape[0]):
        dx, dy = targets[i, 0] - pos[i, 0], targets[i, 1] - pos[i, 1]
        d = math.sqrt(dx * dx + dy * dy)
        if walking[i] and d > 1e-6:
            s = min(speed, d / dt)
            pref[i, 0], pref[i, 1] = s * dx / d, s * dy / d
        else:
            pref[i, 0], pref[i, 1] = 0.0, 0.0


ROUND_CAR_NEAR = 1.0  # m from the car's PORCA discs (plus the walker's radius) where a walker starts round it
ROUND_CAR_SPEED = 0.5  # m/s: a car slower than this is walked round; a faster one is left to PORCA
ROUND_CAR_TURN = 2.0  # s a walker going round the car may make under a quarter of her speed before she turns back


@njit(cache=True)
def walk_round_car(pos, vel, pref, disc_pos, disc_r, ped_radius, dt, sense, held):
    """Turn the preferred velocity of each walker near the car and heading into it along the
    car's outline, at her preferred speed (in place).

    The car is the capsule over its discs' centres (C, 2), inflated by the largest disc radius
    and ``ped_radius``.  ``sense`` (N,) holds each walker's way round (+1 anticlockwise, -1
    clockwise, 0 not going round): chosen when she meets the car, by the side her preferred
    velocity already leans to, and kept until her way is clear, so she does not dither.  A
    car parked against a wall leaves one way round shut: ``held`` (N,) counts the s she has
    made no headway, and after ``ROUND_CAR_TURN`` s she takes the other way.
    """
    ax, ay = disc_pos[0, 0], disc_pos[0, 1]
    bx, by = disc_pos[-1, 0] - ax, disc_pos[-1, 1] - ay
    length_sq = max(bx * bx + by * by, 1e-12)
    reach = disc_r.max() + ped_radius
    for i in range(pos.shape[0]):
        px, py = pref[i, 0], pref[i, 1]
        speed = math.sqrt(px * px + py * py)
        t = min(max(((pos[i, 0] - ax) * bx + (pos[i, 1] - ay) * by) / length_sq, 0.0), 1.0)
        nx, ny = pos[i, 0] - ax - t * bx, pos[i, 1] - ay - t * by
        d = math.sqrt(nx * nx + ny * ny)
        if speed < 1e-9 or d < 1e-9 or d > reach + ROUND_CAR_NEAR or px * nx + py * ny >= 0.0:
            sense[i], held[i] = 0, 0.0
            continue
        nx, ny = nx / d, ny / d
        if sense[i] == 0:
            sense[i] = 1 if px * -ny + py * nx >= 0.0 else -1
        elif sense[i] * (vel[i, 1] * nx - vel[i, 0] * ny) < 0.25 * speed:
            held[i] += dt
            if held[i] >= ROUND_CAR_TURN:
                sense[i], held[i] = -sense[i], 0.0
        else:
            held[i] = 0.0
        pref[i, 0], pref[i, 1] = -sense[i] * ny * speed, sense[i] * nx * speed


@njit(cache=True)
def _route_all(grid, roadmap, pos, nodes, min_clear, targets):
    for i in range(pos.shape[0]):
        if nodes[i] >= 0:
            targets[i, 0], targets[i, 1] = route_target(grid, roadmap, pos[i, 0], pos[i, 1], nodes[i], min_clear)


class Crowd:
    """State of all pedestrians (arrays of length N) and their PORCA step.

    pos, vel: (N, 2) m and m/s.  intention: (N,) goal index, or ``scenario.n_intentions - 1``
    for stop.  The car is passed to :meth:`step` as its PORCA discs.
    """

    def __init__(self, scenario: Scenario, rng: np.random.Generator, config: CrowdConfig = CrowdConfig(),
                 params: PorcaParams = PorcaParams(), keep_clear: np.ndarray | None = None):
        self.scenario = scenario
        self.config = config
        self.params = params
        self.cfg = params.as_array()
        self.rng = rng
        n = config.n_peds
        self.stop = scenario.n_intentions - 1
        self.pos = np.full((n, 2), np.inf)  # unspawned pedestrians block nothing
        self.vel = np.zeros((n, 2))
        self.pref = np.zeros((n, 2))
        self.targets = np.zeros((n, 2))
        self.patience = np.ones(n)
        self.intention = np.zeros(n, np.int64)
        self.stop_until = np.zeros(n)
        self.round_sense = np.zeros(n, np.int64)
        self.round_held = np.zeros(n)
        self.time = 0.0
        self._next_route = 0.0
        for i in range(n):
            self._respawn(i, keep_clear)
        self._reroute()

    def _free_point(self, keep_clear: np.ndarray | None) -> np.ndarray:
        """A uniformly random road point clear of buildings, other pedestrians and the car."""
        sc, r = self.scenario, self.params.radius
        for _ in range(200):
            p = self.rng.uniform(-sc.half + r, sc.half - r, 2)
            if sc.clearance_at(p[0], p[1]) < r + 0.1:
                continue
            if keep_clear is not None and np.min(np.hypot(*(keep_clear - p).T)) < self.config.spawn_clearance:
                continue
            if len(self.pos) and np.min(np.hypot(*(self.pos - p).T)) < 2.5 * r:
                continue
            return p
        return p  # a crowded map: accept an overlap rather than loop forever

    def _new_intention(self, i: int) -> None:
        k = int(self.rng.integers(self.scenario.n_intentions))
        self.intention[i] = k
        if k == self.stop:
            lo, hi = self.config.stop_time
            self.stop_until[i] = self.time + self.rng.uniform(lo, hi)

    def _respawn(self, i: int, keep_clear: np.ndarray | None) -> None:
        self.pos[i] = np.inf  # do not collide with our own old position
        self.pos[i] = self._free_point(keep_clear)
        self.vel[i] = 0.0
        self.patience[i] = 1.0
        self._new_intention(i)

    def goal_nodes(self) -> np.ndarray:
        """Roadmap node of each walker's goal, -1 for stoppers."""
        base = self.scenario.goal_node(0)
        return np.where(self.intention == self.stop, -1, base + self.intention)

    def _reroute(self) -> None:
        sc = self.scenario
        _route_all(sc.grid, sc.roadmap, self.pos, self.goal_nodes(), self.params.radius + 0.1, self.targets)
        self._next_route = self.time + self.config.reroute_period

    def _update_intentions(self, keep_clear: np.ndarray | None) -> bool:
        """Handle arrivals, map exits and ended stops; True if anybody changed."""
        sc, changed = self.scenario, False
        walking = self.intention != self.stop
        goals = sc.ped_goals[np.where(walking, self.intention, 0)]
        arrived = walking & (np.hypot(*(goals - self.pos).T) < self.config.goal_reach)
        outside = np.any(np.abs(self.pos) > sc.half, axis=1)
        rested = ~walking & (self.time >= self.stop_until)
        for i in np.flatnonzero(arrived | outside | rested):
            changed = True
            if outside[i] or (arrived[i] and self.rng.random() < self.config.respawn_prob):
                self._respawn(i, keep_clear)
            else:
                self._new_intention(i)
        return changed

    def step(self, dt: float, disc_pos: np.ndarray, disc_vel: np.ndarray, disc_r: np.ndarray) -> None:
        """Advance the crowd by ``dt`` s around the car given as discs (C, 2), (C, 2), (C,)."""
        if self._update_intentions(disc_pos) or self.time >= self._next_route:
            self._reroute()
        preferred_velocities(self.pos, self.targets, self.intention != self.stop, self.params.pref_speed, dt, self.pref)
        if self.config.walk_round_car:
            if math.hypot(*disc_vel[0]) < ROUND_CAR_SPEED:
                walk_round_car(self.pos, self.vel, self.pref, disc_pos, disc_r, self.params.radius, dt,
                               self.round_sense, self.round_held)
            else:  # a moving car is left to PORCA; whoever was going round it starts afresh
                self.round_sense[:], self.round_held[:] = 0, 0.0
        # A tiny perturbation breaks ORCA's symmetric deadlocks (as RVO2's Blocks example does).
        pref = self.pref + self.rng.uniform(-1e-4, 1e-4, self.pref.shape)
        crowd_step(self.pos, self.vel, pref, self.patience, len(self.pos), disc_pos, disc_vel, disc_r,
                   self.scenario.obstacles, self.cfg, dt)
        self.time += dt
