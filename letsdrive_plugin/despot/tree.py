"""The sparse belief tree: belief nodes (V) branch on every action into action nodes (Q), which
branch only on the observations their scenarios produced.

The tree lives in a few arrays, one row per node, so that a trial's descent, blocker pruning
and back-ups run compiled (:mod:`.trial`) and Python only steps the model at new leaves.  A
belief node's A action nodes are consecutive rows, and so are an action node's belief
children (in increasing observation order): an expansion writes all of them at once.
:class:`BeliefNode` and :class:`ActionNode` are read-only views of rows, for guidance and
inspection.

All bounds are *weighted and discounted*: a node's value is the sum over its scenarios of
weight (1/K each) times the value discounted to the root, so a node's bounds add up over its
children, and the root's are the expected value.
"""
from __future__ import annotations

import numpy as np
from numba import njit

# Belief-node columns.  Floats: bounds, the bound without lambda charges (for blocker pruning),
# the default move's value, the fraction of the K scenarios at the node.
LOWER, UPPER, UTILITY, DEFAULT_VALUE, WEIGHT = range(5)
# Ints: depth (0 at the root); the action node above (-1 at the root) and the observation that
# led here; trials through the node; its first action node (-1 until expanded); the default
# move; whether it has a prior row; where its particles are (block, start, end).
DEPTH, PARENT, OBS, VISITS, FIRST_ACTION, DEFAULT_ACTION, HAS_PRIOR, BLOCK, START, END = range(10)
# Action-node columns.  Floats: bounds, utility bound, step reward (weighted, discounted, minus
# lambda).  Ints: the belief node above, the range of belief children, trials through it,
# whether its children have their lower bounds yet (a lazy search gives them on first use).
Q_LOWER, Q_UPPER, Q_UTILITY, Q_REWARD = range(4)
Q_PARENT, Q_FIRST, Q_END, Q_VISITS, Q_OPEN = range(5)


