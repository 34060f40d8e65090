"""A generic weighted particle filter, the belief the classic benchmarks are run with."""
from __future__ import annotations

import numpy as np

from .model import POMDP


def systematic_resample(weights: np.ndarray, n: int, rng: np.random.Generator) -> np.ndarray:
    """``n`` indices drawn by systematic resampling of normalised ``weights``."""
    positions = (rng.random() + np.arange(n)) / n
    return np.minimum(np.searchsorted(np.cumsum(weights), positions), len(weights) - 1)


class ParticleBelief:
    """Particles (N, D) with weights.  :meth:`update` steps every particle with a fresh random
    number, weights it by the observation's likelihood, drops terminal or impossible ones and
    resamples back to N when the effective sample size falls below N/2.  If every particle
    dies, it restarts from the initial particles and replays the history.

    The initial particles are shuffled once: problems list them in order (every state, tiled),
    and systematic resampling of an ordered list draws evenly spaced, hence repeated, states
    (Tag's first 500 scenarios would be 125 states four times); the authors' filter shuffles
    too."""

    def __init__(self, model: POMDP, particles: np.ndarray, rng: np.random.Generator):
        self.model = model
        self.initial = rng.permutation(np.asarray(particles))
        self.rng = rng
        self.particles = self.initial.copy()
        self.weights = np.full(len(self.particles), 1.0 / len(self.particles))
        self.history: list[tuple[int, int]] = []

    def sample(self, k: int, rng: np.random.Generator) -> np.ndarray:
        """``k`` equally weighted particles (systematic resampling, then shuffled)."""
        idx = systematic_resample(self.weights, k, rng)
        rng.shuffle(idx)
        return self.particles[idx]

    def _filter(self, particles, weights, action, obs):
        nxt, _, _, terminal = self.model.step(particles, action, self.rng.random(len(particles)))
        w = weights * self.model.observation_prob(nxt, action, obs) * ~terminal
        return nxt[w > 0], w[w > 0]

    def update(self, action: int, obs: int) -> None:
        self.history.append((action, obs))
        n = len(self.initial)
        particles, weights = self._filter(self.particles, self.weights, action, obs)
        if not len(particles):
            particles, weights = self.initial.copy(), np.full(n, 1.0 / n)
            for a, o in self.history:
                particles, weights = self._filter(particles, weights, a, o)
                if not len(particles):
                    return  # history impossible under the model: keep the old belief
        weights = weights / weights.sum()
        if 1.0 / np.sum(weights ** 2) < n / 2 or len(particles) < n:
            idx = systematic_resample(weights, n, self.rng)
            particles, weights = particles[idx], np.full(n, 1.0 / n)
        self.particles, self.weights = particles, weights
