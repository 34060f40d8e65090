"""A map's static geometry as the arrays compiled code takes, each bundle named once.

A :class:`~sumo_scenarios.scenario.Scenario` builds these once (its ``grid``, ``roadmap`` and
``obstacles``), and every kernel that needs the map — collisions, routing, ORCA/PORCA, Hybrid A*,
the POMDP's transition — takes the bundle whole, so no caller can hand over the fields in the
wrong order.  Numba compiles a NamedTuple argument like its fields.
"""
from __future__ import annotations

from typing import NamedTuple

import numpy as np


class ClearanceGrid(NamedTuple):
    """clearance: (H, W) float32, m from each cell to the nearest building (0 inside one);
    cell (r, c) covers x = -half + (c + 0.5) res, y = half - (r + 0.5) res.  half: m from the
    map's centre to its edge.  res: m per cell."""

    clearance: np.ndarray
    half: float
    res: float


class Roadmap(NamedTuple):
    """nodes: (M, 2) m, the roadmap's points.  dist: (M, M) m, shortest road distances."""

    nodes: np.ndarray
    dist: np.ndarray


class Obstacles(NamedTuple):
    """Buildings as RVO2-style obstacle vertices: point (V, 2) m, next and prev (V,) the
    neighbouring vertices of the same polygon, direction (V, 2) the unit edge from the vertex
    to its next, convex (V,) whether the polygon is convex at the vertex."""

    point: np.ndarray
    next: np.ndarray
    prev: np.ndarray
    direction: np.ndarray
    convex: np.ndarray


def polygon_obstacles(polygons) -> Obstacles:
    """The obstacle vertices of counter-clockwise shapely polygons (solid obstacles)."""
    pts, nxt, prv = [], [], []
    for poly in polygons:
        ring = np.asarray(poly.exterior.coords)[:-1]
        base = len(pts)
        k = len(ring)
        for i in range(k):
            pts.append(ring[i])
            nxt.append(base + (i + 1) % k)
            prv.append(base + (i - 1) % k)
    pts_a = np.asarray(pts, np.float64).reshape(-1, 2)
    nxt_a = np.asarray(nxt, np.int64)
    prv_a = np.asarray(prv, np.int64)
    edge = pts_a[nxt_a] - pts_a
    direction = edge / np.maximum(np.linalg.norm(edge, axis=1, keepdims=True), 1e-12)
    a, b, c = pts_a[prv_a], pts_a, pts_a[nxt_a]
    convex = ((a[:, 0] - c[:, 0]) * (b[:, 1] - a[:, 1]) - (a[:, 1] - c[:, 1]) * (b[:, 0] - a[:, 0])) >= 0.0
    return Obstacles(pts_a, nxt_a, prv_a, direction, convex)