class Tree:
    """The rows of one search's tree.  ``blocks`` holds the particle arrays, (states (m, D),
    scenarios (m,)) per expansion; a node's particles are ``start:end`` of its block."""

    def __init__(self, n_actions: int, capacity: int = 1024):
        self.n_actions = n_actions
        self.bf = np.zeros((capacity, 5))
        self.bi = np.zeros((capacity, 10), np.int64)
        self.qf = np.zeros((capacity, 4))
        self.qi = np.zeros((capacity, 5), np.int64)
        self.prior = np.zeros((capacity, n_actions))
        self.n_beliefs = self.n_actions_used = 0
        self.blocks: list[tuple[np.ndarray, np.ndarray]] = []
        self.traces: dict[int, tuple] = {}  # node -> (RolloutTrace, record) its lower bound came from

    def reserve(self, beliefs: int, actions: int) -> None:
        """Room for that many more rows of each kind."""
        if self.n_beliefs + beliefs > len(self.bf):
            size = max(2 * len(self.bf), self.n_beliefs + beliefs)
            self.bf, self.bi, self.prior = (_grown(a, size) for a in (self.bf, self.bi, self.prior))
        if self.n_actions_used + actions > len(self.qf):
            size = max(2 * len(self.qf), self.n_actions_used + actions)
            self.qf, self.qi = _grown(self.qf, size), _grown(self.qi, size)

    def add_root(self, states: np.ndarray, scenarios: np.ndarray, weight: float) -> None:
        """Row 0: the belief searched from."""
        self.blocks.append((states, scenarios))
        self.bf[0, WEIGHT] = weight
        self.bi[0] = (0, -1, 0, 0, -1, 0, 0, 0, 0, len(states))
        self.n_beliefs = 1

    def expand(self, node: int, step_rewards: np.ndarray, states: np.ndarray, scenarios: np.ndarray,
               cuts: np.ndarray, group_action: np.ndarray, group_obs: np.ndarray, k: int, opened: bool = True) -> range:
        """Write ``node``'s action nodes and their belief children (groups of particles
        ``cuts[j]:cuts[j + 1]`` of ``states``, in action then observation order); returns the
        new belief nodes' rows.  ``opened``: the children's lower bounds come now (else each
        action with children stays closed until the search bounds them)."""
        groups = len(group_action)
        self.reserve(groups, self.n_actions)
        self.blocks.append((states, scenarios))
        first = self.n_beliefs
        _write_expansion(self.bf, self.bi, self.qf, self.qi, node, self.n_actions_used, first, len(self.blocks) - 1,
                         step_rewards, cuts, group_action, group_obs, k, opened)
        self.n_actions_used += self.n_actions
        self.n_beliefs += groups
        return range(first, first + groups)

    def particles(self, node: int) -> tuple[np.ndarray, np.ndarray]:
        """(k, D) states and (k,) scenario indices of a belief node."""
        block, start, end = self.bi[node, BLOCK:END + 1]
        states, scenarios = self.blocks[block]
        return states[start:end], scenarios[start:end]

    def siblings(self, nodes: range) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The particles of consecutive belief nodes of one expansion: (m, D) states, (m,)
        scenarios and the node boundaries (n + 1,) in them."""
        block = self.bi[nodes.start, BLOCK]
        starts = self.bi[nodes.start:nodes.stop, START]
        lo, hi = starts[0], self.bi[nodes.stop - 1, END]
        states, scenarios = self.blocks[block]
        return states[lo:hi], scenarios[lo:hi], np.append(starts, hi) - lo


def _grown(a: np.ndarray, rows: int) -> np.ndarray:
    out = np.zeros((rows,) + a.shape[1:], a.dtype)
    out[:len(a)] = a
    return out


@njit(cache=True)
def _write_expansion(bf, bi, qf, qi, node, first_q, first_b, block, step_rewards, cuts, group_action, group_obs, k,
                     opened):
    depth = bi[node, DEPTH]
    bi[node, FIRST_ACTION] = first_q
    for a in range(len(step_rewards)):
        q = first_q + a
        qf[q, Q_REWARD] = step_rewards[a]
        qi[q, Q_PARENT], qi[q, Q_VISITS], qi[q, Q_OPEN] = node, 0, 1
        qi[q, Q_FIRST] = qi[q, Q_END] = first_b
    for g in range(len(group_action)):
        b, q = first_b + g, first_q + group_action[g]
        bf[b, WEIGHT] = (cuts[g + 1] - cuts[g]) / k
        bi[b, DEPTH], bi[b, PARENT], bi[b, OBS], bi[b, VISITS] = depth + 1, q, group_obs[g], 0
        bi[b, FIRST_ACTION], bi[b, HAS_PRIOR] = -1, 0
        bi[b, BLOCK], bi[b, START], bi[b, END] = block, cuts[g], cuts[g + 1]
        if qi[q, Q_END] == first_b:  # groups come by action: the action's first child
            qi[q, Q_FIRST] = b
        qi[q, Q_END] = b + 1
        qi[q, Q_OPEN] = opened


@njit(cache=True)
def set_bounds(bf, bi, first, discounts, values, actions, uppers, lam, max_depth):
    """Bounds of new nodes ``first``, ``first + 1``, ...: the default move's weighted values
    and the upper bounds (each (n,), undiscounted to the nodes), the default actions (n,)."""
    for i in range(len(values)):
        b = first + i
        disc = discounts[bi[b, DEPTH]]
        bf[b, DEFAULT_VALUE] = bf[b, LOWER] = disc * values[i]
        bf[b, UTILITY] = disc * uppers[i]
        # The utility bound stays either way: blockers are judged on it.
        bf[b, UPPER] = bf[b, UTILITY] - lam
        if bf[b, UPPER] < bf[b, LOWER] or bi[b, DEPTH] >= max_depth - 1:
            bf[b, UPPER] = bf[b, LOWER]
        bi[b, DEFAULT_ACTION] = actions[i]


@njit(cache=True)
def set_upper_bounds(bf, bi, first, n, discounts, uppers, lam):
    """Upper bounds only (``uppers`` (n,), undiscounted to the nodes) of new nodes whose lower
    bounds come later (-inf until then)."""
    for i in range(n):
        b = first + i
        bf[b, UTILITY] = discounts[bi[b, DEPTH]] * uppers[i]
        bf[b, UPPER] = bf[b, UTILITY] - lam
        bf[b, LOWER] = bf[b, DEFAULT_VALUE] = -np.inf
        bi[b, DEFAULT_ACTION] = 0


@njit(cache=True)
def parent_belief(bi, qi, node):
    """The belief node above ``node``'s action node, or -1 at the root."""
    q = bi[node, PARENT]
    return qi[q, Q_PARENT] if q >= 0 else -1


@njit(cache=True)
def update_action(bf, qf, qi, q, lam):
    """Back up an action node from its children; bounds only ever tighten."""
    lower = upper = qf[q, Q_REWARD]
    utility = qf[q, Q_REWARD] + lam
    for b in range(qi[q, Q_FIRST], qi[q, Q_END]):
        lower += bf[b, LOWER]
        upper += bf[b, UPPER]
        utility += bf[b, UTILITY]
    qf[q, Q_LOWER] = max(qf[q, Q_LOWER], lower)
    qf[q, Q_UPPER] = min(qf[q, Q_UPPER], upper)
    qf[q, Q_UTILITY] = min(qf[q, Q_UTILITY], utility)


@njit(cache=True)
def update_belief(bf, bi, qf, node, n_actions):
    """Back up a belief node: the best action, or the default move if that is better."""
    first = bi[node, FIRST_ACTION]
    if first < 0:
        return
    lower = upper = bf[node, DEFAULT_VALUE]
    utility = -np.inf
    for q in range(first, first + n_actions):
        lower = max(lower, qf[q, Q_LOWER])
        upper = max(upper, qf[q, Q_UPPER])
        utility = max(utility, qf[q, Q_UTILITY])
    bf[node, LOWER] = max(bf[node, LOWER], lower)
    bf[node, UPPER] = min(bf[node, UPPER], upper)
    bf[node, UTILITY] = min(bf[node, UTILITY], utility)


