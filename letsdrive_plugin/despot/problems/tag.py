"""Tag (Pineau, Gordon & Thrun 2003) exactly as the authors' DESPOT defines it
(``despot-benchmarks.md`` §1.2): map, opponent, rewards, SP upper bound, MODE-MDP rollouts."""
from __future__ import annotations

from collections import deque

import numpy as np
from numba import njit

from ..model import POMDP

NORTH, EAST, SOUTH, WEST, TAG = 0, 1, 2, 3, 4
MOVES = ((0, 1), (1, 0), (0, -1), (-1, 0))
ON_OPPONENT = 29
# Rows y = 0..4: a 3x3 block at x = 5..7 under two full rows of ten cells.
MAP = ("_____xxx__", "_____xxx__", "_____xxx__", "xxxxxxxxxx", "xxxxxxxxxx")


def _cells() -> tuple[np.ndarray, np.ndarray]:
    cells = [(x, y) for y, row in enumerate(MAP) for x, c in enumerate(row) if c == "x"]
    index = np.full((10, 5), -1, np.int64)
    for i, (x, y) in enumerate(cells):
        index[x, y] = i
    return np.asarray(cells, np.int64), index


CELLS, CELL_INDEX = _cells()
N_CELLS = len(CELLS)


def _move_table() -> np.ndarray:
    """(cells, 4) the cell reached by each move; blocked moves stay."""
    out = np.empty((N_CELLS, 4), np.int64)
    for c, (x, y) in enumerate(CELLS):
        for m, (dx, dy) in enumerate(MOVES):
            nx, ny = x + dx, y + dy
            ok = 0 <= nx < 10 and 0 <= ny < 5 and CELL_INDEX[nx, ny] >= 0
            out[c, m] = CELL_INDEX[nx, ny] if ok else c
    return out


MOVE = _move_table()


def _opponent_outcomes() -> np.ndarray:
    """(robot, opponent, 5) the opponent's cell for each 0.2-probability outcome, computed from
    the positions before the robot moves: two x options, two y options, stay."""
    out = np.empty((N_CELLS, N_CELLS, 5), np.int64)
    for r in range(N_CELLS):
        rx, ry = CELLS[r]
        for o in range(N_CELLS):
            ox, oy = CELLS[o]
            xs = (EAST, WEST) if ox == rx else ((EAST, EAST) if ox > rx else (WEST, WEST))
            ys = (NORTH, SOUTH) if oy == ry else ((NORTH, NORTH) if oy > ry else (SOUTH, SOUTH))
            out[r, o] = [MOVE[o, xs[0]], MOVE[o, xs[1]], MOVE[o, ys[0]], MOVE[o, ys[1]], o]
    return out


OPPONENT = _opponent_outcomes()


def _distances() -> np.ndarray:
    d = np.full((N_CELLS, N_CELLS), 10 ** 6, np.int64)
    for s in range(N_CELLS):
        d[s, s] = 0
        q = deque([s])
        while q:
            c = q.popleft()
            for m in range(4):
                nc = MOVE[c, m]
                if d[s, nc] > d[s, c] + 1:
                    d[s, nc] = d[s, c] + 1
                    q.append(nc)
    return d


DIST = _distances()


@njit(cache=True)
def _step(states, action, randoms, move, opponent):
    k = states.shape[0]
    nxt = states.copy()
    rewards = np.full(k, -1.0)
    obs = np.empty(k, np.int64)
    terminal = np.zeros(k, np.bool_)
    for i in range(k):
        r, o = states[i, 0], states[i, 1]
        if action == TAG:
            if r == o:
                rewards[i] = 10.0
                terminal[i] = True
                obs[i] = ON_OPPONENT
                continue
            rewards[i] = -10.0
            nr = r
        else:
            nr = move[r, action]
        no = opponent[r, o, min(int(randoms[i] * 5.0), 4)]
        nxt[i, 0], nxt[i, 1] = nr, no
        obs[i] = ON_OPPONENT if nr == no else nr
    return nxt, rewards, obs, terminal


