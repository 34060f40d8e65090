"""RockSample(n, k) (Smith & Simmons 2004) exactly as the authors' DESPOT defines it
(``despot-benchmarks.md`` §1.1): layouts, rewards, sensor, MDP upper bound, EAST lower bound."""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from ..model import POMDP, StateTable

NORTH, EAST, SOUTH, WEST, SAMPLE = 0, 1, 2, 3, 4
BAD, GOOD, NONE = 0, 1, 2
HALF_EFFICIENCY_DISTANCE = 20.0

LAYOUTS = {
    (7, 8): ((0, 3), ((2, 0), (0, 1), (3, 1), (6, 3), (2, 4), (3, 4), (5, 5), (1, 6))),
    (11, 11): ((0, 5), ((0, 3), (0, 7), (1, 8), (2, 4), (3, 3), (3, 8), (4, 3), (5, 8), (6, 1), (9, 3), (9, 9))),
}


@njit(cache=True)
def _step(states, actions, randoms, n, rocks, rock_at):
    """Every particle under each of ``actions``: next states (A, K, 3), rewards, observations
    and terminal flags (A, K)."""
    k = states.shape[0]
    nxt = np.empty((len(actions), k, states.shape[1]), states.dtype)
    rewards = np.zeros((len(actions), k))
    obs = np.full((len(actions), k), NONE, np.int64)
    terminal = np.zeros((len(actions), k), np.bool_)
    for j in range(len(actions)):
        action = actions[j]
        nxt[j] = states
        for i in range(k):
            x, y, mask = states[i, 0], states[i, 1], states[i, 2]
            if action == EAST:
                if x == n - 1:
                    rewards[j, i] = 10.0
                    terminal[j, i] = True
                else:
                    nxt[j, i, 0] = x + 1
            elif action == NORTH:
                if y == n - 1:
                    rewards[j, i] = -100.0
                else:
                    nxt[j, i, 1] = y + 1
            elif action == SOUTH:
                if y == 0:
                    rewards[j, i] = -100.0
                else:
                    nxt[j, i, 1] = y - 1
            elif action == WEST:
                if x == 0:
                    rewards[j, i] = -100.0
                else:
                    nxt[j, i, 0] = x - 1
            elif action == SAMPLE:
                r = rock_at[x, y]
                if r < 0:
                    rewards[j, i] = -100.0
                elif (mask >> r) & 1:
                    rewards[j, i] = 10.0
                    nxt[j, i, 2] = mask & ~(1 << r)
                else:
                    rewards[j, i] = -10.0
            else:
                r = action - 5
                d = math.hypot(rocks[r, 0] - x, rocks[r, 1] - y)
                eta = (1.0 + 2.0 ** (-d / HALF_EFFICIENCY_DISTANCE)) / 2.0
                good = (mask >> r) & 1
                obs[j, i] = good if randoms[i] < eta else 1 - good
    return nxt, rewards, obs, terminal


@njit(cache=True)
def _mdp_values(n, k, rocks, rock_at, gamma, tol):
    """Value iteration of the fully observable MDP (rock qualities known), moves and Sample."""
    v = np.zeros((n, n, 1 << k))
    while True:
        change = 0.0
        for x in range(n):
            for y in range(n):
                for mask in range(1 << k):
                    best = 10.0 if x == n - 1 else gamma * v[x + 1, y, mask]  # East
                    if y < n - 1:
                        best = max(best, gamma * v[x, y + 1, mask])
                    if y > 0:
                        best = max(best, gamma * v[x, y - 1, mask])
                    if x > 0:
                        best = max(best, gamma * v[x - 1, y, mask])
                    r = rock_at[x, y]
                    if r >= 0 and (mask >> r) & 1:
                        best = max(best, 10.0 + gamma * v[x, y, mask & ~(1 << r)])
                    change += abs(best - v[x, y, mask])
                    v[x, y, mask] = best
        if change < tol:
            return v


class RockSample(POMDP):
    """State (K, 3) int64: robot x (east), y (north), bitmask of good rocks.  Actions: 0 N,
    1 E, 2 S, 3 W, 4 Sample, 5 + i Check rock i.  Moving east off the grid pays 10 and ends."""

    def __init__(self, n: int = 7, k: int = 8, discount: float = 0.95):
        if (n, k) not in LAYOUTS:
            raise ValueError(f"no fixed RockSample layout for ({n}, {k}); known: {sorted(LAYOUTS)}")
        self.n, self.k, self.discount = n, k, discount
        self.n_actions = k + 5
        start, rocks = LAYOUTS[(n, k)]
        self.start = start
        self.rocks = np.asarray(rocks, np.int64)
        self.rock_at = np.full((n, n), -1, np.int64)
        for i, (x, y) in enumerate(rocks):
            self.rock_at[x, y] = i
        self.values = _mdp_values(n, k, self.rocks, self.rock_at, discount, 1e-3)
        self._mdp = StateTable(self.values)
        self._exit = StateTable(10.0 * discount ** (n - 1 - np.arange(n)), columns=(0,))

    def step(self, states, action, randoms):
        nxt, rewards, obs, terminal = _step(states, np.full(1, action), randoms, self.n, self.rocks, self.rock_at)
        return nxt[0], rewards[0], obs[0], terminal[0]

    def step_all(self, states, randoms):
        return _step(states, np.arange(self.n_actions), randoms, self.n, self.rocks, self.rock_at)

    def upper_bound(self, states):
        """MDP: the value with every rock's quality known."""
        return self._mdp(states)

    def lower_bound(self, states):
        """EAST: drive straight out of the east edge."""
        return self._exit(states), EAST

    def observation_prob(self, states, action, obs):
        if action < 5:
            return np.full(len(states), float(obs == NONE))
        r = action - 5
        d = np.hypot(self.rocks[r, 0] - states[:, 0], self.rocks[r, 1] - states[:, 1])
        eta = (1.0 + 2.0 ** (-d / HALF_EFFICIENCY_DISTANCE)) / 2.0
        good = (states[:, 2] >> r) & 1
        return np.where(good == obs, eta, 1.0 - eta)

    def initial_particles(self) -> np.ndarray:
        """Every rock configuration at the start, replicated to the first power-of-two multiple
        N with 2N >= 5000 (4096 for both fixed layouts), as the authors' filter does."""
        masks = np.arange(1 << self.k)
        reps = 1
        while 2 * reps * len(masks) < 5000:
            reps *= 2
        masks = np.tile(masks, reps)
        return np.stack([np.full(len(masks), self.start[0]), np.full(len(masks), self.start[1]), masks], 1).astype(np.int64)

    def initial_state(self, rng: np.random.Generator) -> np.ndarray:
        mask = int(np.sum((rng.random(self.k) < 0.5) << np.arange(self.k)))
        return np.array([[self.start[0], self.start[1], mask]], np.int64)
