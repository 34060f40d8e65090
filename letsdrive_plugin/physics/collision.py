"""Collision geometry computed by us (SUMO's own collision handling is switched off).

The car is its oriented footprint, a rectangle about the rear axle from ``-rear`` to
``front`` along the heading and ``+-half_width`` across it; pedestrians are discs.  Static
collisions test points along the footprint's outline against the clearance field.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from sumo_scenarios.visibility import clearance_lookup

OUTLINE_STEP = 0.5  # m between tested outline points (the authors' OBS_LINE_STEP)
# m/s; a slower car collides with nobody: a pedestrian walking into a standing car is not
# counted (the authors' rule), in the simulator, the search's model and the safety check alike.
MIN_COLLISION_SPEED = 1e-3


@njit(cache=True)
def box_gap_sq(px, py, x, y, c, s, front, rear, half_width):
    """Squared distance (m^2) from (px, py) to the footprint [-rear, front] x [-half_width,
    half_width] about (x, y) heading (c, s) = (cos, sin) of the yaw; 0 inside it."""
    dx, dy = px - x, py - y
    lon, lat = c * dx + s * dy, -s * dx + c * dy
    ex = max(lon - front, -rear - lon, 0.0)
    ey = max(abs(lat) - half_width, 0.0)
    return ex * ex + ey * ey


@njit(cache=True)
def pedestrians_hit(x, y, yaw, front, rear, half_width, ped_pos, ped_radius):
    """Indices of the pedestrians whose disc overlaps the footprint of the car at (x, y, yaw)."""
    c, s = math.cos(yaw), math.sin(yaw)
    hits = []
    for i in range(ped_pos.shape[0]):
        if box_gap_sq(ped_pos[i, 0], ped_pos[i, 1], x, y, c, s, front, rear, half_width) < ped_radius * ped_radius:
            hits.append(i)
    return hits


@njit(cache=True)
def footprint_outline(x, y, yaw, front, rear, half_width, step):
    """(P, 2) points along the footprint's outline, at most ``step`` m apart, corners included."""
    c, s = math.cos(yaw), math.sin(yaw)
    corners = np.array([[front, half_width], [-rear, half_width], [-rear, -half_width], [front, -half_width]])
    pts = []
    for k in range(4):
        a, b = corners[k], corners[(k + 1) % 4]
        n = max(int(math.ceil(math.hypot(b[0] - a[0], b[1] - a[1]) / step)), 1)
        for j in range(n):
            t = j / n
            lon, lat = a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])
            pts.append((x + c * lon - s * lat, y + s * lon + c * lat))
    out = np.empty((len(pts), 2))
    for i in range(len(pts)):
        out[i, 0], out[i, 1] = pts[i]
    return out


@njit(cache=True)
def footprint_clearance(x, y, yaw, front, rear, half_width, grid, enough=-np.inf):
    """Smallest clearance (m) from buildings of the footprint's outline points in the
    :class:`~sumo_scenarios.geometry.ClearanceGrid` (0: inside one), or the first one at or
    below ``enough``.  Points beyond the map square are free: leaving the map ends a drive by
    itself."""
    half = grid.half
    pts = footprint_outline(x, y, yaw, front, rear, half_width, OUTLINE_STEP)
    least = np.inf
    for i in range(pts.shape[0]):
        px, py = pts[i, 0], pts[i, 1]
        if abs(px) < half and abs(py) < half:
            least = min(least, clearance_lookup(grid, px, py))
            if least <= enough:
                break
    return least


@njit(cache=True)
def hits_building(x, y, yaw, front, rear, half_width, grid):
    """True if any outline point of the footprint lies inside a building."""
    return footprint_clearance(x, y, yaw, front, rear, half_width, grid, 0.0) <= 0.0


SIDES = ("front", "rear", "left", "right")


def touched_side(px: float, py: float, x: float, y: float, yaw: float, front: float, rear: float,
                 half_width: float) -> tuple[str, np.ndarray, np.ndarray]:
    """Which side of the footprint about (x, y, yaw) the point (px, py) touches — the side
    nearest to it, one of :data:`SIDES` — with that side's nearest point (2,) in the car's
    frame (m, x ahead, y left) and the unit normal (2,), car frame, from the footprint toward
    the point (the side's outward normal when the point lies inside)."""
    c, s = math.cos(yaw), math.sin(yaw)
    lon, lat = c * (px - x) + s * (py - y), -s * (px - x) + c * (py - y)
    k = int(np.argmin((front - lon, lon + rear, half_width - lat, half_width + lat)))
    point = np.array([min(max(lon, -rear), front), min(max(lat, -half_width), half_width)])
    away = np.array([lon, lat]) - point
    gap = math.hypot(*away)
    normal = away / gap if gap > 1e-9 else np.array(((1.0, 0.0), (-1.0, 0.0), (0.0, 1.0), (0.0, -1.0))[k])
    return SIDES[k], point, normal


def car_discs(x: float, y: float, yaw: float, v: float, offsets: np.ndarray, radii: np.ndarray):
    """The car as PORCA discs: positions (C, 2), velocities (C, 2), radii (C,)."""
    c, s = math.cos(yaw), math.sin(yaw)
    pos = np.stack((x + offsets * c, y + offsets * s), 1)
    vel = np.tile((v * c, v * s), (len(offsets), 1))
    return pos, vel, radii
