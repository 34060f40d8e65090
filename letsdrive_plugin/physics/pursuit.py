"""Pure pursuit: the steering angle whose arc from the rear axle passes through a target point."""
from __future__ import annotations

import math

import numpy as np
from numba import njit


@njit(cache=True)
def pursuit_steer(x, y, yaw, tx, ty, wheelbase, max_steer):
    """Front-wheel angle (rad, clipped to +-max_steer) that drives the rear axle at (x, y, yaw)
    along the circular arc through (tx, ty): curvature 2 sin(alpha) / l_d, steer = atan(L k)."""
    dx, dy = tx - x, ty - y
    ld = math.hypot(dx, dy)
    if ld < 1e-6:
        return 0.0
    alpha = math.atan2(dy, dx) - yaw
    alpha = math.atan2(math.sin(alpha), math.cos(alpha))
    if abs(alpha) > math.pi / 2:  # target behind: turn as hard as allowed toward it
        return max_steer if alpha > 0 else -max_steer
    steer = math.atan(2.0 * wheelbase * math.sin(alpha) / ld)
    return min(max(steer, -max_steer), max_steer)


@njit(cache=True)
def path_target(path, x, y, start, lookahead):
    """Pure pursuit along a (P, >=2) path: the index of the path point nearest to (x, y) at or
    after ``start`` (searching 40 points ahead), and the point ``lookahead`` m further on.
    Returns (nearest index, target x, target y)."""
    n = path.shape[0]
    best, best_d = start, np.inf
    for i in range(start, min(start + 40, n)):
        d = math.hypot(path[i, 0] - x, path[i, 1] - y)
        if d < best_d:
            best, best_d = i, d
    j = best
    while j < n - 1 and math.hypot(path[j, 0] - x, path[j, 1] - y) < lookahead:
        j += 1
    return best, path[j, 0], path[j, 1]
