"""Tag (Pineau, Gordon & Thrun 2003) exactly as the authors' DESPOT defines it
(``despot-benchmarks.md`` §1.2): map, opponent, rewards, SP upper bound, MODE-MDP rollouts."""
from __future__ import annotations

from collections import deque

import numpy as np
from numba import njit

from ..model import POMDP, RolloutTrace, StateTable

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
def _step(states, actions, randoms, move, opponent):
    """Every particle under each of ``actions``: next states (A, K, 2), rewards, observations
    and terminal flags (A, K)."""
    k = states.shape[0]
    nxt = np.empty((len(actions), k, 2), states.dtype)
    rewards = np.full((len(actions), k), -1.0)
    obs = np.empty((len(actions), k), np.int64)
    terminal = np.zeros((len(actions), k), np.bool_)
    for j in range(len(actions)):
        action = actions[j]
        for i in range(k):
            r, o = states[i, 0], states[i, 1]
            nxt[j, i, 0], nxt[j, i, 1] = r, o
            if action == TAG:
                if r == o:
                    rewards[j, i] = 10.0
                    terminal[j, i] = True
                    obs[j, i] = ON_OPPONENT
                    continue
                rewards[j, i] = -10.0
                nr = r
            else:
                nr = move[r, action]
            no = opponent[r, o, min(int(randoms[i] * 5.0), 4)]
            nxt[j, i, 0], nxt[j, i, 1] = nr, no
            obs[j, i] = ON_OPPONENT if nr == no else nr
    return nxt, rewards, obs, terminal


def _joint_tables() -> tuple[np.ndarray, np.ndarray]:
    """Tag over joint state ids ``robot * cells + opponent``: NEXT (states, 5 actions, 5
    opponent outcomes) the next id (a Tag keeps the robot in place), SEEN (states,) the
    observation there."""
    r, o = np.divmod(np.arange(N_CELLS * N_CELLS), N_CELLS)
    nxt = np.empty((N_CELLS * N_CELLS, 5, 5), np.int64)
    for a in range(5):
        nr = r if a == TAG else MOVE[r, a]
        nxt[:, a, :] = nr[:, None] * N_CELLS + OPPONENT[r, o]
    return nxt, np.where(r == o, ON_OPPONENT, r)


NEXT, SEEN = _joint_tables()
# The rollout's one table: next id and the observation there, packed as id * 32 + observation
# (int16, a quarter of NEXT's size, and one load per particle step instead of two).
NEXT_SEEN = (NEXT << 5 | SEEN[NEXT]).astype(np.int16)


@njit(cache=True)
def _mode_of(ids, weights, n_states):
    """The first state, in particle order, whose accumulated weight reaches the maximum."""
    acc = np.zeros(n_states)
    best, mode = 0.0, -1
    for i in range(len(ids)):
        acc[ids[i]] += weights[i]
        if acc[ids[i]] > best:
            best, mode = acc[ids[i]], ids[i]
    return mode


