"""How far the car must still drive, forward, around the buildings, to its goal region.

The POMDP values a leaf by the progress left (:func:`.policy.cost_to_go`).  Measured along the
intended path from the car's nearest point on it, that progress ignores the car's heading: a
car that drove straight on past a tight turn has its nearest point farther along the path
and looks *closer* to the goal, though with no reverse gear it must now circle back or is
stranded against a building.  On ``test-five-arm`` every timed-out LeTS-Drive drive was such a
108° turn, swerved past instead of braked for (BENCHMARKS.md, "Overshot turns").

:func:`drive_distance_field` solves, once per map and goal, the shortest forward drive from
every pose of a lattice — cells of ``res`` m, ``headings`` yaw bins — with arcs of ``step`` m at
five steering angles up to full lock, whose ends and midpoints keep the car's footprint clear
of buildings, each charged the arc or the hop between its cells' centres if longer (so that
snapping to cells never shortens a drive below the straight line); Dijkstra from the goal
region backwards.  :func:`drive_distance` reads it at a
pose: m to the goal region, :data:`STRANDED` where no forward drive reaches it.
:func:`keeps_goal_in_reach` tells which commands do not lengthen that drive by more than some
slack in one decision: the joint planners' shield (``POMDPPlannerConfig.shield``).
"""
from __future__ import annotations

import hashlib
import heapq
import math
from typing import NamedTuple

import numpy as np
from numba import njit

from sumo_scenarios import Scenario
from sumo_scenarios.geometry import ClearanceGrid

from ..physics.collision import hits_building
from ..physics.vehicle import VehicleParams, decision_step
from .goal import goal_reached

STRANDED = 180.0  # m: no forward drive reaches the goal; 120 s (a drive's length) at 1.5 m/s


class DriveDistance(NamedTuple):
    """dist: (H, W, A) float32, m from the pose at cell (row, col) and yaw bin to the goal
    region (:data:`STRANDED` where unreachable); rows and cols as in
    :class:`~sumo_scenarios.geometry.ClearanceGrid`; yaw bin k covers k 2pi/A +- pi/A.
    half: m from the map's centre to its edge.  res: m per cell.  An empty ``dist`` means
    "not solved" (the path index is used instead)."""

    dist: np.ndarray
    half: float
    res: float


NO_FIELD = DriveDistance(np.zeros((0, 0, 0), np.float32), 0.0, 1.0)


@njit(cache=True)
def _cell(half, res, x, y):
    """The (row, col) of the cell holding (x, y) m (outside 0..n-1 beyond the map)."""
    return int(math.floor((half - y) / res)), int(math.floor((x + half) / res))


@njit(cache=True)
def _yaw_bin(yaw, headings):
    """The yaw bin (0 .. headings-1) nearest ``yaw`` rad."""
    return int(round(yaw / (2.0 * math.pi / headings))) % headings


@njit(cache=True)
def drive_distance(field, x, y, yaw):
    """m of forward driving from the rear axle at (x, y), heading ``yaw`` (rad), to the goal
    region; off the lattice (beyond the map), :data:`STRANDED`.  A pose whose own cell reads
    unreachable (blocked, say: the car grazing a wall between cell centres) takes the best of the
    eight cells around it at the same heading."""
    h, w, a = field.dist.shape
    r, c = _cell(field.half, field.res, x, y)
    k = _yaw_bin(yaw, a)
    if r < 0 or c < 0 or r >= h or c >= w:
        return STRANDED
    best = field.dist[r, c, k]
    if best < STRANDED:
        return best
    for dr in range(-1, 2):
        for dc in range(-1, 2):
            rr, cc = r + dr, c + dc
            if 0 <= rr < h and 0 <= cc < w:
                best = min(best, field.dist[rr, cc, k])
    return best


@njit(cache=True)
def _arc(x, y, yaw, steer, length, wheelbase):
    """The rear axle's pose after ``length`` m forward at steering ``steer`` (exact arc)."""
    turn = length * math.tan(steer) / wheelbase
    if abs(turn) < 1e-9:
        return x + length * math.cos(yaw), y + length * math.sin(yaw), yaw
    radius = length / turn
    return (x + radius * (math.sin(yaw + turn) - math.sin(yaw)),
            y - radius * (math.cos(yaw + turn) - math.cos(yaw)), yaw + turn)


