"""Where a drive ends well: the car's goal region, shared by the simulator and the search.

A goal is a point at the end of the car's goal arm and the heading the car leaves along (the
arm's outward direction).  The rear axle reaches it within ``tolerance`` of the point (the
authors' 2 m), or by crossing the goal's line — through the point, across that heading — within
:data:`LINE_HALF_WIDTH` of it: the car has driven to the end of its route on the arm.  With the
disc alone, a joint-action planner that swerved around pedestrians standing on the goal passed
it 2-3 m aside and could not turn back before the map's edge (7 of 100 joint-pomdp drives left
the map that way; a search that counted passing aside a crash stood beside the goal instead).
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

# m either side of the goal along its line (our roads are at most 16 m wide); farther off, the
# car is not on the goal's arm.
LINE_HALF_WIDTH = 8.0


@njit(cache=True)
def goal_reached(x, y, gx, gy, heading, tolerance):
    """Whether a rear axle at (x, y) has reached the goal (gx, gy) left along ``heading`` (rad)."""
    dx, dy = x - gx, y - gy
    if math.hypot(dx, dy) <= tolerance:
        return True
    c, s = math.cos(heading), math.sin(heading)
    return dx * c + dy * s >= 0.0 and abs(dy * c - dx * s) <= LINE_HALF_WIDTH


def goal_gap(x: np.ndarray, y: np.ndarray, gx: float, gy: float, heading: float, tolerance: float) -> np.ndarray:
    """m from rear axles at (x, y) (arrays) to the goal region (0 inside): the nearer of the disc
    and the strip beyond the goal's line.  No step count to the goal can be smaller, so bounds
    built on it stay upper bounds."""
    dx, dy = x - gx, y - gy
    disc = np.maximum(np.hypot(dx, dy) - tolerance, 0.0)
    c, s = math.cos(heading), math.sin(heading)
    along, lateral = dx * c + dy * s, np.abs(dy * c - dx * s)
    return np.minimum(disc, np.hypot(np.maximum(-along, 0.0), np.maximum(lateral - LINE_HALF_WIDTH, 0.0)))
