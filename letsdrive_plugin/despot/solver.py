"""DESPOT (Ye, Somani, Hsu & Lee, JAIR 2017): anytime search of a sparse belief tree.

K scenarios (a particle and a fixed stream of random numbers, one per depth) define the tree:
every action of a belief node steps all its scenarios with their numbers at that depth, and
the node's children are the observations those scenarios produced.  A trial descends by the
largest upper bound (plus an optional PUCT prior bonus) and the largest weighted excess
uncertainty WEU(b) = gap(b) - xi * weight(b) * gap(root), expands leaves, and backs the
bounds up to the root.  lambda > 0 charges every action node and prunes "blockers" whose
subtree is not worth more than the default move by the charges it costs.

Guidance (LeTS-Drive, paper eq. 5 and 6) is configuration, not a fork: a :class:`Guidance`
supplies an action prior for new nodes and/or a value that replaces their default-policy
lower bound, both for all new nodes of an expansion in one call.
"""
from __future__ import annotations

import gc
import math
import time
from contextlib import contextmanager
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np
from numba import njit

from .model import POMDP, RolloutTrace
from .tree import ActionNode, BeliefNode, backup, update_action, update_belief

PUCT_FORMS = ("ratio", "numerator")


@dataclass(frozen=True)
class DespotConfig:
    """scenarios: K.  depth: D, the maximum depth.  xi: target gap fraction.  pruning: lambda.
    time: CPU seconds of trials per search; trials, if set, replaces it by a trial count (the
    search is then deterministic given its seed).  max_policy_sim_len: rollout steps.
    puct: the prior bonus constant c (0 = plain DESPOT); puct_form: "ratio" for
    c pi sqrt(N_b n_b / (N_ba n_ba + 1)) (paper eq. 5, TRO code) or "numerator" for
    c pi sqrt(N_b n_b) / (N_ba n_ba + 1) (RSS code); visit counts start at ``visit_init``."""

    scenarios: int = 500
    depth: int = 90
    xi: float = 0.95
    pruning: float = 0.0
    time: float = 1.0
    trials: int | None = None
    max_policy_sim_len: int = 90
    puct: float = 0.0
    puct_form: str = "ratio"
    visit_init: float = 1.1

    def __post_init__(self):
        if not self.time > 0:
            raise ValueError("DespotConfig.time must be positive")
        if self.trials is not None and self.trials < 1:
            raise ValueError("DespotConfig.trials must be >= 1")
        if self.scenarios < 1 or self.depth < 1 or not 0 <= self.xi <= 1 or self.pruning < 0:
            raise ValueError("DespotConfig: scenarios, depth >= 1; xi in [0, 1]; pruning >= 0")
        if self.puct_form not in PUCT_FORMS:
            raise ValueError(f"DespotConfig.puct_form must be one of {PUCT_FORMS}")


class Guidance(Protocol):
    """Learned guidance; either method may return None to leave that part to DESPOT."""

    def prior(self, nodes: list[BeliefNode]) -> np.ndarray | None:
        """(n, A) action probabilities for the new nodes."""

    def value(self, nodes: list[BeliefNode]) -> tuple[np.ndarray, np.ndarray] | None:
        """(n,) expected values (per scenario, discounted from each node on) and (n,) actions,
        used as the nodes' lower bounds and default moves."""


@dataclass
class SearchStats:
    """What one search did.  Times in seconds (wall); depths of the nodes trials ended at."""

    trials: int = 0
    nodes: int = 0
    max_depth: int = 0
    mean_depth: float = 0.0
    root_lower: float = 0.0
    root_upper: float = 0.0
    time_model: float = 0.0
    time_bounds: float = 0.0
    time_tree: float = 0.0
    time_total: float = 0.0
    cpu_time: float = 0.0


@dataclass
class SearchResult:
    action: int
    stats: SearchStats
    root: BeliefNode = field(repr=False)


