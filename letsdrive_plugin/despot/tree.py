"""The sparse belief tree: belief nodes (V) branch on every action into Q nodes, which branch
only on the observations their scenarios produced.

Parents are held weakly, so a tree has no reference cycles: it is freed as soon as its root is
dropped, without Python's cyclic collector (and a deep node outlives its root only detached).

All bounds are *weighted and discounted*: a node's value is the sum over its scenarios of
weight (1/K each) times the value discounted to the root, so a node's bounds add up over its
children, and the root's are the expected value.
"""
from __future__ import annotations

import weakref

import numpy as np


class BeliefNode:
    """A node of the tree holding the scenarios that reach it.

    states: (k, D) particles; scenarios: (k,) their indices into the K random streams;
    weight: fraction of the K scenarios here; depth: 0 at the root.
    lower, upper: bounds; utility_upper: the upper bound without the lambda charges (for
    blocker pruning); default_value / default_action: the default policy's move.
    prior: (A,) action prior of a guided search, if any.  visits: trials through this node.
    trace: (RolloutTrace, record) of the default-policy rollout this node's lower bound came
    from, if the model records its rollouts.
    """

    __slots__ = ("states", "scenarios", "weight", "depth", "_parent", "obs", "children", "lower", "upper",
                 "utility_upper", "default_value", "default_action", "prior", "visits", "trace", "__weakref__")

    def __init__(self, states, scenarios, weight, depth, parent=None, obs=None):
        self.states = states
        self.scenarios = scenarios
        self.weight = weight
        self.depth = depth
        self._parent = weakref.ref(parent) if parent is not None else None
        self.obs = obs
        self.children: list[ActionNode] | None = None
        self.lower = self.upper = self.utility_upper = 0.0
        self.default_value = 0.0
        self.default_action = 0
        self.prior: np.ndarray | None = None
        self.visits = 0
        self.trace = None

    @property
    def parent(self) -> ActionNode | None:
        return self._parent() if self._parent is not None else None

    @property
    def gap(self) -> float:
        return self.upper - self.lower

    def history(self) -> list[tuple[int, int]]:
        """(action, observation) pairs from the root to this node."""
        out, node = [], self
        while node.parent is not None:
            out.append((node.parent.action, node.obs))
            node = node.parent.parent
        return out[::-1]

    def collapse(self) -> None:
        """Replace the subtree's bounds by the default move (blocker pruning)."""
        self.lower = self.upper = self.utility_upper = self.default_value


class ActionNode:
    """Action ``action`` taken at ``parent``: its step reward (weighted, discounted, minus
    lambda), bounds, and the belief children by observation."""

    __slots__ = ("_parent", "action", "step_reward", "children", "lower", "upper", "utility_upper", "visits",
                 "__weakref__")

    def __init__(self, parent: BeliefNode, action: int, step_reward: float):
        self._parent = weakref.ref(parent)
        self.action = action
        self.step_reward = step_reward
        self.children: dict[int, BeliefNode] = {}
        self.lower = self.upper = self.utility_upper = 0.0
        self.visits = 0

    @property
    def parent(self) -> BeliefNode:
        return self._parent()


def update_action(q: ActionNode, lam: float) -> None:
    """Back up an action node from its children; bounds only ever tighten."""
    lower = upper = q.step_reward
    utility = q.step_reward + lam
    for b in q.children.values():
        lower += b.lower
        upper += b.upper
        utility += b.utility_upper
    q.lower = max(q.lower, lower)
    q.upper = min(q.upper, upper)
    q.utility_upper = min(q.utility_upper, utility)


def update_belief(b: BeliefNode) -> None:
    """Back up a belief node: the best action, or the default move if that is better."""
    if b.children is None:
        return
    lower = max([b.default_value] + [q.lower for q in b.children])
    upper = max([b.default_value] + [q.upper for q in b.children])
    utility = max(q.utility_upper for q in b.children)
    b.lower = max(b.lower, lower)
    b.upper = min(b.upper, upper)
    b.utility_upper = min(b.utility_upper, utility)


def backup(b: BeliefNode, lam: float) -> None:
    """Update ``b`` and every ancestor up to the root.  ``b`` itself first, as the authors'
    ``Backup`` does: a node just collapsed by blocker pruning takes back the lower bound its
    actions have already proved, so pruning stops exploration without forgetting a better plan."""
    update_belief(b)
    while b.parent is not None:
        q = b.parent
        update_action(q, lam)
        b = q.parent
        update_belief(b)