@njit(cache=True)
def _mode_mdp_rollout(states, randoms, best, move, opponent, gamma, base):
    """MODE-MDP rollouts of a particle set, split by observation as the generic rollout does:
    every group of particles with one history plays the MDP action of its most frequent state.
    ``randoms`` is (T, k), time-major, so each step reads contiguous numbers."""
    horizon, k = randoms.shape
    n_states = N_CELLS * N_CELLS
    r, o = states[:, 0].copy(), states[:, 1].copy()
    group = np.zeros(k, np.int64)
    n_groups = 1
    alive = np.ones(k, np.bool_)
    value = np.zeros(k)
    first = NORTH
    disc = 1.0
    live = np.empty(k, np.int64)
    for t in range(horizon):
        m = 0
        for i in range(k):
            if alive[i]:
                live[m] = i
                m += 1
        if m == 0:
            break
        action = np.empty(n_groups, np.int64)
        if m > 48:
            counts = np.zeros((n_groups, n_states), np.int64)
            for q in range(m):
                i = live[q]
                counts[group[i], r[i] * N_CELLS + o[i]] += 1
            for g in range(n_groups):
                mode = np.argmax(counts[g])  # ties: the smallest state id, as bincount().argmax()
                action[g] = best[mode // N_CELLS, mode % N_CELLS]
        else:  # few particles: count pairwise instead of clearing a table of all states
            best_count = np.zeros(n_groups, np.int64)
            best_id = np.full(n_groups, n_states, np.int64)
            for q in range(m):
                i = live[q]
                sid = r[i] * N_CELLS + o[i]
                c = 0
                for q2 in range(m):
                    i2 = live[q2]
                    if group[i2] == group[i] and r[i2] * N_CELLS + o[i2] == sid:
                        c += 1
                g = group[i]
                if c > best_count[g] or (c == best_count[g] and sid < best_id[g]):
                    best_count[g], best_id[g] = c, sid
            for g in range(n_groups):
                action[g] = best[best_id[g] // N_CELLS, best_id[g] % N_CELLS] if best_id[g] < n_states else NORTH
        if t == 0:
            first = action[0]
        relabel = np.full(n_groups * (N_CELLS + 1), -1, np.int64)
        n_next = 0
        for q in range(m):
            i = live[q]
            a = action[group[i]]
            if a == TAG and r[i] == o[i]:
                value[i] += disc * 10.0
                alive[i] = False
                continue
            value[i] += disc * (-10.0 if a == TAG else -1.0)
            nr = r[i] if a == TAG else move[r[i], a]
            o[i] = opponent[r[i], o[i], min(int(randoms[t, i] * 5.0), 4)]
            r[i] = nr
            code = group[i] * (N_CELLS + 1) + (ON_OPPONENT if nr == o[i] else nr)
            if relabel[code] < 0:
                relabel[code] = n_next
                n_next += 1
            group[i] = relabel[code]
        n_groups = max(n_next, 1)
        disc *= gamma
    for i in range(k):
        if alive[i]:
            value[i] += disc * base
    return value, first


def _mdp_q(gamma: float, tol: float = 1e-6) -> np.ndarray:
    """(cells, cells, 5) optimal action values of the fully observable Tag."""
    r_idx, o_idx = np.meshgrid(np.arange(N_CELLS), np.arange(N_CELLS), indexing="ij")
    v = np.zeros((N_CELLS, N_CELLS))
    same = r_idx == o_idx
    while True:
        q = np.empty((N_CELLS, N_CELLS, 5))
        for a in range(4):
            nr = MOVE[r_idx, a]
            q[..., a] = -1.0 + gamma * v[nr[..., None], OPPONENT[r_idx, o_idx]].mean(-1)
        q[..., TAG] = np.where(same, 10.0, -10.0 + gamma * v[r_idx[..., None], OPPONENT[r_idx, o_idx]].mean(-1))
        new = q.max(-1)
        if np.abs(new - v).max() < tol:
            return q
        v = new


class Tag(POMDP):
    """State (K, 2) int64: robot cell, opponent cell (of the 29 free cells).  Actions 0 N,
    1 E, 2 S, 3 W, 4 Tag.  Observation: the robot's cell, or 29 when on the opponent."""

    n_actions = 5

    def __init__(self, discount: float = 0.95):
        self.discount = discount
        self.q = _mdp_q(discount)
        self.best = self.q.argmax(-1)

    def step(self, states, action, randoms):
        return _step(states, action, randoms, MOVE, OPPONENT)

    def upper_bound(self, states):
        """SP: chase the opponent along the shortest path as if it stood still."""
        d = DIST[states[:, 0], states[:, 1]]
        g = self.discount ** d
        return -(1.0 - g) / (1.0 - self.discount) + 10.0 * g

    def lower_bound(self, states):
        """TRIVIAL: -1 for ever (the base under MODE-MDP rollouts)."""
        return np.full(len(states), -1.0 / (1.0 - self.discount)), NORTH

    def default_action(self, states, weights):
        """MODE-MDP: the MDP action of the most probable state of the particle set."""
        ids = states[:, 0] * N_CELLS + states[:, 1]
        mode = int(np.bincount(ids, weights=weights).argmax())
        return int(self.best[mode // N_CELLS, mode % N_CELLS])

    def rollout(self, states, randoms):
        return _mode_mdp_rollout(states, np.ascontiguousarray(randoms.T), self.best, MOVE, OPPONENT,
                                 self.discount, -1.0 / (1.0 - self.discount))

    def observation_prob(self, states, action, obs):
        seen = np.where(states[:, 0] == states[:, 1], ON_OPPONENT, states[:, 0])
        return (seen == obs).astype(float)

    def initial_particles(self) -> np.ndarray:
        r, o = np.meshgrid(np.arange(N_CELLS), np.arange(N_CELLS), indexing="ij")
        pairs = np.stack([r.ravel(), o.ravel()], 1).astype(np.int64)
        return np.tile(pairs, (4, 1))  # 3364 particles, as the authors' filter

    def initial_state(self, rng: np.random.Generator) -> np.ndarray:
        return rng.integers(N_CELLS, size=(1, 2)).astype(np.int64)