class Despot:
    """DESPOT over a :class:`POMDP`; one :meth:`search` per decision."""

    def __init__(self, model: POMDP, config: DespotConfig = DespotConfig(), guidance: Guidance | None = None):
        self.model = model
        self.config = config
        self.guidance = guidance
        self.gamma = model.discount

    # ---- bounds ---------------------------------------------------------------------------
    def _rollout(self, states: np.ndarray, scenarios: np.ndarray, depth: int, steps: int) -> float:
        """Weighted value of the default policy from ``depth`` (discounted to that depth), with
        the policy seeing each observation branch separately."""
        k = self.config.scenarios
        if depth >= self.config.depth or steps == 0:
            return float(self.model.lower_bound(states)[0].sum() / k)
        action = self.model.default_action(states, np.full(len(states), 1.0 / k))
        nxt, rewards, obs, terminal = self.model.step(states, action, self.streams[depth, scenarios])
        value = float(rewards.sum() / k)
        for idx in _groups(obs, ~terminal):
            value += self.gamma * self._rollout(nxt[idx], scenarios[idx], depth + 1, steps - 1)
        return value

    def _default_moves(self, nodes: list[BeliefNode], states: np.ndarray, starts: np.ndarray,
                       twins: list[int] | None = None) -> tuple[np.ndarray, np.ndarray]:
        """(n,) weighted values (undiscounted to the nodes) and (n,) actions of the default
        policy at each node.  ``states`` holds the nodes' particles one after the other, node
        i's from ``starts[i]``: a closed-form bound is evaluated for all of them in one call.
        ``twins[i]`` is an earlier node with the same particles as node i (or i): its rollout
        is node i's.  A node that already has a ``trace`` takes its record's value."""
        k, cfg = self.config.scenarios, self.config
        if type(self.model).default_action is POMDP.default_action:  # no rollout policy
            values, action = self.model.lower_bound(states)
            return np.add.reduceat(values, starts) / k, np.full(len(nodes), int(action))
        out_v, out_a = np.empty(len(nodes)), np.empty(len(nodes), np.int64)
        for i, node in enumerate(nodes):
            j = i if twins is None else twins[i]
            if j != i:
                out_v[i], out_a[i], node.trace = out_v[j], out_a[j], nodes[j].trace
                continue
            if node.trace is not None:
                trace, record = node.trace
                out_v[i], out_a[i] = trace.value[record] / k, trace.action[record]
                continue
            horizon = min(cfg.max_policy_sim_len, cfg.depth - node.depth)
            compiled = self.model.rollout(node.states, self.streams, node.scenarios, node.depth, horizon)
            if isinstance(compiled, RolloutTrace):
                # Its records are the rollouts of the nodes below only if those would run to
                # the same last step, i.e. this one is cut by the tree's depth, not its length.
                if cfg.max_policy_sim_len >= cfg.depth - node.depth:
                    node.trace = (compiled, 0)
                compiled = compiled.value[0], compiled.action[0]
            if compiled is not None:
                out_v[i], out_a[i] = compiled[0] / k, compiled[1]
            else:
                out_a[i] = self.model.default_action(node.states, np.full(len(node.states), 1.0 / k))
                out_v[i] = self._rollout(node.states, node.scenarios, node.depth, cfg.max_policy_sim_len)
        return out_v, out_a

    def _init_bounds(self, nodes: list[BeliefNode], states: np.ndarray, starts: np.ndarray,
                     twins: list[int] | None = None) -> None:
        """Bounds of new nodes; ``states``, ``starts`` and ``twins`` as in :meth:`_default_moves`."""
        t0 = time.perf_counter()
        cfg, k, lam = self.config, self.config.scenarios, self.config.pruning
        guided = self.guidance.value(nodes) if self.guidance is not None else None
        priors = self.guidance.prior(nodes) if self.guidance is not None else None
        if guided is not None:
            values = np.asarray(guided[0], float) * np.array([node.weight for node in nodes])
            actions = np.asarray(guided[1])
        else:
            values, actions = self._default_moves(nodes, states, starts, twins)
        uppers = np.add.reduceat(self.model.upper_bound(states), starts) / k
        for i, node in enumerate(nodes):
            disc = self.gamma ** node.depth
            node.default_value, node.default_action = disc * float(values[i]), int(actions[i])
            node.lower = node.default_value
            node.utility_upper = disc * float(uppers[i])
            node.upper = node.utility_upper - lam
            if node.upper < node.lower or node.depth >= cfg.depth - 1:
                node.upper = node.lower  # the utility bound stays: blockers are judged on it
            if priors is not None:
                node.prior = np.asarray(priors[i], float)
        self.stats.nodes += len(nodes)
        self.stats.time_bounds += time.perf_counter() - t0

    # ---- tree operations ------------------------------------------------------------------
    def _expand(self, node: BeliefNode) -> None:
        k, lam = self.config.scenarios, self.config.pruning
        disc = self.gamma ** node.depth
        randoms = self.streams[node.depth, node.scenarios]
        t0 = time.perf_counter()
        nxt, rewards, obs, terminal = self.model.step_all(node.states, randoms)
        self.stats.time_model += time.perf_counter() - t0
        actions = [ActionNode(node, a, disc * r - lam) for a, r in enumerate((rewards.sum(1) / k).tolist())]
        states, scenarios, cuts, group_action, group_obs, alias = _children(nxt, obs, terminal, node.scenarios)
        if len(states):
            inherited = self._rollout_records(node, alias)
            bounds = cuts.tolist()  # Python ints: the nodes' weights stay Python floats
            alias = alias.tolist()
            new, twins, first = [], [], {}
            for lo, hi, a, o in zip(bounds, bounds[1:], group_action.tolist(), group_obs.tolist()):
                q = actions[a]
                child = BeliefNode(states[lo:hi], scenarios[lo:hi], (hi - lo) / k, node.depth + 1, q, o)
                child.trace = inherited.get((a, o))
                q.children[o] = child
                # Actions with the same outcome (a move into a wall and standing still) lead
                # to the same belief nodes: each is rolled out once.
                twins.append(first.setdefault((alias[a], o), len(new)))
                new.append(child)
            self._init_bounds(new, states, cuts[:-1], twins)
        for q in actions:
            q.lower, q.upper, q.utility_upper = -math.inf, math.inf, math.inf
            update_action(q, lam)
        node.children = actions

    @staticmethod
    def _rollout_records(node: BeliefNode, alias: np.ndarray) -> dict[tuple[int, int], tuple[RolloutTrace, int]]:
        """The records of ``node``'s rollout trace for the children its default action leads
        to, by (action, observation); the action is the first of those with its outcome."""
        if node.trace is None:
            return {}
        trace, record = node.trace
        action = int(alias[trace.action[record]])
        kids = np.flatnonzero(trace.parent == record)
        return {(action, o): (trace, r) for o, r in zip(trace.obs[kids].tolist(), kids.tolist())}

    def _select_action(self, node: BeliefNode) -> ActionNode:
        cfg = self.config
        if node.prior is None or cfg.puct <= 0:
            return max(node.children, key=lambda q: q.upper)
        n_b = max(node.weight * cfg.scenarios, cfg.visit_init)
        big_n = (node.visits + cfg.visit_init) * n_b

        def score(q: ActionNode) -> float:
            small = (q.visits + cfg.visit_init) * n_b + 1.0
            ratio = math.sqrt(big_n / small) if cfg.puct_form == "ratio" else math.sqrt(big_n) / small
            return q.upper + cfg.puct * node.prior[q.action] * ratio * node.weight

        return max(node.children, key=score)

    def _weu(self, node: BeliefNode, root: BeliefNode) -> float:
        return node.gap - self.config.xi * node.weight * root.gap

    def _find_blocker(self, node: BeliefNode) -> BeliefNode | None:
        lam, count, cur = self.config.pruning, 1, node
        while cur is not None:
            if cur.utility_upper - count * lam <= cur.default_value:
                return cur
            count += 1
            cur = cur.parent.parent if cur.parent is not None else None
        return None

    def _exploit_blockers(self, node: BeliefNode) -> None:
        cur = node
        while cur is not None:
            blocker = self._find_blocker(cur)
            if blocker is None:
                return
            if cur.parent is None or blocker is cur:
                cur.collapse()
            else:
                for sibling in cur.parent.children.values():
                    sibling.collapse()
            backup(cur, self.config.pruning)
            cur = cur.parent.parent if cur.parent is not None else None

    def _trial(self, root: BeliefNode) -> int:
        cfg, node = self.config, root
        while True:
            node.visits += 1
            if cfg.pruning > 0:
                self._exploit_blockers(node)
            if node.gap <= 0:
                break
            if node.children is None:
                self._expand(node)
            q = self._select_action(node)
            q.visits += 1
            if not q.children:
                break
            child = max(q.children.values(), key=lambda b: self._weu(b, root))
            node = child
            if node.depth >= cfg.depth or self._weu(node, root) <= 0:
                break
        backup(node, cfg.pruning)
        return node.depth

    # ---- the search -----------------------------------------------------------------------
    def search(self, particles: np.ndarray, rng: np.random.Generator) -> SearchResult:
        """Plan from a belief given as K equally weighted particles (K, D) (draw them with the
        belief's ``sample``); ``rng`` fills the scenarios' random streams."""
        with _cyclic_gc_paused():
            return self._search(particles, rng)

    def _search(self, particles: np.ndarray, rng: np.random.Generator) -> SearchResult:
        cfg = self.config
        wall0, cpu0 = time.perf_counter(), time.process_time()
        self.stats = SearchStats()
        # Scenario k's number at depth d is streams[d, k]: time-major, so that a step of a node's
        # scenarios reads one contiguous row.
        self.streams = np.ascontiguousarray(rng.random((len(particles), cfg.depth + 1)).T)
        root = BeliefNode(np.asarray(particles), np.arange(len(particles)), len(particles) / cfg.scenarios, 0)
        self._init_bounds([root], root.states, np.zeros(1, np.int64))
        depths = []
        trials_cpu0, trials_wall0 = time.process_time(), time.perf_counter()
        next_check = 0.0  # wall seconds before which the CPU budget cannot be used up
        while root.gap > 1e-6:
            n = len(depths)
            if cfg.trials is not None:
                if n >= cfg.trials:
                    break
            elif n:
                # CPU time never runs ahead of wall time, so the (slower) CPU clock is read only
                # once the cheap wall clock says the budget might be reached.
                wall = time.perf_counter() - trials_wall0
                if wall >= next_check and wall * (n + 1) / n >= cfg.time:
                    predicted = (time.process_time() - trials_cpu0) * (n + 1) / n
                    if predicted >= cfg.time:
                        break
                    next_check = wall + (cfg.time - predicted)
            depths.append(self._trial(root))
        update_belief(root)
        action = root.default_action
        if root.children:
            best = max(root.children, key=lambda q: q.lower)
            if best.lower >= root.default_value:
                action = best.action
        s = self.stats
        s.trials = len(depths)
        s.max_depth = max(depths, default=0)
        s.mean_depth = float(np.mean(depths)) if depths else 0.0
        s.root_lower, s.root_upper = root.lower, root.upper
        s.time_total = time.perf_counter() - wall0
        s.cpu_time = time.process_time() - cpu0
        s.time_tree = s.time_total - s.time_model - s.time_bounds
        return SearchResult(int(action), s, root)