@njit(cache=True)
def _mode_mdp_rollout(states, outcomes, scenarios, depth, horizon, policy, next_seen, seen, gamma, base, counts,
                      relabel):
    """MODE-MDP rollouts of a particle set, split by observation as the generic rollout does:
    every group of particles with one history plays the MDP action (``policy[state id]``) of
    its mode, the first state in particle order to reach the largest count (as the authors'
    ``ModeStatePolicy``).  Returns the :class:`RolloutTrace` arrays, one record per group.

    One pass over the live particles per step: each particle clears its entry in this step's
    (group, state) count table, moves, and is counted in the next step's table, whose group
    modes are kept on the way.  ``counts`` (2, >= k, states) int32 is zeroed scratch and
    ``relabel`` (>= k (cells + 1),) int64, mapping (group, observation) to the next step's
    group, is all -1; both are left so.  ``outcomes`` (D + 1, K) are the scenarios' opponent
    outcomes (:func:`_outcomes`), ``next_seen`` is :data:`NEXT_SEEN`."""
    k = states.shape[0]
    # The live particles' state ids, groups and scenarios, kept in particle order.
    sid = states[:, 0] * N_CELLS + states[:, 1]
    group, scen = np.zeros(k, np.int64), scenarios.copy()
    # Per group of this step and of the next: its record, size, mode and the mode's count.
    per_group = np.empty((10, k), np.int64)
    rec, size, mode, top, nxt_rec, nxt_size, nxt_mode, nxt_top, action, tagged = per_group
    used = np.empty(k, np.int64)
    table, nxt_table = counts[0], counts[1]
    # The records; a record's value holds its own step's rewards until the final back-up.
    cap = 2 * horizon + 2
    parent, seen_at, value, act = np.empty(cap, np.int64), np.empty(cap, np.int64), np.zeros(cap), np.empty(cap, np.int64)
    parent[0], seen_at[0], rec[0], size[0], top[0], n_rec = -1, -1, 0, k, 0, 1
    for i in range(k):
        c = table[0, sid[i]] + 1
        table[0, sid[i]] = c
        if c > top[0]:
            top[0], mode[0] = c, sid[i]
    m, n_groups = k, 1
    for t in range(horizon):
        if m == 0:
            break
        for g in range(n_groups):
            action[g] = act[rec[g]] = policy[mode[g]]
            tagged[g] = 0
        if n_rec + m > len(parent):  # room for every live particle to found a group
            n = max(2 * len(parent), n_rec + m)
            parent, seen_at, value, act = _grown(parent, n), _grown(seen_at, n), _grown(value, n), _grown(act, n)
        # Consecutive particles mostly go on to the same group: its size and mode stay in
        # registers (``cur``) while they do, rather than being read back for every particle.
        m_next, n_next, cur, cur_code, cur_size, cur_top, cur_mode = 0, 0, -1, -1, 0, 0, 0
        row = outcomes[depth + t]
        for q in range(m):
            g, s0 = np.uint64(group[q]), np.uint64(sid[q])  # unsigned: no negative-index wrap-around
            table[g, s0] = 0
            a = action[g]
            if a == TAG and seen[s0] == ON_OPPONENT:
                tagged[g] += 1
                continue
            packed = next_seen[s0, a, row[np.uint64(scen[q])]]
            s, seen_s = packed >> 5, packed & 31
            code = group[q] * (N_CELLS + 1) + seen_s  # signed: numba makes uint64 * int64 a float
            if code != cur_code:
                if cur >= 0:
                    nxt_size[cur], nxt_top[cur], nxt_mode[cur] = cur_size, cur_top, cur_mode
                cur = relabel[code]
                if cur < 0:
                    cur = relabel[code] = n_next
                    used[n_next] = code
                    parent[n_rec], seen_at[n_rec], value[n_rec] = rec[g], seen_s, 0.0
                    nxt_rec[cur], nxt_size[cur], nxt_top[cur] = n_rec, 0, 0
                    n_rec += 1
                    n_next += 1
                cur_code, cur_size, cur_top, cur_mode = code, nxt_size[cur], nxt_top[cur], nxt_mode[cur]
            cur_size += 1
            c = nxt_table[cur, s] + 1
            nxt_table[cur, s] = c
            if c > cur_top:
                cur_top, cur_mode = c, s
            sid[m_next], group[m_next], scen[m_next] = s, cur, scen[q]
            m_next += 1
        if cur >= 0:
            nxt_size[cur], nxt_top[cur], nxt_mode[cur] = cur_size, cur_top, cur_mode
        for g in range(n_groups):  # every move costs 1; a Tag earns 10 on the opponent, else costs 10
            missed = size[g] - tagged[g]
            value[rec[g]] = 10.0 * (tagged[g] - missed) if action[g] == TAG else -float(size[g])
        for j in range(n_next):
            relabel[used[j]] = -1
        m, n_groups = m_next, n_next
        table, nxt_table, rec, nxt_rec, size, nxt_size = nxt_table, table, nxt_rec, rec, nxt_size, size
        mode, nxt_mode, top, nxt_top = nxt_mode, mode, nxt_top, top
    if m:  # still going at the horizon: the base bound, and leave the scratch clean
        for g in range(n_groups):
            value[rec[g]], act[rec[g]] = size[g] * base, policy[mode[g]]
        for q in range(m):
            table[group[q], sid[q]] = 0
    for j in range(n_rec - 1, 0, -1):  # children come after their parents
        value[parent[j]] += gamma * value[j]
    return parent[:n_rec].copy(), seen_at[:n_rec].copy(), value[:n_rec].copy(), act[:n_rec].copy()


