"""One DESPOT trial on the array tree of :mod:`.tree`, compiled: descend by upper bound (plus
the PUCT prior bonus) and weighted excess uncertainty, prune blockers on the way, back up.

A trial stops at each unexpanded node it reaches, and at each closed action (a lazy search's
action whose children have no lower bounds yet) it takes, and returns it; the solver expands
the node or bounds the action's children (the model's work) and resumes the trial there.
"""
from __future__ import annotations

import math

from numba import njit

from .tree import (
    DEFAULT_VALUE,
    DEPTH,
    FIRST_ACTION,
    HAS_PRIOR,
    LOWER,
    PARENT,
    Q_END,
    Q_FIRST,
    Q_OPEN,
    Q_UPPER,
    Q_VISITS,
    UPPER,
    UTILITY,
    VISITS,
    WEIGHT,
    backup,
    parent_belief,
)

# What stopped a trial's descent (:func:`descend`'s second result).
ENDED, UNEXPANDED, CLOSED = range(3)


@njit(cache=True)
def weu(bf, node, xi):
    """Weighted excess uncertainty of ``node`` against the root's gap (row 0)."""
    return (bf[node, UPPER] - bf[node, LOWER]) - xi * bf[node, WEIGHT] * (bf[0, UPPER] - bf[0, LOWER])


@njit(cache=True)
def select_action(bf, bi, qf, qi, prior, node, n_actions, puct, ratio_form, visit_init, k):
    """The action node with the largest upper bound, plus c pi(a|b) sqrt(N(b) / (N(b,a) + 1))
    (``ratio_form``; else sqrt(N(b)) / (N(b,a) + 1)) in a guided search, with visit counts
    scaled by the node's scenario count (the first of equals)."""
    first = bi[node, FIRST_ACTION]
    guided = puct > 0 and bi[node, HAS_PRIOR] == 1
    if guided:
        n_b = max(bf[node, WEIGHT] * k, visit_init)
        big_n = (bi[node, VISITS] + visit_init) * n_b
    best, best_score = first, -math.inf
    for a in range(n_actions):
        q = first + a
        score = qf[q, Q_UPPER]
        if guided:
            small = (qi[q, Q_VISITS] + visit_init) * n_b + 1.0
            ratio = math.sqrt(big_n / small) if ratio_form else math.sqrt(big_n) / small
            score = qf[q, Q_UPPER] + puct * prior[node, a] * ratio * bf[node, WEIGHT]
        if score > best_score:
            best, best_score = q, score
    return best


@njit(cache=True)
def find_blocker(bf, bi, qi, node, lam):
    """The first node on the way up whose utility bound, less one lambda per action node
    from it down to ``node``, is no better than its default move; -1 if none."""
    count, cur = 1, node
    while cur >= 0:
        if bf[cur, UTILITY] - count * lam <= bf[cur, DEFAULT_VALUE]:
            return cur
        count += 1
        cur = parent_belief(bi, qi, cur)
    return -1


@njit(cache=True)
def collapse(bf, node):
    """Replace a subtree's bounds by the default move (blocker pruning)."""
    bf[node, LOWER] = bf[node, UPPER] = bf[node, UTILITY] = bf[node, DEFAULT_VALUE]


@njit(cache=True)
def exploit_blockers(bf, bi, qf, qi, node, lam, n_actions):
    cur = node
    while cur >= 0:
        blocker = find_blocker(bf, bi, qi, cur, lam)
        if blocker < 0:
            return
        q = bi[cur, PARENT]
        if q < 0 or blocker == cur:
            collapse(bf, cur)
        else:
            for sibling in range(qi[q, Q_FIRST], qi[q, Q_END]):
                collapse(bf, sibling)
        backup(bf, bi, qf, qi, cur, lam, n_actions)
        cur = parent_belief(bi, qi, cur)


@njit(cache=True)
def descend(bf, bi, qf, qi, prior, node, resume, taken, n_actions, xi, lam, max_depth, puct, ratio_form, visit_init,
            k):
    """Run a trial from ``node`` (the root, or with ``resume`` the belief node where it stopped
    last, and there the action node ``taken`` if it is not -1: a closed action it took, bounded
    since).  Returns (node, UNEXPANDED) at an unexpanded node, (action node, CLOSED) at a closed
    action, or (the node the trial ended at, ENDED) after backing it up."""
    while True:
        if not resume:
            bi[node, VISITS] += 1
            if lam > 0:
                exploit_blockers(bf, bi, qf, qi, node, lam, n_actions)
            if bf[node, UPPER] - bf[node, LOWER] <= 0:
                break
            if bi[node, FIRST_ACTION] < 0:
                return node, UNEXPANDED
        resume = False
        # A trial keeps the action it chose by its optimistic bound once that is bounded: were it
        # chosen again, a node whose children's upper bounds only drop on bounding (the depth
        # limit's) would have all its actions bounded in turn.
        q = taken if taken >= 0 else select_action(bf, bi, qf, qi, prior, node, n_actions, puct, ratio_form,
                                                    visit_init, k)
        taken = -1
        if qi[q, Q_OPEN] == 0:
            return q, CLOSED
        qi[q, Q_VISITS] += 1
        if qi[q, Q_FIRST] == qi[q, Q_END]:
            break
        child, best = qi[q, Q_FIRST], weu(bf, qi[q, Q_FIRST], xi)
        for b in range(qi[q, Q_FIRST] + 1, qi[q, Q_END]):
            score = weu(bf, b, xi)
            if score > best:
                child, best = b, score
        node = child
        if bi[node, DEPTH] >= max_depth or best <= 0:
            break
    backup(bf, bi, qf, qi, node, lam, n_actions)
    return node, ENDED