@contextmanager
def _cyclic_gc_paused():
    """A search allocates tens of thousands of linked nodes; Python's cyclic collector, run
    every few hundred allocations, would walk the growing tree again and again (up to a fifth
    of a search's time).  Nothing a search frees needs it: the tree is freed after, as a whole."""
    enabled = gc.isenabled()
    gc.disable()
    try:
        yield
    finally:
        if enabled:
            gc.enable()


def _groups(obs: np.ndarray, keep: np.ndarray) -> list[np.ndarray]:
    """Indices of the kept particles, grouped by observation (in increasing observation order)."""
    order, cuts = _group_order(obs, keep)
    return [order[cuts[j]:cuts[j + 1]] for j in range(len(cuts) - 1)]


@njit(cache=True)
def _same_outcome(nxt, obs, terminal):
    """(A,) for each action the first action after which every particle has the same
    observation, end and (if it goes on) next state: their children are the same nodes."""
    n_actions, n = obs.shape
    alias = np.arange(n_actions)
    for a in range(1, n_actions):
        for b in range(a):
            if alias[b] != b:
                continue
            same = True
            for i in range(n):
                if obs[a, i] != obs[b, i] or terminal[a, i] != terminal[b, i]:
                    same = False
                elif not terminal[a, i]:
                    for x in range(nxt.shape[2]):
                        if nxt[a, i, x] != nxt[b, i, x]:
                            same = False
                if not same:
                    break
            if same:
                alias[a] = b
                break
    return alias


