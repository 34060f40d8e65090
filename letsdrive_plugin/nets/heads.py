"""Where the networks' outputs meet the joint-action search (``authors-code-facts.md`` §3.3).

- Steering is learned as :data:`STEER_BINS` classes of 5 degrees over +-35 degrees
  (:func:`steer_bins` labels an angle); the 15 joint steering values sit on the bins' edges,
  so a value's probability is the mean of its two neighbouring bins (an edge value: half its
  one bin), plus a floor of 0.1 / 14, renormalised.
- Acceleration is learned as the three actions Maintain / Accelerate / Decelerate (our ids).
- The prior of joint action ``steer_index * 3 + acc_id`` is P(steer) x P(acc).
- The value head learns the undiscounted return to the end of the drive divided by
  :data:`VALUE_SCALE` (the authors' ``value_normalizer``).
"""
from __future__ import annotations

import numpy as np

STEER_BINS = 14  # the authors' steering classes (5 degrees each)
N_ACCEL = 3  # Maintain, Accelerate, Decelerate
VALUE_SCALE = 10.0
SPEED_SCALE = 1.5  # m/s, the car's top speed: a net's speed input is speed / SPEED_SCALE
STEER_FLOOR = 0.1 / STEER_BINS


def steer_bins(steer: np.ndarray, max_steer: float) -> np.ndarray:
    """Class of each front-wheel angle (rad) among ``STEER_BINS`` equal bins over +-max_steer."""
    k = np.floor((np.asarray(steer) / max_steer + 1.0) * STEER_BINS / 2.0)
    return np.clip(k, 0, STEER_BINS - 1).astype(np.int8)


def _softmax(logits: np.ndarray) -> np.ndarray:
    z = np.exp(logits - logits.max(axis=-1, keepdims=True))
    return z / z.sum(axis=-1, keepdims=True)


def steering_values(bin_probs: np.ndarray) -> np.ndarray:
    """(B, 15) probabilities of the joint steering values from (B, 14) bin probabilities."""
    p = np.asarray(bin_probs, float)
    padded = np.concatenate([np.zeros_like(p[:, :1]), p, np.zeros_like(p[:, :1])], axis=1)
    edges = 0.5 * (padded[:, :-1] + padded[:, 1:]) + STEER_FLOOR
    return edges / edges.sum(axis=1, keepdims=True)


def joint_prior(steer_logits: np.ndarray, accel_logits: np.ndarray) -> np.ndarray:
    """(B, 45) prior over the joint actions (index steering x 3 + acceleration id) from the
    policy head's (B, 14) steering and (B, 3) acceleration logits."""
    steer = steering_values(_softmax(np.asarray(steer_logits, float)))
    accel = _softmax(np.asarray(accel_logits, float))
    return (steer[:, :, None] * accel[:, None, :]).reshape(len(steer), -1)
