"""The particle layout of the crowd-driving POMDP, defined once.

A particle is one float row of ``width(n_peds)`` = 5 + 5 N columns: the car's block, then one
block per pedestrian slot (the N nearest pedestrians).  Every reader and writer — the compiled
transition, bounds and default policy, the belief's scenario sampler, the history images —
indexes rows through these names.
"""
from __future__ import annotations

import numpy as np

# The car's block: rear axle x, y (m), yaw (rad), speed (m/s), nearest intended-path index.
CAR_COLUMNS = ("x", "y", "yaw", "v", "path_index")
CAR_X, CAR_Y, CAR_YAW, CAR_V, CAR_PATH_INDEX = range(len(CAR_COLUMNS))
CAR_COLS = len(CAR_COLUMNS)
# A pedestrian's block: x, y (m), walking speed (m/s), intention (goal index, the map's stop
# index, or EMPTY), mode (ATTENTIVE or DISTRACTED).
PED_COLUMNS = ("x", "y", "speed", "intention", "mode")
PED_X, PED_Y, PED_SPEED, PED_INTENTION, PED_MODE = range(len(PED_COLUMNS))
PED_COLS = len(PED_COLUMNS)
EMPTY = -1  # the intention of an empty slot
ATTENTIVE, DISTRACTED = 0, 1  # modes: attentive pedestrians yield to the car, distracted ones do not


def ped_base(j: int) -> int:
    """The first column of pedestrian slot ``j``."""
    return CAR_COLS + PED_COLS * j


def width(n_peds: int) -> int:
    """Columns of a particle with ``n_peds`` pedestrian slots."""
    return CAR_COLS + PED_COLS * n_peds


def empty_states(k: int, n_peds: int) -> np.ndarray:
    """(k, width) particles with every pedestrian slot empty."""
    states = np.zeros((k, width(n_peds)))
    states[:, CAR_COLS + PED_INTENTION::PED_COLS] = EMPTY
    return states


def state_history(rows: np.ndarray, n_peds: int) -> tuple[np.ndarray, np.ndarray]:
    """A particle's history for the history images (:mod:`letsdrive_plugin.features.raster`):
    ``rows`` (T, D) its states at a tree node and the node's ancestors, newest first; returns
    (T, 3) car poses and (T, n_peds, 2) pedestrian positions, empty slots as inf (absent)."""
    rows = np.asarray(rows, float)
    peds = rows[:, CAR_COLS:width(n_peds)].reshape(len(rows), n_peds, PED_COLS)
    pos = peds[..., PED_X:PED_Y + 1].copy()
    pos[peds[..., PED_INTENTION] == EMPTY] = np.inf
    return rows[:, CAR_X:CAR_YAW + 1].copy(), pos
