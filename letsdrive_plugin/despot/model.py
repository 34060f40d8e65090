"""The POMDP interface DESPOT searches.  It knows nothing about driving.

A *particle set* is a 2-D array ``states`` of shape (K, D): one row per particle, one column per
state variable (any numeric dtype).  Every hook works on a whole set at once, so a model steps
all K particles of a belief node for one action in one compiled (numba) call.
"""
from __future__ import annotations

from abc import ABC, abstractmethod
from typing import NamedTuple

import numpy as np
from numba import njit


class POMDP(ABC):
    """A POMDP for :class:`~letsdrive_plugin.despot.solver.Despot`.

    n_actions: actions are ``0 .. n_actions - 1``.  discount: gamma in (0, 1].
    """

    n_actions: int
    discount: float

    @abstractmethod
    def step(self, states: np.ndarray, action: int, randoms: np.ndarray
             ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Determinised step of every particle.

        states: (K, D).  randoms: (K,) uniforms in [0, 1), one per particle: the same number
        must give the same outcome.  Returns next states (K, D), rewards (K,) float64,
        observations (K,) int64 and terminal flags (K,) bool.
        """

    def step_all(self, states: np.ndarray, randoms: np.ndarray
                 ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Every action's :meth:`step` of the same particles, as one expansion needs them:
        next states (A, K, D), rewards (A, K), observations (A, K), terminal flags (A, K).
        Override with one compiled call where a model's steps are cheap."""
        steps = [self.step(states, a, randoms) for a in range(self.n_actions)]
        return tuple(np.stack(part) for part in zip(*steps))

    @abstractmethod
    def upper_bound(self, states: np.ndarray) -> np.ndarray:
        """(K,) upper bounds on each particle's optimal value (undiscounted from now)."""

    @abstractmethod
    def lower_bound(self, states: np.ndarray) -> tuple[np.ndarray, int]:
        """Closed-form lower bound: (K,) values achievable from each particle, and the action
        achieving them (the default move).  The action may not depend on which particles are
        passed: the solver evaluates all new nodes of an expansion in one call."""

    def default_action(self, states: np.ndarray, weights: np.ndarray) -> int:
        """Action of the rollout (default) policy for a particle set.  A model that does not
        override this has no rollout: its closed-form :meth:`lower_bound` is the node's lower
        bound, and the rollouts' leaves are valued with it either way."""
        raise NotImplementedError

    def rollout(self, states: np.ndarray, streams: np.ndarray, scenarios: np.ndarray, depth: int,
                horizon: int) -> tuple[float, int] | RolloutTrace | None:
        """Optional compiled form of the default-policy rollout: the sum over the k particles of
        their discounted values (the closed-form bound added where a rollout stops) and the
        first action, or the whole :class:`RolloutTrace`.
        Particle i is scenario ``scenarios[i]``; its random number t steps on is
        ``streams[depth + t, scenarios[i]]`` (streams (D + 1, K), time-major, read in place
        rather than copied); the rollout runs at most ``horizon`` steps.  It must behave as the solver's
        generic rollout, which is used when this returns None."""
        return None

    def observation_prob(self, states: np.ndarray, action: int, obs: int) -> np.ndarray:
        """(K,) likelihood of ``obs`` after ``action`` led to ``states``; needed only by
        :class:`~letsdrive_plugin.despot.belief.ParticleBelief` between searches."""
        raise NotImplementedError(f"{type(self).__name__} has no observation_prob for a particle filter")


class RolloutTrace(NamedTuple):
    """A default-policy rollout recorded per history it went through.  The generic rollout
    plays one action for a group of particles with one history, so a group's part of the
    rollout is exactly the rollout of the belief node that history leads to: the search takes
    those nodes' lower bounds from here instead of rolling out again.

    Record 0 is the particle set rolled out; record j > 0 is the group split off by
    observation ``obs[j]`` one step after record ``parent[j]``'s group (parent < j).
    ``value[j]``: the sum over the group's particles of their values discounted to the group's
    step (the closed-form bound added where the rollout stopped); ``action[j]``: the default
    action for the group.  All arrays (n,)."""

    parent: np.ndarray
    obs: np.ndarray
    value: np.ndarray
    action: np.ndarray


class StateTable:
    """A precomputed value per state of a model whose state variables are small integers:
    column ``columns[j]`` of a particle indexes axis j of ``table``.  Looked up for a whole
    particle set in one compiled call (a bound hook's cost at every new node)."""

    def __init__(self, table: np.ndarray, columns: tuple[int, ...] | None = None):
        table = np.ascontiguousarray(table, float)
        columns = tuple(range(table.ndim)) if columns is None else tuple(columns)
        if len(columns) != table.ndim:
            raise ValueError("StateTable: one column per table axis")
        self.flat = table.ravel()
        self.strides = np.zeros(max(columns) + 1, np.int64)
        for axis, col in enumerate(columns):
            self.strides[col] = table.strides[axis] // table.itemsize

    def __call__(self, states: np.ndarray) -> np.ndarray:
        """(K,) values of the particles (K, D)."""
        return _lookup(self.flat, self.strides, states)


@njit(cache=True)
def _lookup(flat, strides, states):
    out = np.empty(states.shape[0])
    for i in range(states.shape[0]):
        at = 0
        for j in range(len(strides)):
            at += states[i, j] * strides[j]
        out[i] = flat[at]
    return out