@njit(cache=True)
def _children(nxt, obs, terminal, scenarios):
    """The children of an expansion, from every action's step of a node's n particles (nxt
    (A, n, D), obs and terminal (A, n)) and their scenarios (n,).  Returns the particles that go
    on, (m, D) states and (m,) scenarios, grouped by action, then stably by observation; the
    group boundaries ``cuts`` in that order, each group's action and observation; and
    :func:`_same_outcome`'s aliases."""
    n_actions, n = obs.shape
    states = np.empty((n_actions * n, nxt.shape[2]), nxt.dtype)
    scen = np.empty(n_actions * n, scenarios.dtype)
    cuts = np.empty(n_actions * n + 1, np.int64)
    group_action = np.empty(n_actions * n, np.int64)
    group_obs = np.empty(n_actions * n, obs.dtype)
    m = g = 0
    for a in range(n_actions):
        sub, sub_cuts = _group_order(obs[a], ~terminal[a])
        for j in range(len(sub_cuts) - 1):
            cuts[g], group_action[g], group_obs[g] = m + sub_cuts[j], a, obs[a, sub[sub_cuts[j]]]
            g += 1
        for i in sub:
            for x in range(nxt.shape[2]):
                states[m, x] = nxt[a, i, x]
            scen[m] = scenarios[i]
            m += 1
    cuts[g] = m
    return states[:m], scen[:m], cuts[:g + 1], group_action[:g], group_obs[:g], _same_outcome(nxt, obs, terminal)


