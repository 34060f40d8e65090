"""A square window of any SUMO network as a :class:`~.scenario.Scenario` the planners drive on.

A user's study brings its own network: plain or ``.net.xml.gz``, any size, sidewalks,
crossings and walkingareas or none.  :func:`scenario_from_net` cuts a square around a point,
translates it so the window's centre is the origin (the planners' maps are centred squares),
and derives what our own generated maps have:

- the **drivable** surface: lanes the ego's vClass may use and junction shapes, minus the
  walkingareas; the **walkable** surface: lanes pedestrians may use (sidewalks, shared roads),
  crossings and walkingareas.  The map's road is their union, its buildings the rest of the
  square: the car keeps off buildings, not off sidewalks, because a car of the paper's width
  (2.4 m with the search's margins) does not fit many real lanes; the car follows its route's
  lanes by its reference path instead (:mod:`letsdrive_plugin.studies`).
- pedestrian goals where walkways leave the window (the "stop" intention is extra);
- ego starts and goals where drivable lanes enter and leave the window;
- a roadmap over junction centres, crossings, walkingareas, sidewalk points and the goals.
"""
from __future__ import annotations

import math
from functools import lru_cache
from pathlib import Path

import numpy as np
import sumolib
from shapely.geometry import LineString, Point, Polygon, box
from shapely.ops import unary_union

from .errors import NetworkError
from .scenario import (
    Scenario,
    buildings_of,
    clearance_of,
    close_slivers,
    lane_polygon,
    read_net,
    roadmap_over,
)

GOAL_INSET = 0.5  # m inside the window's edge for a pedestrian goal
EGO_INSET = 4.0  # m inside the window's edge for an ego start or goal
SIDEWALK_NODE_SPACING = 8.0  # m between roadmap nodes along a sidewalk


def crossings_per_junction(net: sumolib.net.Net) -> dict[str, int]:
    """How many pedestrian crossings each junction (by id) has."""
    crossings: dict[str, int] = {}
    for edge in net.getEdges(withInternal=True):
        if edge.getFunction() == "crossing":
            node = edge.getID()[1:].rsplit("_", 1)[0]  # crossings are named :<node>_c<k>
            crossings[node] = crossings.get(node, 0) + 1
    return crossings


def busiest_crossing(net: sumolib.net.Net) -> tuple[float, float]:
    """The junction with the most pedestrian crossings (ties: nearest the network's centre),
    where a crowd-driving study is most likely to look."""
    (x0, y0), (x1, y1) = net.getBBoxXY()
    cx, cy = (x0 + x1) / 2, (y0 + y1) / 2
    crossings = crossings_per_junction(net)
    nodes = [n for n in net.getNodes() if n.getType() != "dead_end"] or net.getNodes()
    if not nodes:
        raise NetworkError("the SUMO network has no junctions")
    best = min(nodes, key=lambda n: (-crossings.get(n.getID(), 0), math.hypot(n.getCoord()[0] - cx, n.getCoord()[1] - cy)))
    return tuple(float(v) for v in best.getCoord()[:2])


def _local(points, center: tuple[float, float]) -> list[tuple[float, float]]:
    """Network points (x, y[, z]) in window coordinates (``center`` at the origin)."""
    return [(x - center[0], y - center[1]) for x, y, *_ in points]


def surfaces(net: sumolib.net.Net, center: tuple[float, float], half: float, vclass: str = "passenger"):
    """(drivable, walkable) shapely surfaces of the window of half-size ``half`` around
    ``center``, in window coordinates (the centre at the origin)."""
    cx, cy = center
    window = box(-half, -half, half, half)
    reach = box(cx - half - 5, cy - half - 5, cx + half + 5, cy + half + 5)
    drive, walk, walkingareas = [], [], []
    for edge in net.getEdges(withInternal=True):
        function = edge.getFunction()
        for lane in edge.getLanes():
            shape = lane.getShape()
            if len(shape) < 2 or not reach.intersects(LineString([p[:2] for p in shape])):
                continue
            if function == "walkingarea":
                if len(shape) >= 3:
                    walkingareas.append(Polygon(_local(shape, center)).buffer(0))
                continue
            poly = lane_polygon(lane, center)
            if poly is None:
                continue
            if function == "crossing" or lane.allows("pedestrian"):
                walk.append(poly)
            if function != "crossing" and lane.allows(vclass):
                drive.append(poly)
    junctions = []
    for node in net.getNodes():
        shape = node.getShape()
        if len(shape) >= 3:
            poly = Polygon(_local(shape, center)).buffer(0)
            if poly.intersects(window):
                junctions.append(poly)
    walk_area = unary_union(walk + walkingareas)
    drivable = unary_union(drive + [j.difference(walk_area) if walkingareas else j for j in junctions])
    return drivable.intersection(window), walk_area.intersection(window)


def _edge_points(surface, half: float, inset: float) -> list[tuple[float, float]]:
    """Midpoints of the pieces of ``surface`` along the ring ``inset`` m inside the window's edge."""
    h = half - inset
    ring = box(-h, -h, h, h).exterior
    cut = surface.intersection(ring)
    pieces = [g for g in getattr(cut, "geoms", [cut]) if g.geom_type in ("LineString", "LinearRing") and g.length > 0.5]
    return [tuple(p.interpolate(0.5, normalized=True).coords[0]) for p in pieces]


