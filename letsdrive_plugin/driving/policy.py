"""The search's bounds and default policy on the crowd-driving POMDP (compiled).

- :func:`cost_to_go`: the time penalty of the rest of the intended path at full speed, or of
  the forward drive around the buildings where that is longer (:mod:`.drive_distance`), the
  value of a leaf's remaining progress;
- :func:`braking_bound`: the analytic lower bound of one particle (after the authors' TRO bound);
- :func:`smart_action`: the default policy (after the authors' §2.8), and :func:`rollouts`
  that play it from a node, ended by the braking bound.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from .actions import ACC, CUR, DEC, joint_action, path_steer
from .drive_distance import drive_distance
from .layout import (
    CAR_COLS,
    CAR_PATH_INDEX,
    CAR_V,
    CAR_X,
    CAR_Y,
    CAR_YAW,
    EMPTY,
    PED_COLS,
    PED_INTENTION,
    PED_SPEED,
    PED_X,
    PED_Y,
)
from .params import (
    K_ACC,
    K_AMAX,
    K_CRASH,
    K_CRASH_BASE,
    K_DT,
    K_FRONT,
    K_GAMMA,
    K_GOAL_TOL,
    K_INFRONT,
    K_SLOW,
    K_STOP,
    K_TIME,
    K_VMAX,
)
from .transition import advance


@njit(cache=True)
def _nearest_in_front(row, n_peds, prm):
    """Distance (m) from the car's front bumper to the nearest pedestrian ahead within
    ``in_front_deg`` of the heading, and that pedestrian's speed (inf, 0 if none)."""
    x, y, yaw = row[CAR_X], row[CAR_Y], row[CAR_YAW]
    c, s = math.cos(yaw), math.sin(yaw)
    fx, fy = x + prm[K_FRONT] * c, y + prm[K_FRONT] * s
    best, speed = np.inf, 0.0
    for j in range(n_peds):
        b = CAR_COLS + PED_COLS * j
        if int(row[b + PED_INTENTION]) == EMPTY:
            continue
        dx, dy = row[b + PED_X] - x, row[b + PED_Y] - y
        d = math.hypot(dx, dy)
        if d < 1e-9 or (c * dx + s * dy) / d < math.cos(prm[K_INFRONT]):
            continue
        g = math.hypot(row[b + PED_X] - fx, row[b + PED_Y] - fy)
        if g < best:
            best, speed = g, row[b + PED_SPEED]
    return best, speed


@njit(cache=True)
def _steps_penalty(n, reward, gamma):
    """Value of ``n`` steps of ``reward``, discounted."""
    if gamma >= 1.0:
        return n * reward
    return reward * (1.0 - gamma ** n) / (1.0 - gamma)


@njit(cache=True)
def path_remaining(row, path, prm):
    """m of the intended path from the car's nearest point on it to the goal region."""
    n = path.shape[0]
    if n < 2:
        return 0.0
    spacing = math.hypot(path[1, 0] - path[0, 0], path[1, 1] - path[0, 1])
    return max((n - 1 - int(row[CAR_PATH_INDEX])) * spacing - prm[K_GOAL_TOL], 0.0)


@njit(cache=True)
def _time_penalty(metres, prm):
    return _steps_penalty(math.ceil(metres / (prm[K_VMAX] * prm[K_DT])), prm[K_TIME], prm[K_GAMMA])


@njit(cache=True)
def cost_to_go(row, path, field, prm):
    """Time penalty (<= 0) of driving on at full speed: the rest of the intended path, or, with
    a solved ``field`` (:class:`.drive_distance.DriveDistance`), the forward drive around the
    buildings where that is longer (a turn overshot, the car stranded)."""
    remaining = path_remaining(row, path, prm)
    if field.dist.size > 0:
        remaining = max(remaining, drive_distance(field, row[CAR_X], row[CAR_Y], row[CAR_YAW]))
    return _time_penalty(remaining, prm)


@njit(cache=True)
def detours(states, path, field, prm):
    """(K,) what the path's progress misses of :func:`cost_to_go` for each particle (<= 0; 0
    without a field): the value of the longer way round, for leaf values learned along the path."""
    out = np.empty(states.shape[0])
    for i in range(states.shape[0]):
        out[i] = cost_to_go(states[i], path, field, prm) - _time_penalty(path_remaining(states[i], path, prm), prm)
    return out


@njit(cache=True)
def braking_bound(row, n_peds, path, field, prm):
    """Analytic lower value of one particle (after the authors' TRO bound): brake at full
    deceleration; if the nearest pedestrian ahead, walking head-on, is reached before the car
    stops, crash there; otherwise stop, then drive the rest of the path (:func:`cost_to_go`)."""
    gamma, dt = prm[K_GAMMA], prm[K_DT]
    v = row[CAR_V]
    d, vp = _nearest_in_front(row, n_peds, prm)
    stop_steps = int(math.ceil(v / (prm[K_AMAX] * dt) - 1e-9))
    closing = v + vp
    hit = int(math.ceil(d / (closing * dt))) if closing > 1e-6 and np.isfinite(d) else 1 << 30
    if hit <= stop_steps:
        v_hit = max(v - prm[K_AMAX] * dt * hit, 0.0)
        return (_steps_penalty(hit, prm[K_TIME] + prm[K_ACC], gamma)
                + gamma ** hit * prm[K_CRASH] * (v_hit * v_hit + prm[K_CRASH_BASE]))
    restart = int(2)  # one step to stand, one to accelerate again (int(): see physics.compiled)
    return (_steps_penalty(stop_steps, prm[K_TIME] + prm[K_ACC], gamma)
            + gamma ** stop_steps * (_steps_penalty(restart, prm[K_TIME] + prm[K_ACC], gamma)
                                     + gamma ** restart * cost_to_go(row, path, field, prm)))


@njit(cache=True)
def smart_action(row, n_peds, joint, path, prm):
    """The smart default policy (after the authors' §2.8): steer along the path; decelerate
    when a pedestrian ahead is closer than the braking distance plus ``stop_dist`` (hold if
    stopped), keep 0.5-1.0 m/s within ``slow_dist`` more, else accelerate."""
    d, _ = _nearest_in_front(row, n_peds, prm)
    v = row[CAR_V]
    d -= v * v / (2.0 * prm[K_AMAX])  # what is left once braked to a stop
    if d < prm[K_STOP]:
        acc = DEC if v > 1e-3 else CUR
    elif d < prm[K_SLOW]:
        acc = ACC if v < 0.5 else (DEC if v > 1.0 else CUR)
    else:
        acc = ACC if v < prm[K_VMAX] - 1e-9 else CUR
    if not joint:
        return acc
    _, steer = path_steer(row, path, prm)
    return joint_action(steer, acc, prm)


@njit(cache=True)
def rollouts(states, streams, scenarios, depth, horizon, first, ctx):
    """Smart-policy rollouts, one per scenario (all start with the node's default move
    ``first``), ended by the braking bound; returns each scenario's value (K,)."""
    k = states.shape[0]
    prm, n_peds = ctx.prm, ctx.n_peds
    gamma = prm[K_GAMMA]
    values = np.zeros(k)
    for i in range(k):
        row = states[i].copy()
        disc, done = 1.0, False
        for t in range(horizon):
            a = first if t == 0 else smart_action(row, n_peds, ctx.joint, ctx.path, prm)
            r, _, done = advance(row, a, streams[depth + t, scenarios[i]], ctx)
            values[i] += disc * r
            disc *= gamma
            if done:
                break
        if not done:
            values[i] += disc * braking_bound(row, n_peds, ctx.path, ctx.field, prm)
    return values
