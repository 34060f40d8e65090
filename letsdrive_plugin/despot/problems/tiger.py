"""Tiger (Kaelbling, Littman & Cassandra 1998): the smallest POMDP with a known answer."""
from __future__ import annotations

import numpy as np

from ..model import POMDP

LISTEN, OPEN_LEFT, OPEN_RIGHT = 0, 1, 2
NONE = 2


class Tiger(POMDP):
    """State (K, 1): 0 = tiger behind the left door, 1 = right.  Listening costs 1 and hears
    the tiger's side with probability ``accuracy``; opening the tiger-free door pays 10, the
    other -100; opening ends the episode."""

    n_actions = 3

    def __init__(self, accuracy: float = 0.85, discount: float = 0.95):
        self.accuracy = accuracy
        self.discount = discount

    def step(self, states, action, randoms):
        side = states[:, 0]
        k = len(states)
        if action == LISTEN:
            heard = np.where(randoms < self.accuracy, side, 1 - side)
            return states.copy(), np.full(k, -1.0), heard.astype(np.int64), np.zeros(k, bool)
        opened = 0 if action == OPEN_LEFT else 1
        rewards = np.where(side == opened, -100.0, 10.0)
        return states.copy(), rewards, np.full(k, NONE, np.int64), np.ones(k, bool)

    def upper_bound(self, states):
        return np.full(len(states), 10.0)

    def lower_bound(self, states):
        return np.full(len(states), -1.0 / (1.0 - self.discount)), LISTEN

    def observation_prob(self, states, action, obs):
        if action != LISTEN:
            return np.full(len(states), float(obs == NONE))
        return np.where(states[:, 0] == obs, self.accuracy, 1.0 - self.accuracy)

    def initial_particles(self) -> np.ndarray:
        return np.array([[0], [1]] * 50, np.int64)

    def initial_state(self, rng: np.random.Generator) -> np.ndarray:
        return np.array([[int(rng.integers(2))]], np.int64)
