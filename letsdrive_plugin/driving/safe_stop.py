"""A check on the command a planner is about to execute: can the car still stop before it
touches anybody?  If not, a gentler acceleration that can, or the brake.

The search's pedestrians are its belief's scenarios, walking to sampled goals; a walker who
does what none of its 20 scenarios drew — steps towards the car, stops in front of it — meets
a car that had no reason to brake.  The check asks a cruder, model-free question of the
command alone: held for one decision and followed by a full brake, does the car's footprint,
grown by ``margin``, stay clear of every pedestrian walking on, for as long as the car moves?
A contact with a standing car is not a collision (the authors' rule, and the simulator's), so
a car that stops in time is safe whatever the walkers do.

How she walks on: at her velocity, except that a walker beside the car keeps only
``closing`` of her speed towards its side (ORCA's reciprocity: each takes half of the
avoiding).  Walkers drifting at a car's side mostly do not walk into it, and walkers who walk
straight on made the check brake for nothing more often than for somebody; walkers ahead of
the car keep all of their approach, for there the car is what closes on them (BENCHMARKS.md,
"Walkers who yield").
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from ..physics.collision import MIN_COLLISION_SPEED, box_gap_sq
from ..physics.vehicle import VehicleParams, bicycle_step

STEP = 0.1  # s, the simulator's step: contacts are looked for as often as it looks for them
MARGIN = 0.07  # m around the footprint (0.3.0: 0.1, the authors' RSS search margin at the sides and back)
CLOSING = 0.5  # of a walker's speed towards the car's side that she keeps


@njit(cache=True)
def _stops_clear(car, steer, accel, hold_steps, agents, radius, front, rear, half_width, wheelbase, max_steer,
                 max_speed, max_accel):
    x, y, yaw, v = car[0], car[1], car[2], car[3]
    r2 = radius * radius
    k = 0
    while k < hold_steps or v > MIN_COLLISION_SPEED:
        a = accel if k < hold_steps else -max_accel
        x, y, yaw, v = bicycle_step(x, y, yaw, v, steer, a, STEP, wheelbase, max_steer, max_speed)
        k += 1
        if v <= MIN_COLLISION_SPEED:
            continue
        c, s, t = math.cos(yaw), math.sin(yaw), k * STEP
        for i in range(agents.shape[0]):
            px, py = agents[i, 0] + agents[i, 2] * t, agents[i, 1] + agents[i, 3] * t
            if box_gap_sq(px, py, x, y, c, s, front, rear, half_width) < r2:
                return False
    return True


def yielding(car: np.ndarray, peds: np.ndarray, vehicle: VehicleParams, closing: float = CLOSING) -> np.ndarray:
    """The pedestrians (N, 4: x, y, vx, vy in m and m/s) as the check walks them: each beside
    the car (x, y, yaw, v), level with its footprint, keeps ``closing`` of her speed towards
    its side; everybody else, ahead of its front or behind its rear, walks on as she walks."""
    peds = np.array(peds, np.float64).reshape(-1, 4)
    c, s = math.cos(car[2]), math.sin(car[2])
    dx, dy = peds[:, 0] - car[0], peds[:, 1] - car[1]
    lon, lat = c * dx + s * dy, -s * dx + c * dy
    v_lon, v_lat = c * peds[:, 2] + s * peds[:, 3], -s * peds[:, 2] + c * peds[:, 3]
    towards_side = (lon >= -vehicle.rear) & (lon <= vehicle.front) & (np.abs(lat) > vehicle.half_width) & (lat * v_lat < 0)
    v_lat = np.where(towards_side, closing * v_lat, v_lat)
    peds[:, 2], peds[:, 3] = c * v_lon - s * v_lat, s * v_lon + c * v_lat
    return peds


def stops_clear(car: np.ndarray, steer: float, accel: float, hold: float, agents: np.ndarray, radius: float,
                vehicle: VehicleParams, margin: float = MARGIN) -> bool:
    """Whether the car (x, y, yaw, v) under (``steer`` rad, ``accel`` m/s^2) for ``hold`` s,
    then braking at ``vehicle.max_accel`` to a stop, keeps its footprint grown by ``margin`` m
    more than ``radius`` m from each agent (N, 4: x, y, vx, vy in m and m/s) moving on at
    its velocity, at every simulator step while the car moves."""
    agents = np.ascontiguousarray(agents, np.float64).reshape(-1, 4)
    return bool(_stops_clear(np.asarray(car, np.float64), float(steer), float(accel), max(1, round(hold / STEP)),
                             agents, float(radius), vehicle.front + margin, vehicle.rear + margin,
                             vehicle.half_width + margin, vehicle.wheelbase, vehicle.max_steer, vehicle.max_speed,
                             vehicle.max_accel))


def ladder(accel: float, vehicle: VehicleParams) -> list[float]:
    """The accelerations (m/s^2) :func:`safe_acceleration` goes down, the first that stops clear
    taken: ``accel``, the actions' Accelerate and Maintain below it, and Decelerate last, taken
    where none does."""
    gentler = [a for a in (vehicle.max_accel, 0.0) if a < accel]
    return [accel, *gentler] if accel == -vehicle.max_accel else [accel, *gentler, -vehicle.max_accel]


def safe_acceleration(car: np.ndarray, steer: float, accel: float, hold: float, peds: np.ndarray, radius: float,
                      vehicle: VehicleParams, margin: float = MARGIN, closing: float = CLOSING,
                      others: np.ndarray | None = None) -> float:
    """The acceleration (m/s^2) to execute with ``steer``: ``accel`` where the car stops clear
    with it (:func:`stops_clear`) of the pedestrians ``peds`` (N, 4) walking as
    :func:`yielding` walks them and of the agents nobody tracks (``others``, M, 4: other
    vehicles' outline points, moving on at their velocities), otherwise the strongest of the
    actions' Accelerate / Maintain / Decelerate below it that does, and Decelerate where none
    does — braking the least that keeps the car able to stop."""
    agents = yielding(car, peds, vehicle, closing)
    if others is not None:
        agents = np.vstack([agents, np.asarray(others, np.float64).reshape(-1, 4)])
    *tried, brake = ladder(accel, vehicle)
    for a in tried:
        if stops_clear(car, steer, a, hold, agents, radius, vehicle, margin):
            return a
    return brake
