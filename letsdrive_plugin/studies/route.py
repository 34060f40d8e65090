"""A SUMO vehicle's route as the reference path the planners follow, in window coordinates.

The path runs along the lanes the route uses (the current lane, then on each next edge the
lane a connection leads to, through the junctions' internal lanes), resampled every
``SPACING`` m with each point's heading, as the planners' own Hybrid A* paths are.
"""
from __future__ import annotations

import math

import numpy as np
import sumolib

SPACING = 0.5  # m between path points


def _connection(lane, next_edge):
    """The connection from ``lane`` (or, failing that, from its edge's nearest lane) onto ``next_edge``."""
    own = [c for c in lane.getOutgoing() if c.getTo() == next_edge]
    if own:
        return own[0]
    index = lane.getIndex()
    others = [c for c in lane.getEdge().getConnections(next_edge)]
    return min(others, key=lambda c: abs(c.getFromLane().getIndex() - index)) if others else None


def route_polyline(net: sumolib.net.Net, route: list[str], route_index: int, lane_id: str,
                   ahead: float = 150.0) -> list[tuple[float, float]]:
    """Network points (x, y) from the vehicle's lane ``lane_id`` along ``route`` (edge ids; the
    vehicle is on ``route[route_index]`` or a junction right after it), for ``ahead`` m or to the route's end."""
    points: list[tuple[float, float]] = []
    length = 0.0

    def add(shape) -> None:
        nonlocal length
        for p in shape:
            p = (float(p[0]), float(p[1]))
            if points:
                d = math.hypot(p[0] - points[-1][0], p[1] - points[-1][1])
                if d < 1e-6:
                    continue
                length += d
            points.append(p)

    lane = net.getLane(lane_id)
    add(lane.getShape())
    if lane_id.startswith(":"):  # inside a junction: continue on the edge it leads to
        route_index += 1
        nxt = next((c.getToLane() for c in lane.getOutgoing()), None)
        if nxt is None or route_index >= len(route):
            return points
        lane = nxt
        add(lane.getShape())
    for edge_id in route[route_index + 1:]:
        if length > ahead:
            break
        conn = _connection(lane, net.getEdge(edge_id))
        if conn is None:
            break
        via = conn.getViaLaneID()
        if via:
            add(net.getLane(via).getShape())
        lane = conn.getToLane()
        add(lane.getShape())
    return points


def resample(points: list[tuple[float, float]], spacing: float = SPACING) -> np.ndarray:
    """(P, 3) x, y, yaw every ``spacing`` m along the polyline."""
    pts = np.asarray(points, float).reshape(-1, 2)
    if len(pts) < 2:
        raise ValueError("a path needs two points")
    seg = np.hypot(*np.diff(pts, axis=0).T)
    s = np.concatenate([[0.0], np.cumsum(seg)])
    at = np.arange(0.0, s[-1] + 1e-9, spacing)
    x, y = np.interp(at, s, pts[:, 0]), np.interp(at, s, pts[:, 1])
    yaw = np.arctan2(np.gradient(y), np.gradient(x)) if len(at) > 1 else np.zeros(1)
    return np.stack([x, y, yaw], 1)
