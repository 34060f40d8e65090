"""A built map ready to drive on: SUMO files, road surface, buildings, goals, ego start/goal.

Everything here is static data derived from the network netconvert produced, so the road
surface the crowd walks on is exactly SUMO's lanes and junction polygon.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property, lru_cache
from pathlib import Path

import cv2
import numpy as np
import shapely
import sumolib
from shapely.geometry import LineString, Polygon, box
from shapely.ops import unary_union

from .catalog import get_map
from .errors import NetworkError
from .geometry import ClearanceGrid, Obstacles, Roadmap, polygon_obstacles
from .netbuild import build_network
from .spec import MapSpec, arm_polyline, ray_to_boundary
from .visibility import segment_clear

RASTER_RES = 0.1  # m per pixel of the road mask / clearance field
EGO_INSET = 6.0  # m from the map edge to the ego start and goal points, along the arm
GOAL_EDGE_INSET = 0.5  # m between a pedestrian goal and the road's edge


@dataclass(frozen=True)
class Scenario:
    """A map with all static data a drive needs. Coordinates in metres, map centred at 0.

    name: the map's name.  half: m from the centre to the square's edge.  net_file: the SUMO
    network it comes from.  spec: the :class:`MapSpec` of a generated map (None for a window
    cut from a user's network, :mod:`sumo_scenarios.window`).  origin: (2,) the network
    coordinates of the map's centre (a point p of the map is ``p + origin`` in the network).

    road: drivable and walkable surface (union of SUMO lanes and the junction polygon).
    buildings: the rest of the square, as polygons (counter-clockwise exteriors).
    ped_goals: (G, 2) pedestrian destinations, both sides of every arm's end; the "stop"
        intention is the extra index G (see :attr:`n_intentions`).
    ego_starts: (A, 3) per arm, (x, y, yaw) of a start in the right half of the road,
        facing the junction.  ego_goals: (A, 2) per arm, a goal in the outgoing half.
    clearance: (H, W) float32 distance (m) from each raster cell to the nearest building;
        cell (r, c) covers x = -half + (c + 0.5) * res, y = half - (r + 0.5) * res.
    waypoints: (M, 2) nodes of a coarse roadmap (centre, via points, then the G pedestrian
        goals, then the A ego goals) and ``waypoint_dist`` (M, M) shortest road distances.

    The compiled code takes these as bundles built once per map: :attr:`grid`,
    :attr:`roadmap` and :attr:`obstacles` (:mod:`sumo_scenarios.geometry`).
    """

    name: str
    half: float
    net_file: Path
    road: shapely.Geometry
    buildings: tuple[Polygon, ...]
    ped_goals: np.ndarray
    ego_starts: np.ndarray
    ego_goals: np.ndarray
    clearance: np.ndarray
    waypoints: np.ndarray
    waypoint_dist: np.ndarray
    spec: MapSpec | None = None
    origin: tuple[float, float] = (0.0, 0.0)

    @cached_property
    def grid(self) -> ClearanceGrid:
        return ClearanceGrid(self.clearance, float(self.half), RASTER_RES)

    @cached_property
    def roadmap(self) -> Roadmap:
        return Roadmap(self.waypoints, self.waypoint_dist)

    @cached_property
    def obstacles(self) -> Obstacles:
        return polygon_obstacles(self.buildings)

    @property
    def sumocfg(self) -> Path:
        """The generated map's SUMO configuration (network, no demand)."""
        if self.spec is None:
            raise NetworkError(f"{self.name} is a window of a user's network: it has no generated .sumocfg")
        return self.net_file.with_name(f"{self.name}.sumocfg")

    @property
    def n_intentions(self) -> int:
        """Walking goals plus the stop intention."""
        return len(self.ped_goals) + 1

    def goal_node(self, goal_index: int) -> int:
        """Roadmap node of pedestrian goal ``goal_index``."""
        return len(self.waypoints) - len(self.ego_goals) - len(self.ped_goals) + goal_index

    def ego_goal_node(self, arm: int) -> int:
        """Roadmap node of the ego goal on ``arm``."""
        return len(self.waypoints) - len(self.ego_goals) + arm

    def arm_turn(self, start: int, goal: int) -> float:
        """rad from the heading of a start on arm ``start`` to the heading leaving along arm
        ``goal``, in (-pi, pi] (negative: a right turn)."""
        turn = self.ego_starts[goal][2] + math.pi - self.ego_starts[start][2]
        return float(math.atan2(math.sin(turn), math.cos(turn)))

    def clearance_at(self, x: float, y: float) -> float:
        """Distance (m) from (x, y) to the nearest building, 0 inside one."""
        r, c = world_to_cell(self, x, y)
        return float(self.clearance[r, c])


TURNS = ("right", "ahead", "left")
TURN_DEG = 40.0  # a drive whose goal arm leaves more than this right or left of its start turns


def turn_class(turn_deg: float) -> str:
    """"right", "ahead" or "left" for a turn of ``turn_deg`` degrees (negative: right)."""
    return "right" if turn_deg < -TURN_DEG else "left" if turn_deg > TURN_DEG else "ahead"


def world_to_cell(sc: Scenario, x: float, y: float) -> tuple[int, int]:
    n = sc.clearance.shape[0]
    c = int(np.clip((x + sc.half) / RASTER_RES, 0, n - 1))
    r = int(np.clip((sc.half - y) / RASTER_RES, 0, n - 1))
    return r, c


@lru_cache(maxsize=8)
def read_net(net_file: str | Path) -> sumolib.net.Net:
    """The network with internal lanes, crossings and walkingareas; one clear error if it cannot
    be read."""
    path = Path(net_file)
    if not path.is_file():
        raise NetworkError(f"no SUMO network at {path}")
    try:
        return sumolib.net.readNet(str(path), withInternal=True, withPedestrianConnections=True)
    except Exception as exc:  # sumolib raises bare SAX/Value errors on broken files
        raise NetworkError(f"cannot read SUMO network {path}: {exc}") from None


def lane_polygon(lane, origin: tuple[float, float] = (0.0, 0.0)) -> Polygon | None:
    """A lane's surface (its shape widened to its width), shifted by ``-origin``; None for a
    lane without two shape points."""
    shape = [(x - origin[0], y - origin[1]) for x, y, *_ in lane.getShape()]
    if len(shape) < 2:
        return None
    return LineString(shape).buffer(lane.getWidth() / 2, cap_style="flat", join_style="mitre")


def close_slivers(surface: shapely.Geometry) -> shapely.Geometry:
    """A morphological closing: heals the slivers netconvert leaves between lane polygons and
    junction shapes (visible on curved arms); it rounds concave road corners by 0.25 m."""
    return surface.buffer(0.25, join_style="round").buffer(-0.25, join_style="round")


def road_surface(net_file: Path, spec: MapSpec) -> shapely.Geometry:
    """Union of lane polygons and junction shapes of a SUMO net, clipped to the map square."""
    net = read_net(net_file)
    pieces = []
    for edge in net.getEdges(withInternal=True):
        if edge.getFunction() == "walkingarea":
            raise NetworkError(
                f"{net_file} has walkingareas; person.moveToXY onto them crashes SUMO 1.28 "
                "(sumo#17257): build it without sidewalks/crossings/walkingareas"
            )
        pieces += [poly for poly in map(lane_polygon, edge.getLanes()) if poly is not None]
    for node in net.getNodes():
        if len(node.getShape()) >= 3:
            pieces.append(Polygon(node.getShape()).buffer(0))
    if not pieces:
        raise NetworkError(f"SUMO network {net_file} has no lanes")
    h = spec.half
    road = close_slivers(unary_union(pieces))
    road = unary_union([
        Polygon(p.exterior, [r for r in p.interiors if Polygon(r).area > 2.0])
        for p in getattr(road, "geoms", [road])
    ])
    return road.intersection(box(-h, -h, h, h))


def buildings_of(road: shapely.Geometry, h: float, tolerance: float = 0.05) -> tuple[Polygon, ...]:
    """The square of half-size ``h`` minus ``road``, as counter-clockwise polygons simplified to
    ``tolerance`` m (slivers under 0.5 m^2 dropped)."""
    rest = box(-h, -h, h, h).difference(road)
    polys = [rest] if rest.geom_type == "Polygon" else list(getattr(rest, "geoms", []))
    out = []
    for p in polys:
        if p.geom_type != "Polygon" or p.area < 0.5:
            continue
        out.append(shapely.geometry.polygon.orient(p.simplify(tolerance), 1.0))
    return tuple(out)


def clearance_of(road: shapely.Geometry, h: float) -> np.ndarray:
    """(H, W) float32 m from each cell of the square to the nearest point off ``road``; the
    square's open edge does not count as a wall."""
    n = int(round(2 * h / RASTER_RES))
    mask = np.zeros((n, n), np.uint8)

    def pixels(ring) -> np.ndarray:  # fixed-point (4 fractional bits) pixel coordinates
        xy = np.asarray(ring.coords)
        return np.round(np.stack(((xy[:, 0] + h) / RASTER_RES, (h - xy[:, 1]) / RASTER_RES), 1) * 16).astype(np.int32)

    for poly in getattr(road, "geoms", [road]):
        cv2.fillPoly(mask, [pixels(poly.exterior)], 1, shift=4)
        for hole in poly.interiors:
            cv2.fillPoly(mask, [pixels(hole)], 0, shift=4)
    # Pad with road so that the open map edge does not count as a wall.
    padded = cv2.copyMakeBorder(mask, 1, 1, 1, 1, cv2.BORDER_CONSTANT, value=1)
    dist = cv2.distanceTransform(padded, cv2.DIST_L2, 5)[1:-1, 1:-1]
    return (dist * RASTER_RES).astype(np.float32)


def _arm_point(line: list[tuple[float, float]], inset: float, lateral: float, inward: bool) -> tuple[float, float, float]:
    """Point ``inset`` m from the arm's edge end, shifted ``lateral`` m to the right of the travel
    direction (inward = towards the junction), with that direction's yaw."""
    (x1, y1), (x0, y0) = line[-1], line[-2]
    seg = math.hypot(x1 - x0, y1 - y0)
    t = min(inset, seg - 0.5) / seg
    px, py = x1 + (x0 - x1) * t, y1 + (y0 - y1) * t
    yaw = math.atan2(y0 - y1, x0 - x1) if inward else math.atan2(y1 - y0, x1 - x0)
    return px + lateral * math.sin(yaw), py - lateral * math.cos(yaw), yaw


def roadmap_over(points: np.ndarray, clearance: np.ndarray, half: float) -> tuple[np.ndarray, np.ndarray]:
    """Visibility graph over ``points`` (M, 2) on the clearance field: (points, (M, M) shortest
    road distances, inf between points no path joins)."""
    pts = np.asarray(points, np.float64)
    m = len(pts)
    grid = ClearanceGrid(clearance, float(half), RASTER_RES)
    dist = np.full((m, m), np.inf)
    for i in range(m):
        dist[i, i] = 0.0
        for j in range(i + 1, m):
            if segment_clear(grid, pts[i, 0], pts[i, 1], pts[j, 0], pts[j, 1], 0.3):
                dist[i, j] = dist[j, i] = float(np.hypot(*(pts[i] - pts[j])))
    for k in range(m):  # Floyd-Warshall; m is a few dozen
        dist = np.minimum(dist, dist[:, k : k + 1] + dist[k : k + 1, :])
    return pts, dist


@lru_cache(maxsize=32)
def load_scenario(name_or_path: str | MapSpec) -> Scenario:
    """Build (or reuse the cached) network of a map and derive its static data."""
    spec = name_or_path if isinstance(name_or_path, MapSpec) else get_map(name_or_path)
    folder = build_network(spec)
    road = road_surface(folder / f"{spec.name}.net.xml", spec)
    h = spec.half
    goals, starts, ego_goals = [], [], []
    for i, arm in enumerate(spec.arms):
        line = arm_polyline(spec, i)
        (x1, y1), (x0, y0) = line[-1], line[-2]
        seg = math.hypot(x1 - x0, y1 - y0)
        ux, uy = (x1 - x0) / seg, (y1 - y0) / seg
        off = arm.width / 2 - GOAL_EDGE_INSET
        # Where each kerb-side line (parallel to the arm, ``off`` from its centre) meets the edge.
        goals += [ray_to_boundary(x0 - uy * side, y0 + ux * side, ux, uy, h) for side in (off, -off)]
        starts.append(_arm_point(line, EGO_INSET, arm.width / 4, inward=True))
        ego_goals.append(_arm_point(line, EGO_INSET, arm.width / 4, inward=False)[:2])
    clearance = clearance_of(road, h)
    goals_arr = np.clip(np.asarray(goals, np.float64), -h + 1e-3, h - 1e-3)
    ego_goals_arr = np.asarray(ego_goals, np.float64)
    # Nodes: the junction centre, the arms' via points, then the targets (goals last).
    nodes = [spec.center, *[p for a in spec.arms for p in a.via], *goals_arr, *ego_goals_arr]
    waypoints, wdist = roadmap_over(np.asarray(nodes, np.float64), clearance, h)
    return Scenario(
        name=spec.name,
        half=spec.half,
        net_file=folder / f"{spec.name}.net.xml",
        road=road,
        buildings=buildings_of(road, h),
        ped_goals=goals_arr,
        ego_starts=np.asarray(starts, np.float64),
        ego_goals=ego_goals_arr,
        clearance=clearance,
        waypoints=waypoints,
        waypoint_dist=wdist,
        spec=spec,
    )