_FEW = 16  # up to this many distinct observations are bucketed without a sort


@njit(cache=True)
def _group_order(obs, keep):
    """The kept indices sorted stably by observation, and the group boundaries in that order.
    A node's scenarios mostly produce a handful of observations: those are bucketed in one
    pass; more distinct values fall back to a stable sort."""
    values = np.empty(_FEW, obs.dtype)
    sizes = np.zeros(_FEW, np.int64)
    bucket = np.empty(len(obs), np.int64)
    d = 0
    for i in range(len(obs)):
        if keep[i]:
            j = 0
            while j < d and values[j] != obs[i]:
                j += 1
            if j == d:
                if d == _FEW:
                    return _sorted_groups(obs, keep)
                values[d] = obs[i]
                d += 1
            bucket[i] = j
            sizes[j] += 1
    rank = np.argsort(values[:d])
    cuts = np.zeros(d + 1, np.int64)
    start = np.empty(d, np.int64)
    for r in range(d):
        start[rank[r]] = cuts[r]
        cuts[r + 1] = cuts[r] + sizes[rank[r]]
    order = np.empty(cuts[d], np.int64)
    for i in range(len(obs)):
        if keep[i]:
            order[start[bucket[i]]] = i
            start[bucket[i]] += 1
    return order, cuts


@njit(cache=True)
def _sorted_groups(obs, keep):
    idx = np.flatnonzero(keep)
    order = idx[np.argsort(obs[idx], kind="mergesort")]
    cuts = [0]
    for j in range(1, len(order)):
        if obs[order[j]] != obs[order[j - 1]]:
            cuts.append(j)
    if len(order):
        cuts.append(len(order))
    return order, np.array(cuts, np.int64)