def _outcomes(randoms: np.ndarray) -> np.ndarray:
    """The opponent's outcome (0..4, as :func:`_step` draws it) for each random number, int8."""
    return np.minimum((randoms * 5.0).astype(np.int64), 4).astype(np.int8)


@njit(cache=True)
def _grown(a, n):
    out = np.empty(n, a.dtype)
    out[:len(a)] = a
    return out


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
        self._policy = self.q.argmax(-1).ravel()  # the MDP action by joint state id
        self._counts = np.zeros((2, 0, N_CELLS * N_CELLS), np.int32)  # the rollout's scratch tables
        self._relabel = np.zeros(0, np.int64)
        self._streams = self._outcomes = None
        g = discount ** DIST
        self._sp = StateTable(-(1.0 - g) / (1.0 - discount) + 10.0 * g)  # of every (robot, opponent)

    def step(self, states, action, randoms):
        nxt, rewards, obs, terminal = _step(states, np.full(1, action), randoms, MOVE, OPPONENT)
        return nxt[0], rewards[0], obs[0], terminal[0]

    def step_all(self, states, randoms):
        return _step(states, np.arange(self.n_actions), randoms, MOVE, OPPONENT)

    def upper_bound(self, states):
        """SP: chase the opponent along the shortest path as if it stood still."""
        return self._sp(states)

    def lower_bound(self, states):
        """TRIVIAL: -1 for ever (the base under MODE-MDP rollouts)."""
        return np.full(len(states), -1.0 / (1.0 - self.discount)), NORTH

    def default_action(self, states, weights):
        """MODE-MDP: the MDP action of the most probable state of the particle set."""
        mode = _mode_of(states[:, 0] * N_CELLS + states[:, 1], np.asarray(weights, float), N_CELLS * N_CELLS)
        return int(self._policy[mode])

    def rollout(self, states, streams, scenarios, depth, horizon):
        if self._counts.shape[1] < len(states):
            self._counts = np.zeros((2, len(states), N_CELLS * N_CELLS), np.int32)
            self._relabel = np.full(len(states) * (N_CELLS + 1), -1, np.int64)
        if streams is not self._streams:  # a new search: its outcomes once, for all its rollouts
            self._streams, self._outcomes = streams, _outcomes(streams)
        return RolloutTrace(*_mode_mdp_rollout(states, self._outcomes, scenarios, depth, horizon, self._policy,
                                               NEXT_SEEN, SEEN, self.discount, -1.0 / (1.0 - self.discount),
                                               self._counts, self._relabel))

    def observation_prob(self, states, action, obs):
        seen = np.where(states[:, 0] == states[:, 1], ON_OPPONENT, states[:, 0])
        return (seen == obs).astype(float)

    def initial_particles(self) -> np.ndarray:
        r, o = np.meshgrid(np.arange(N_CELLS), np.arange(N_CELLS), indexing="ij")
        pairs = np.stack([r.ravel(), o.ravel()], 1).astype(np.int64)
        return np.tile(pairs, (4, 1))  # 3364 particles, as the authors' filter

    def initial_state(self, rng: np.random.Generator) -> np.ndarray:
        return rng.integers(N_CELLS, size=(1, 2)).astype(np.int64)