def _ego_ends(net, center, half: float, vclass: str) -> tuple[list, list]:
    """Where the centre lines of drivable edges cross the ring ``EGO_INSET`` inside the window:
    starts (x, y, yaw) of edges entering it and goals (x, y) of edges leaving it."""
    h = half - EGO_INSET
    inner = box(-h, -h, h, h)
    starts, goals = [], []
    for edge in net.getEdges():
        lanes = [lane for lane in edge.getLanes() if lane.allows(vclass)]
        if not lanes:
            continue
        shape = _local(lanes[len(lanes) // 2].getShape(), center)
        line = LineString(shape)
        if len(shape) < 2 or not line.intersects(inner.exterior):
            continue
        first_in, last_in = inner.contains(Point(shape[0])), inner.contains(Point(shape[-1]))
        hit = line.intersection(inner.exterior)
        points = sorted((line.project(p), p) for p in getattr(hit, "geoms", [hit]) if p.geom_type == "Point")
        if not points:
            continue
        if not first_in:  # enters the window: start at the first crossing, heading along the lane
            s, p = points[0]
            a, b = line.interpolate(max(s - 0.5, 0.0)), line.interpolate(s + 0.5)
            starts.append((p.x, p.y, math.atan2(b.y - a.y, b.x - a.x)))
        if not last_in:
            goals.append(tuple(points[-1][1].coords[0]))
    return starts, goals


def _roadmap_nodes(net, center, half: float, walkable) -> list[tuple[float, float]]:
    """Junction centres, crossing midpoints, walkingarea centres and sidewalk points inside the window."""
    inside, near_walkways = box(-half, -half, half, half), walkable.buffer(0.3)
    nodes = _local((node.getCoord() for node in net.getNodes()), center)
    for edge in net.getEdges(withInternal=True):
        function = edge.getFunction()
        for lane in edge.getLanes():
            shape = _local(lane.getShape(), center)
            if len(shape) < 2:
                continue
            line = LineString(shape)
            if function == "crossing":
                nodes.append(tuple(line.interpolate(0.5, normalized=True).coords[0]))
            elif function == "walkingarea" and len(shape) >= 3:
                area = Polygon(shape).buffer(0)
                if not area.is_empty:
                    nodes.append(tuple(area.representative_point().coords[0]))
            elif function == "" and lane.allows("pedestrian") and not lane.allows("passenger"):
                n = max(int(line.length / SIDEWALK_NODE_SPACING), 1)
                nodes += [tuple(line.interpolate(k / n, normalized=True).coords[0]) for k in range(n + 1)]
    return [p for p in nodes if inside.contains(Point(p)) and near_walkways.contains(Point(p))]


@lru_cache(maxsize=16)
def scenario_from_net(net_file: str | Path, center: tuple[float, float] | None = None, size: float = 40.0,
                      vclass: str = "passenger") -> Scenario:
    """The static map of the ``size`` m square of ``net_file`` centred on ``center`` (network
    coordinates, m; default: :func:`busiest_crossing`), in window coordinates (the scenario's
    ``origin`` is ``center``).  ``vclass``: the ego's SUMO vehicle class."""
    if not (10.0 <= size <= 400.0):
        raise NetworkError(f"window size must be in [10, 400] m, got {size}")
    net = read_net(net_file)
    center = busiest_crossing(net) if center is None else (float(center[0]), float(center[1]))
    half = size / 2
    drivable, walkable = surfaces(net, center, half, vclass)
    if drivable.area < 1.0:
        raise NetworkError(f"no lane for vClass {vclass} in the {size:g} m window around "
                           f"({center[0]:.1f}, {center[1]:.1f}) of {net_file}")
    road = close_slivers(unary_union([drivable, walkable])).intersection(box(-half, -half, half, half))
    goals = _edge_points(walkable if walkable.area > 1.0 else road, half, GOAL_INSET)
    starts, ego_goals = _ego_ends(net, center, half, vclass)
    clearance = clearance_of(road, half)
    nodes = _roadmap_nodes(net, center, half, walkable) + goals + ego_goals
    waypoints, wdist = roadmap_over(np.asarray(nodes, np.float64).reshape(-1, 2), clearance, half)
    return Scenario(
        name=f"{Path(net_file).name.split('.')[0]}@{center[0]:.1f},{center[1]:.1f}",
        half=half,
        net_file=Path(net_file),
        road=road,
        buildings=buildings_of(road, half, tolerance=0.2),
        ped_goals=np.asarray(goals, np.float64).reshape(-1, 2),
        ego_starts=np.asarray(starts, np.float64).reshape(-1, 3),
        ego_goals=np.asarray(ego_goals, np.float64).reshape(-1, 2),
        clearance=clearance,
        waypoints=waypoints,
        waypoint_dist=wdist,
        origin=center,
    )


__all__ = ["busiest_crossing", "crossings_per_junction", "read_net", "scenario_from_net", "surfaces"]