@njit(cache=True)
def backup(bf, bi, qf, qi, node, lam, n_actions):
    """Update ``node`` and every ancestor up to the root.  ``node`` itself first, as the
    authors' ``Backup`` does: a node just collapsed by blocker pruning takes back the lower
    bound its actions have already proved, so pruning stops exploration without forgetting a
    better plan."""
    update_belief(bf, bi, qf, node, n_actions)
    while bi[node, PARENT] >= 0:
        q = bi[node, PARENT]
        update_action(bf, qf, qi, q, lam)
        node = qi[q, Q_PARENT]
        update_belief(bf, bi, qf, node, n_actions)


@njit(cache=True)
def init_actions(bf, bi, qf, qi, node, lam, n_actions):
    """Bounds of a just expanded node's action nodes, from their children's."""
    for q in range(bi[node, FIRST_ACTION], bi[node, FIRST_ACTION] + n_actions):
        qf[q, Q_LOWER], qf[q, Q_UPPER], qf[q, Q_UTILITY] = -np.inf, np.inf, np.inf
        update_action(bf, qf, qi, q, lam)


class BeliefNode:
    """A view of belief node ``index`` of a :class:`Tree` (read-only: the search owns the rows)."""

    __slots__ = ("tree", "index")

    def __init__(self, tree: Tree, index: int):
        self.tree, self.index = tree, index

    def _f(self, col: int) -> float:
        return float(self.tree.bf[self.index, col])

    def _i(self, col: int) -> int:
        return int(self.tree.bi[self.index, col])

    lower = property(lambda self: self._f(LOWER))
    upper = property(lambda self: self._f(UPPER))
    utility_upper = property(lambda self: self._f(UTILITY))
    default_value = property(lambda self: self._f(DEFAULT_VALUE))
    weight = property(lambda self: self._f(WEIGHT))
    depth = property(lambda self: self._i(DEPTH))
    obs = property(lambda self: self._i(OBS) if self._i(PARENT) >= 0 else None)
    visits = property(lambda self: self._i(VISITS))
    default_action = property(lambda self: self._i(DEFAULT_ACTION))
    states = property(lambda self: self.tree.particles(self.index)[0])
    scenarios = property(lambda self: self.tree.particles(self.index)[1])

    @property
    def gap(self) -> float:
        return self.upper - self.lower

    @property
    def prior(self) -> np.ndarray | None:
        """(A,) action prior of a guided search, if any."""
        return self.tree.prior[self.index] if self._i(HAS_PRIOR) else None

    @property
    def parent(self) -> ActionNode | None:
        q = self._i(PARENT)
        return ActionNode(self.tree, q) if q >= 0 else None

    @property
    def children(self) -> list[ActionNode] | None:
        """The A action nodes, or None before expansion."""
        first = self._i(FIRST_ACTION)
        return None if first < 0 else [ActionNode(self.tree, q) for q in range(first, first + self.tree.n_actions)]

    def history(self) -> list[tuple[int, int]]:
        """(action, observation) pairs from the root to this node."""
        out, node = [], self
        while node.parent is not None:
            out.append((node.parent.action, node.obs))
            node = node.parent.parent
        return out[::-1]


class ActionNode:
    """A view of action node ``index``: an action taken at ``parent``, its step reward
    (weighted, discounted, minus lambda), bounds, and its belief children by observation."""

    __slots__ = ("tree", "index")

    def __init__(self, tree: Tree, index: int):
        self.tree, self.index = tree, index

    lower = property(lambda self: float(self.tree.qf[self.index, Q_LOWER]))
    upper = property(lambda self: float(self.tree.qf[self.index, Q_UPPER]))
    utility_upper = property(lambda self: float(self.tree.qf[self.index, Q_UTILITY]))
    step_reward = property(lambda self: float(self.tree.qf[self.index, Q_REWARD]))
    visits = property(lambda self: int(self.tree.qi[self.index, Q_VISITS]))
    opened = property(lambda self: bool(self.tree.qi[self.index, Q_OPEN]))

    @property
    def parent(self) -> BeliefNode:
        return BeliefNode(self.tree, int(self.tree.qi[self.index, Q_PARENT]))

    @property
    def action(self) -> int:
        return self.index - int(self.tree.bi[self.tree.qi[self.index, Q_PARENT], FIRST_ACTION])

    @property
    def children(self) -> dict[int, BeliefNode]:
        first, end = self.tree.qi[self.index, Q_FIRST:Q_END + 1]
        return {int(self.tree.bi[b, OBS]): BeliefNode(self.tree, b) for b in range(first, end)}