@njit(cache=True)
def _solve(grid, gx, gy, heading, tolerance, res, headings, step, wheelbase, max_steer, front, rear, half_width):
    half = grid.half
    n = int(round(2.0 * half / res))
    size = n * n * headings
    free = np.zeros(size, np.bool_)
    goal = np.zeros(size, np.bool_)
    for r in range(n):
        y = half - (r + 0.5) * res
        for c in range(n):
            x = -half + (c + 0.5) * res
            at_goal = goal_reached(x, y, gx, gy, heading, tolerance)
            for k in range(headings):
                yaw = k * 2.0 * math.pi / headings
                i = (r * n + c) * headings + k
                free[i] = not hits_building(x, y, yaw, front, rear, half_width, grid)
                goal[i] = free[i] and at_goal
    # Each free pose's successors (-1: blocked or off the map), then the reverse edges.
    steers = np.array([-1.0, -0.5, 0.0, 0.5, 1.0]) * max_steer
    succ = np.full((size, steers.size), -1, np.int64)
    cost = np.zeros((size, steers.size))  # m: the arc, or the hop between the cells' centres if longer
    for i in range(size):
        if not free[i] or goal[i]:
            continue
        k = i % headings
        c = (i // headings) % n
        r = i // (headings * n)
        x, y, yaw = -half + (c + 0.5) * res, half - (r + 0.5) * res, k * 2.0 * math.pi / headings
        for j in range(steers.size):
            mx, my, myaw = _arc(x, y, yaw, steers[j], 0.5 * step, wheelbase)
            ex, ey, eyaw = _arc(x, y, yaw, steers[j], step, wheelbase)
            if hits_building(mx, my, myaw, front, rear, half_width, grid):
                continue
            er, ec = _cell(half, res, ex, ey)
            if er < 0 or ec < 0 or er >= n or ec >= n:
                continue
            ek = _yaw_bin(eyaw, headings)
            e = (er * n + ec) * headings + ek
            if free[e] and e != i:
                succ[i, j] = e
                cost[i, j] = max(step, res * math.hypot(er - r, ec - c))
    count = np.zeros(size + 1, np.int64)
    for i in range(size):
        for j in range(steers.size):
            if succ[i, j] >= 0:
                count[succ[i, j] + 1] += 1
    start = np.cumsum(count)
    pred = np.empty(start[-1], np.int64)
    pred_cost = np.empty(start[-1])
    fill = start[:-1].copy()
    for i in range(size):
        for j in range(steers.size):
            e = succ[i, j]
            if e >= 0:
                pred[fill[e]], pred_cost[fill[e]] = i, cost[i, j]
                fill[e] += 1
    dist = np.full(size, np.inf)
    queue = [(0.0, 0)]  # typed for the compiler, then emptied
    queue.pop()
    for i in range(size):
        if goal[i]:
            dist[i] = 0.0
            queue.append((0.0, i))
    heapq.heapify(queue)
    while queue:
        d, e = heapq.heappop(queue)
        if d > dist[e]:
            continue
        for p in range(start[e], start[e + 1]):
            i, via = pred[p], d + pred_cost[p]
            if via < dist[i]:
                dist[i] = via
                heapq.heappush(queue, (via, i))
    out = np.minimum(dist, STRANDED).astype(np.float32)
    return out.reshape(n, n, headings)


def drive_distance_field(grid: ClearanceGrid, goal: np.ndarray, goal_heading: float, tolerance: float,
                         wheelbase: float, max_steer: float, footprint: tuple[float, float, float],
                         res: float = 0.5, headings: int = 72, step: float = 1.0) -> DriveDistance:
    """Solve the lattice for a goal (2,) m left along ``goal_heading`` rad, reached within
    ``tolerance`` m (:func:`.goal.goal_reached`), for a car of ``wheelbase`` m steering up to
    ``max_steer`` rad whose body is ``footprint`` = (front, rear, half_width) m about the rear
    axle.  Takes about a second once compiled; the planners keep one per map and goal."""
    front, rear, half_width = footprint
    dist = _solve(grid, float(goal[0]), float(goal[1]), float(goal_heading), float(tolerance), float(res),
                  int(headings), float(step), float(wheelbase), float(max_steer), float(front), float(rear),
                  float(half_width))
    return DriveDistance(dist, float(grid.half), float(res))


_SOLVED: dict[tuple, DriveDistance] = {}
_KEEP = 32  # fields kept per process: a batch worker meets each map and goal many times


def solved_field(scenario: Scenario, goal: np.ndarray, goal_heading: float, tolerance: float,
                 vehicle: VehicleParams, footprint: tuple[float, float, float]) -> DriveDistance:
    """:func:`drive_distance_field` for a scenario's buildings, solved once per process for
    each map (by its clearance grid's content), goal and car."""
    grid = scenario.grid
    key = (hashlib.blake2b(grid.clearance.tobytes(), digest_size=16).digest(), grid.half, grid.res,
           *np.round(goal, 6), round(goal_heading, 9), tolerance, vehicle.wheelbase, vehicle.max_steer, *footprint)
    if key not in _SOLVED:
        if len(_SOLVED) >= _KEEP:
            _SOLVED.pop(next(iter(_SOLVED)))
        _SOLVED[key] = drive_distance_field(grid, goal, goal_heading, tolerance, vehicle.wheelbase,
                                            vehicle.max_steer, footprint)
    return _SOLVED[key]


def keeps_goal_in_reach(field: DriveDistance, car: np.ndarray, commands: np.ndarray, dt: float,
                        vehicle: VehicleParams, slack: float) -> np.ndarray:
    """(A,) bool: whether each command (A, 2) (steer rad, accel m/s^2), held for ``dt`` s from
    the car (x, y, yaw, v), leaves the forward drive to the goal at most ``slack`` m longer
    than it is now — the step that commits the car to circling back, or strands it, is not
    one of them."""
    now = drive_distance(field, car[0], car[1], car[2])
    out = np.empty(len(commands), np.bool_)
    for a, (steer, accel) in enumerate(commands):
        x, y, yaw, _ = decision_step(*car[:4], steer, accel, dt, vehicle.wheelbase, vehicle.max_steer, vehicle.max_speed)
        out[a] = drive_distance(field, x, y, yaw) <= now + slack
    return out
