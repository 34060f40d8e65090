"""Hybrid A* over the static map: the car's intended path I (paper §IV-B, authors' code §4).

States (x, y, yaw) are expanded by bicycle arcs of ``step`` metres at every steering angle on
a ``steer_res`` grid within +-35 degrees; a state is pruned when a cheaper one reached its
cell (``xy_res`` x ``xy_res`` m, ``yaw_res`` rad).  Edge cost = length x (cell cost + steering
weight x |steer| / max_steer), the cell cost rising near buildings.  The heuristic is the
grid distance to the goal around the buildings (a 2-D Dijkstra on the clearance field), so
the search does not flood the junction.  The body is checked as six discs covering the
footprint (at most 7 cm conservative), which is cheaper than its outline.  Everything runs compiled; paths come back densely
sampled (``sample`` m) as (P, 3) arrays of (x, y, yaw).

:func:`plan_path` drives forward only, as the paper's car does; :func:`plan_manoeuvre` may also
back up (each metre in reverse costing ``reverse_weight`` forward metres, each change of gear
``gear_switch`` m more), the way out of a dead end a forward path cannot leave.
"""
from __future__ import annotations

import heapq
import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from sumo_scenarios import LetsDriveError, Scenario
from sumo_scenarios.visibility import clearance_lookup

from ..physics.vehicle import VehicleParams, bicycle_step


@dataclass(frozen=True)
class HybridAStarConfig:
    """step: arc length per primitive (m; authors 0.94).  steer_res: rad between primitives.
    xy_res (m) / yaw_res (rad): visited-cell size.  steer_weight: cost of full steering per m.
    wall_cost: extra cost per m at zero clearance, fading out at ``wall_reach`` m of clearance.
    goal_tolerance: m.  max_nodes: search limit.  sample: output spacing (m).
    reverse_weight / gear_switch: :func:`plan_manoeuvre`'s cost per m backing up (x a forward
    m) and per change of gear (m)."""

    step: float = 0.94
    steer_res: float = math.radians(5.0)
    xy_res: float = 0.47
    yaw_res: float = math.radians(5.0)
    steer_weight: float = 0.3
    wall_cost: float = 2.0
    wall_reach: float = 3.0
    goal_tolerance: float = 1.0
    max_nodes: int = 200_000
    sample: float = 0.25
    reverse_weight: float = 2.0
    gear_switch: float = 2.0


class NoPathError(LetsDriveError, RuntimeError):
    """No collision-free path between the car's pose and its goal (a planning failure, not
    bad input)."""


@njit(cache=True)
def _distance_field(grid, cell, gx, gy, min_clear):
    """Dijkstra distances (m) from the goal over a grid of ``cell`` m, on cells whose centre
    keeps ``min_clear`` from buildings (8-connected)."""
    half = grid.half
    n = int(math.ceil(2 * half / cell))
    dist = np.full((n, n), np.inf)
    free = np.zeros((n, n), np.bool_)
    for i in range(n):
        for j in range(n):
            free[i, j] = clearance_lookup(grid, -half + (i + 0.5) * cell, -half + (j + 0.5) * cell) >= min_clear
    gi = min(max(int((gx + half) / cell), 0), n - 1)
    gj = min(max(int((gy + half) / cell), 0), n - 1)
    dist[gi, gj] = 0.0
    heap = [(0.0, gi, gj)]
    while heap:
        d, i, j = heapq.heappop(heap)
        if d > dist[i, j]:
            continue
        for di in range(-1, 2):
            for dj in range(-1, 2):
                a, b = i + di, j + dj
                if (di or dj) and 0 <= a < n and 0 <= b < n and free[a, b]:
                    nd = d + cell * math.sqrt(di * di + dj * dj)
                    if nd < dist[a, b]:
                        dist[a, b] = nd
                        heapq.heappush(heap, (nd, a, b))
    return dist


@njit(cache=True)
def _body_clear(x, y, yaw, offsets, radii, grid):
    """True if the discs covering the car body all keep clear of buildings (conservative)."""
    c, s = math.cos(yaw), math.sin(yaw)
    for i in range(offsets.shape[0]):
        if clearance_lookup(grid, x + offsets[i] * c, y + offsets[i] * s) < radii[i]:
            return False
    return True


