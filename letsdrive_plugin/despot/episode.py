"""Run a POMDP episode with DESPOT planning and a particle filter, as the authors' evaluator."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .belief import ParticleBelief
from .solver import Despot, DespotConfig


@dataclass
class EpisodeResult:
    discounted_return: float
    undiscounted_return: float
    steps: int
    trials_per_step: float
    decision_wall_s: float


def run_episode(model, config: DespotConfig, seed: int, max_steps: int = 90, guidance=None) -> EpisodeResult:
    """One episode from a true start state drawn from the initial distribution; rewards are
    discounted from gamma^0 on the first step."""
    rng_world, rng_belief, rng_search = (np.random.default_rng(s) for s in np.random.SeedSequence(seed).spawn(3))
    state = model.initial_state(rng_world)
    belief = ParticleBelief(model, model.initial_particles(), rng_belief)
    solver = Despot(model, config, guidance)
    disc_ret = ret = 0.0
    trials, wall = [], []
    steps = 0
    for t in range(max_steps):
        result = solver.search(belief.sample(config.scenarios, rng_search), rng_search)
        trials.append(result.stats.trials)
        wall.append(result.stats.time_total)
        state, reward, obs, terminal = model.step(state, result.action, rng_world.random(1))
        disc_ret += model.discount ** t * float(reward[0])
        ret += float(reward[0])
        steps = t + 1
        if terminal[0]:
            break
        belief.update(result.action, int(obs[0]))
    return EpisodeResult(disc_ret, ret, steps, float(np.mean(trials)), float(np.mean(wall)))
