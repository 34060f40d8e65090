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

A *lazy* search gives new nodes only their (cheap) upper bounds at expansion, and their lower
bounds (rollouts, or the value net) when a trial first takes the action leading to them: a
node's lower bound is never below its own default move's value, so the bounds stay valid, and
with many actions (the 45 joint ones) most actions of a node are never taken and never paid
for.  The final choice is among the root's bounded actions and its default move.
"""
from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np
from numba import njit

from .model import POMDP, RolloutTrace
from .tree import (
    DEPTH,
    HAS_PRIOR,
    LOWER,
    Q_END,
    Q_FIRST,
    Q_OPEN,
    Q_PARENT,
    UPPER,
    WEIGHT,
    BeliefNode,
    Tree,
    backup,
    init_actions,
    set_bounds,
    set_upper_bounds,
    update_action,
    update_belief,
)
from .trial import CLOSED, ENDED, descend

PUCT_FORMS = ("ratio", "numerator")


@dataclass(frozen=True)
class DespotConfig:
    """scenarios: K.  depth: D, the maximum depth.  xi: target gap fraction.  pruning: lambda.
    time: CPU seconds of trials per search; trials, if set, replaces it by a trial count (the
    search is then deterministic given its seed).  max_policy_sim_len: rollout steps.
    puct: the prior bonus constant c (0 = plain DESPOT); puct_form: "ratio" for
    c pi sqrt(N_b n_b / (N_ba n_ba + 1)) (paper eq. 5, TRO code) or "numerator" for
    c pi sqrt(N_b n_b) / (N_ba n_ba + 1) (RSS code); visit counts start at ``visit_init``.
    visit_bonus: 0 takes the root action with the best lower bound (when it beats the default
    move), as DESPOT does; w > 0 takes the best lower bound + w sqrt(N_a / N_root), the visit
    count tie-break of LeTS-Drive's code (w = 0.5 there).  lazy: bound new nodes when a
    trial first takes the action leading to them (see the module's docstring)."""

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
    visit_bonus: float = 0.0
    lazy: bool = False

    def __post_init__(self):
        if not self.time > 0:
            raise ValueError("DespotConfig.time must be positive")
        if self.trials is not None and self.trials < 1:
            raise ValueError("DespotConfig.trials must be >= 1")
        if self.scenarios < 1 or self.depth < 1 or not 0 <= self.xi <= 1 or self.pruning < 0:
            raise ValueError("DespotConfig: scenarios, depth >= 1; xi in [0, 1]; pruning >= 0")
        if self.puct_form not in PUCT_FORMS:
            raise ValueError(f"DespotConfig.puct_form must be one of {PUCT_FORMS}")
        if self.puct < 0 or self.visit_bonus < 0:
            raise ValueError("DespotConfig: puct and visit_bonus must be >= 0")


class Guidance(Protocol):
    """Learned guidance; either method may return None to leave that part to DESPOT."""

    def prior(self, nodes: list[BeliefNode]) -> np.ndarray | None:
        """(n, A) action probabilities for the new nodes."""

    def value(self, nodes: list[BeliefNode]) -> tuple[np.ndarray, np.ndarray] | None:
        """(n,) expected values (per scenario, discounted from each node on) and (n,) actions,
        used as the nodes' lower bounds and default moves; a NaN value leaves that node to the
        default policy (a state the guidance cannot value)."""


@dataclass
class SearchStats:
    """What one search did.  Times in seconds (wall); depths of the nodes trials ended at."""

    trials: int = 0
    nodes: int = 0
    overruled: int = 0  # new nodes whose learned value exceeded their upper bound (rollouts instead)
    unvalued: int = 0  # new nodes the guidance gave no value (NaN: rollouts instead)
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
    """The chosen action, the search's statistics, its tree (``root``) and the scenarios'
    random streams (D + 1, K) it was built on."""

    action: int
    stats: SearchStats
    root: BeliefNode = field(repr=False)
    streams: np.ndarray = field(repr=False)


class Despot:
    """DESPOT over a :class:`POMDP`; one :meth:`search` per decision."""

    def __init__(self, model: POMDP, config: DespotConfig = DespotConfig(), guidance: Guidance | None = None):
        self.model = model
        self.config = config
        self.guidance = guidance
        self.gamma = model.discount
        c = config
        # gamma^d exactly as Python's float power gives it, for every depth of the tree.
        self.discounts = np.array([self.gamma ** d for d in range(c.depth + 2)])
        self._trial_params = (model.n_actions, float(c.xi), float(c.pruning), int(c.depth), float(c.puct),
                              c.puct_form == "ratio", float(c.visit_init), int(c.scenarios))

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

    def default_move(self, states: np.ndarray, scenarios: np.ndarray, depth: int, streams: np.ndarray
                     ) -> tuple[float, int]:
        """Weighted value (undiscounted to the node) and action of the default policy at a node
        holding ``states`` of ``scenarios`` at ``depth``, on the random ``streams`` (D + 1, K)
        of a search (:attr:`SearchResult.streams`): what that search's node got."""
        self.streams = streams
        value, action, _ = self._default_move(states, scenarios, depth)
        return value, action

    def _default_move(self, states: np.ndarray, scenarios: np.ndarray, depth: int
                      ) -> tuple[float, int, RolloutTrace | None]:
        """Weighted value (undiscounted to the node) and action of the default policy at a node
        holding these particles at ``depth``, and the rollout's trace if the nodes below can
        take their bounds from it."""
        k, cfg = self.config.scenarios, self.config
        horizon = min(cfg.max_policy_sim_len, cfg.depth - depth)
        compiled = self.model.rollout(states, self.streams, scenarios, depth, horizon)
        trace = None
        if isinstance(compiled, RolloutTrace):
            # Its records are the rollouts of the nodes below only if those would run to the
            # same last step, i.e. this one is cut by the tree's depth, not its length.
            if cfg.max_policy_sim_len >= cfg.depth - depth:
                trace = compiled
            compiled = compiled.value[0], compiled.action[0]
        if compiled is not None:
            return compiled[0] / k, int(compiled[1]), trace
        action = self.model.default_action(states, np.full(len(states), 1.0 / k))
        return self._rollout(states, scenarios, depth, cfg.max_policy_sim_len), int(action), None

    def _default_moves(self, nodes: range, states: np.ndarray, scenarios: np.ndarray, cuts: np.ndarray,
                       twins: np.ndarray, need: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        """(n,) weighted values (undiscounted to the nodes) and (n,) actions of the default
        policy at new nodes, whose particles are ``cuts[i]:cuts[i + 1]`` of ``states`` and
        ``scenarios``: a closed-form bound is evaluated for all of them in one call.
        ``twins[i]`` is an earlier node with the same particles as node i (or i): its rollout
        is node i's.  A node with a rollout trace record takes the record's value.  ``need``
        (n,) bool: roll out only those nodes (and their twins); the others' entries are unset."""
        k, traces = self.config.scenarios, self.tree.traces
        if type(self.model).default_action is POMDP.default_action:  # no rollout policy
            values, action = self.model.lower_bound(states)
            return np.add.reduceat(values, cuts[:-1]) / k, np.full(len(nodes), int(action))
        out_v, out_a = np.empty(len(nodes)), np.empty(len(nodes), np.int64)
        depth = int(self.tree.bi[nodes.start, DEPTH])  # new nodes are all one level below the expanded one
        if need is not None:
            need = need.copy()
            need[twins[need]] = True  # a twin's move is its first node's
        for i, (node, j, lo, hi) in enumerate(zip(nodes, twins.tolist(), cuts.tolist(), cuts[1:].tolist())):
            if need is not None and not need[i]:
                continue
            if j != i:
                out_v[i], out_a[i] = out_v[j], out_a[j]
                if nodes[j] in traces:
                    traces[node] = traces[nodes[j]]
            elif node in traces:
                trace, record = traces[node]
                out_v[i], out_a[i] = trace.value[record] / k, trace.action[record]
            else:
                out_v[i], out_a[i], trace = self._default_move(states[lo:hi], scenarios[lo:hi], depth)
                if trace is not None:
                    traces[node] = (trace, 0)
        return out_v, out_a

    def _init_bounds(self, nodes: range, twins: np.ndarray | None = None) -> None:
        """Bounds of new sibling nodes (consecutive rows of one expansion); ``twins`` as in
        :meth:`_default_moves` (default: none)."""
        t0 = time.perf_counter()
        cfg, k, lam, tree = self.config, self.config.scenarios, self.config.pruning, self.tree
        states, scenarios, cuts = tree.siblings(nodes)
        views = [BeliefNode(tree, i) for i in nodes] if self.guidance is not None else None
        guided = self.guidance.value(views) if views else None
        priors = self.guidance.prior(views) if views else None
        rows = slice(nodes.start, nodes.stop)
        uppers = np.add.reduceat(self.model.upper_bound(states), cuts[:-1]) / k
        twins = np.arange(len(nodes)) if twins is None else twins
        if guided is not None:
            values, actions = np.asarray(guided[0], float) * tree.bf[rows, WEIGHT], np.array(guided[1], np.int64)
            # A learned value above the node's upper bound is no lower bound: believed, it would
            # close the node (and, at the root, end the search) on the net's error alone.
            unvalued = np.isnan(values)
            over = values > uppers
            need = unvalued | over
            if need.any():
                fallback = self._default_moves(nodes, states, scenarios, cuts, twins, need=need)
                values[need], actions[need] = fallback[0][need], fallback[1][need]
                self.stats.overruled += int(over.sum())
                self.stats.unvalued += int(unvalued.sum())
        else:
            values, actions = self._default_moves(nodes, states, scenarios, cuts, twins)
        set_bounds(tree.bf, tree.bi, nodes.start, self.discounts, values, np.asarray(actions, np.int64), uppers, lam,
                   cfg.depth)
        if priors is not None:
            tree.prior[rows], tree.bi[rows, HAS_PRIOR] = priors, 1
        self.stats.nodes += len(nodes)
        self.stats.time_bounds += time.perf_counter() - t0

    # ---- tree operations ------------------------------------------------------------------
    def _expand(self, node: int) -> None:
        k, lam, tree = self.config.scenarios, self.config.pruning, self.tree
        states, scenarios = tree.particles(node)
        depth = int(tree.bi[node, DEPTH])
        t0 = time.perf_counter()
        nxt, rewards, obs, terminal = self.model.step_all(states, self.streams[depth, scenarios])
        self.stats.time_model += time.perf_counter() - t0
        step_rewards = self.discounts[depth] * (rewards.sum(1) / k) - lam
        states, scenarios, cuts, group_action, group_obs, alias, twins = _children(nxt, obs, terminal, scenarios)
        eager = not self.config.lazy
        new = tree.expand(node, step_rewards, states, scenarios, cuts, group_action, group_obs, k, eager)
        if len(new):
            self._inherit_rollout(node, new, group_action, group_obs, alias)
            if eager:
                self._init_bounds(new, twins)
            else:
                uppers = np.add.reduceat(self.model.upper_bound(states), cuts[:-1]) / k
                set_upper_bounds(tree.bf, tree.bi, new.start, len(new), self.discounts, uppers, lam)
        init_actions(tree.bf, tree.bi, tree.qf, tree.qi, node, lam, tree.n_actions)

    def _open(self, q: int) -> None:
        """Bound the children of a closed action node and back the bounds up."""
        tree, lam = self.tree, self.config.pruning
        self._init_bounds(range(int(tree.qi[q, Q_FIRST]), int(tree.qi[q, Q_END])))
        tree.qi[q, Q_OPEN] = 1
        update_action(tree.bf, tree.qf, tree.qi, q, lam)
        backup(tree.bf, tree.bi, tree.qf, tree.qi, int(tree.qi[q, Q_PARENT]), lam, tree.n_actions)

    def _inherit_rollout(self, node: int, new: range, group_action: np.ndarray, group_obs: np.ndarray,
                         alias: np.ndarray) -> None:
        """Hand the records of ``node``'s rollout trace to the children its default action leads
        to (the children of the first action with that action's outcome)."""
        traces = self.tree.traces
        if node not in traces:
            return
        trace, record = traces[node]
        kids = np.flatnonzero(trace.parent == record)
        by_obs = dict(zip(trace.obs[kids].tolist(), kids.tolist()))
        for g in np.flatnonzero(group_action == alias[trace.action[record]]).tolist():
            r = by_obs.get(int(group_obs[g]))
            if r is not None:
                traces[new[g]] = (trace, r)

    def _trial(self) -> int:
        """One trial; returns the depth it ended at."""
        tree, node, resume, taken = self.tree, 0, False, -1
        while True:
            node, stop = descend(tree.bf, tree.bi, tree.qf, tree.qi, tree.prior, node, resume, taken,
                                 *self._trial_params)
            if stop == ENDED:
                return int(tree.bi[node, DEPTH])
            if stop == CLOSED:
                self._open(node)
                node, taken = int(tree.qi[node, Q_PARENT]), node
            else:
                self._expand(node)
                taken = -1
            resume = True

    # ---- the search -----------------------------------------------------------------------
    def search(self, particles: np.ndarray, rng: np.random.Generator,
               allowed: np.ndarray | None = None) -> SearchResult:
        """Plan from a belief given as K equally weighted particles (K, D) (draw them with the
        belief's ``sample``); ``rng`` fills the scenarios' random streams.  ``allowed`` (A,)
        bool: the actions the final choice may take (a shield; the search itself sees them
        all); where none of the root's bounded actions is allowed, any may be taken."""
        cfg, n_actions = self.config, self.model.n_actions
        wall0, cpu0 = time.perf_counter(), time.process_time()
        self.stats = SearchStats()
        # Scenario k's number at depth d is streams[d, k]: time-major, so that a step of a node's
        # scenarios reads one contiguous row.
        self.streams = np.ascontiguousarray(rng.random((len(particles), cfg.depth + 1)).T)
        self.tree = tree = Tree(n_actions)
        particles, scenarios = np.asarray(particles), np.arange(len(particles))
        tree.add_root(particles, scenarios, len(particles) / cfg.scenarios)
        self._init_bounds(range(1))
        depths = []
        trials_cpu0, trials_wall0 = time.process_time(), time.perf_counter()
        next_check = 0.0  # wall seconds before which the CPU budget cannot be used up
        while tree.bf[0, UPPER] - tree.bf[0, LOWER] > 1e-6:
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
            depths.append(self._trial())
        update_belief(tree.bf, tree.bi, tree.qf, 0, n_actions)
        root = BeliefNode(tree, 0)
        action, children = root.default_action, root.children
        if allowed is not None and any(allowed[q.action] for q in children):
            children = [q for q in children if allowed[q.action]]
            if not allowed[action]:
                action = max(children, key=lambda q: q.lower).action
        if children and cfg.visit_bonus > 0:
            visits = max(root.visits, 1)
            action = max(children, key=lambda q: q.lower + cfg.visit_bonus * np.sqrt(q.visits / visits)).action
        elif children:
            best = max(children, key=lambda q: q.lower)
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
        return SearchResult(int(action), s, root, self.streams)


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
    :func:`_same_outcome`'s aliases, and for each group the first with the same particles
    (the group itself, or the same observation's group of the action it is an alias of)."""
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
    alias = _same_outcome(nxt, obs, terminal)
    first_group = np.full(n_actions + 1, g)
    for j in range(g - 1, -1, -1):
        first_group[group_action[j]] = j
    twins = np.empty(g, np.int64)
    for j in range(g):
        a = group_action[j]
        twins[j] = first_group[alias[a]] + j - first_group[a]
    return states[:m], scen[:m], cuts[:g + 1], group_action[:g], group_obs[:g], alias, twins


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
