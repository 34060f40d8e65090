"""Line of sight on the clearance field and roadmap routing (compiled with numba).

Agents (pedestrians and the NH-PORCA car) head straight for their goal when they can see
it with enough clearance, and otherwise for the roadmap node that minimises the remaining
road distance; this keeps ORCA agents out of the local minima at building corners.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit


@njit(cache=True)
def clearance_lookup(grid, x: float, y: float) -> float:
    """Clearance (m) of the :class:`~.geometry.ClearanceGrid` cell holding (x, y); points off
    the raster clamp to its edge."""
    clearance, half, res = grid
    n = clearance.shape[0]
    c = min(max(int((x + half) / res), 0), n - 1)
    r = min(max(int((half - y) / res), 0), n - 1)
    return clearance[r, c]


@njit(cache=True)
def segment_clear(grid, x0, y0, x1, y1, min_clear) -> bool:
    """True if every point of the segment (x0, y0)-(x1, y1) keeps ``min_clear`` m from buildings."""
    length = math.hypot(x1 - x0, y1 - y0)
    n = int(length / (2 * grid.res)) + 1
    for k in range(n + 1):
        t = k / n
        if clearance_lookup(grid, x0 + t * (x1 - x0), y0 + t * (y1 - y0)) < min_clear:
            return False
    return True


@njit(cache=True)
def route_target(grid, roadmap, x, y, goal_node, min_clear):
    """The point an agent at (x, y) should head for to reach node ``goal_node`` of the
    :class:`~.geometry.Roadmap`, keeping ``min_clear`` m from buildings."""
    waypoints, waypoint_dist = roadmap
    gx, gy = waypoints[goal_node, 0], waypoints[goal_node, 1]
    if segment_clear(grid, x, y, gx, gy, min_clear):
        return gx, gy
    best, bx, by = np.inf, gx, gy
    for k in range(waypoints.shape[0]):
        wx, wy = waypoints[k, 0], waypoints[k, 1]
        d = math.hypot(wx - x, wy - y) + waypoint_dist[k, goal_node]
        if d < best and d - waypoint_dist[k, goal_node] > 0.5 and segment_clear(grid, x, y, wx, wy, min_clear):
            best, bx, by = d, wx, wy
    return bx, by