@njit(cache=True)
def _search(sx, sy, syaw, gx, gy, grid, hfield, hcell, steers, gears, step, xy_res, yaw_res, steer_weight, wall_cost,
            wall_reach, goal_tol, max_nodes, wheelbase, max_steer, offsets, radii, reverse_weight, gear_switch):
    """Arcs at each steering angle in each of ``gears`` (1.0 forward, -1.0 reverse); a state's
    cell is kept per gear, so a path arriving in reverse does not block one arriving forward."""
    half = grid.half
    n_xy = int(math.ceil(2 * half / xy_res)) + 1
    n_yaw = int(round(2 * math.pi / yaw_res))
    best_g = np.full((n_xy, n_xy, n_yaw, gears.shape[0]), np.inf)
    xs, ys, yaws = np.empty(max_nodes), np.empty(max_nodes), np.empty(max_nodes)
    g = np.empty(max_nodes)
    parent = np.empty(max_nodes, np.int64)
    steer_of, gear_of = np.empty(max_nodes), np.empty(max_nodes)
    n_h = hfield.shape[0]
    xs[0], ys[0], yaws[0], g[0], parent[0], steer_of[0], gear_of[0] = sx, sy, syaw, 0.0, -1, 0.0, gears[0]
    count = 1
    heap = [(0.0, 0)]
    while heap:
        _, k = heapq.heappop(heap)
        x, y, yaw = xs[k], ys[k], yaws[k]
        if math.hypot(x - gx, y - gy) <= goal_tol:
            return k, xs[:count], ys[:count], yaws[:count], parent[:count], steer_of[:count], gear_of[:count]
        for gi in range(gears.shape[0]):
            gear = gears[gi]
            weight = 1.0 if gear > 0 else reverse_weight
            switch = gear_switch if k > 0 and gear != gear_of[k] else 0.0
            for s in steers:
                nx, ny, nyaw, _ = bicycle_step(x, y, yaw, gear, s, 0.0, step, wheelbase, max_steer, 1.0)
                if abs(nx) >= half or abs(ny) >= half or not _body_clear(nx, ny, nyaw, offsets, radii, grid):
                    continue
                ix = int((nx + half) / xy_res)
                iy = int((ny + half) / xy_res)
                iyaw = int(round((nyaw % (2 * math.pi)) / yaw_res)) % n_yaw
                cl = clearance_lookup(grid, nx, ny)
                cell_cost = 1.0 + wall_cost * max(0.0, 1.0 - cl / wall_reach)
                ng = g[k] + step * (cell_cost + steer_weight * abs(s) / max_steer) * weight + switch
                if ng >= best_g[ix, iy, iyaw, gi] or count >= max_nodes:
                    continue
                best_g[ix, iy, iyaw, gi] = ng
                hi = min(max(int((nx + half) / hcell), 0), n_h - 1)
                hj = min(max(int((ny + half) / hcell), 0), n_h - 1)
                h = hfield[hi, hj]
                if not np.isfinite(h):
                    h = math.hypot(nx - gx, ny - gy) * 3.0
                xs[count], ys[count], yaws[count], g[count], parent[count] = nx, ny, nyaw, ng, k
                steer_of[count], gear_of[count] = s, gear
                heapq.heappush(heap, (ng + h, count))
                count += 1
    return -1, xs[:count], ys[:count], yaws[:count], parent[:count], steer_of[:count], gear_of[:count]


@njit(cache=True)
def _densify(xs, ys, yaws, steers, gears, step, sample, wheelbase, max_steer):
    """Re-trace each arc of the node chain every ``sample`` m: (P, 3) poses and (P,) the gear
    each was reached in (the start takes its first arc's)."""
    n_sub = max(int(round(step / sample)), 1)
    out = np.empty(((len(xs) - 1) * n_sub + 1, 3))
    gear = np.empty(out.shape[0])
    out[0] = xs[0], ys[0], yaws[0]
    gear[0] = gears[1] if len(xs) > 1 else 1.0
    m = 1
    for k in range(1, len(xs)):
        x, y, yaw = xs[k - 1], ys[k - 1], yaws[k - 1]
        for _ in range(n_sub):
            x, y, yaw, _v = bicycle_step(x, y, yaw, gears[k], steers[k], 0.0, step / n_sub, wheelbase, max_steer, 1.0)
            out[m] = x, y, yaw
            gear[m] = gears[k]
            m += 1
    return out, gear


def plan_path(scenario: Scenario, start: tuple[float, float, float], goal: tuple[float, float],
              vehicle: VehicleParams = VehicleParams(), config: HybridAStarConfig = HybridAStarConfig()) -> np.ndarray:
    """A collision-free, kinematically feasible forward path from ``start`` (x, y, yaw) to within
    ``goal_tolerance`` of ``goal``: (P, 3) rows (x, y, yaw), ``sample`` m apart."""
    return _plan(scenario, start, goal, vehicle, config, np.array([1.0]))[0]


def plan_manoeuvre(scenario: Scenario, start: tuple[float, float, float], goal: tuple[float, float],
                   vehicle: VehicleParams = VehicleParams(),
                   config: HybridAStarConfig = HybridAStarConfig()) -> tuple[np.ndarray, np.ndarray]:
    """Like :func:`plan_path`, but the car may back up: (P, 3) poses and (P,) gears, 1.0 where
    the car drives forward to a pose and -1.0 where it backs up to it."""
    return _plan(scenario, start, goal, vehicle, config, np.array([1.0, -1.0]))


def _plan(scenario, start, goal, vehicle, config, gears):
    c = config
    hcell = 0.5
    # The reference point is the rear axle; the body's centre keeps half a width from walls.
    cx, cy = goal
    hfield = _distance_field(scenario.grid, hcell, cx, cy, vehicle.half_width)
    n = int(round(vehicle.max_steer / c.steer_res))
    steers = np.linspace(-vehicle.max_steer, vehicle.max_steer, 2 * n + 1)
    end, xs, ys, yaws, parent, steer_of, gear_of = _search(
        float(start[0]), float(start[1]), float(start[2]), float(goal[0]), float(goal[1]), scenario.grid, hfield,
        hcell, steers, gears, c.step, c.xy_res, c.yaw_res, c.steer_weight, c.wall_cost, c.wall_reach,
        c.goal_tolerance, c.max_nodes, vehicle.wheelbase, vehicle.max_steer, *vehicle.discs(n=6, margin=0.0),
        c.reverse_weight, c.gear_switch)
    if end < 0:
        raise NoPathError(f"no collision-free path on {scenario.name} from {tuple(np.round(start, 2))} "
                          f"to {tuple(np.round(goal, 2))} within {c.max_nodes} nodes")
    chain = []
    k = end
    while k >= 0:
        chain.append(k)
        k = parent[k]
    chain = np.array(chain[::-1])
    return _densify(xs[chain], ys[chain], yaws[chain], steer_of[chain], gear_of[chain], c.step, c.sample,
                    vehicle.wheelbase, vehicle.max_steer)
