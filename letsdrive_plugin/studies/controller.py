"""One vehicle of a user's SUMO simulation driven by one of our planners, inside their own loop.

The user's loop owns ``simulationStep``; :meth:`LetsDriveController.step` is called once per
step after it.  The controller

- waits until its vehicle has departed and is inside the window (a square around a junction);
- takes the vehicle over (speed and lane-change modes off), reads its route and builds the
  reference path along the route's lanes to where the route leaves the window (the goal);
- every step reads the persons (position, speed, angle) and the other vehicles near the car —
  it never moves them — integrates our kinematic car for the user's step length, and places the
  vehicle with ``moveToXY(keepRoute=3)`` (exact pose, mapped onto its own route, so the route
  survives); the planner decides at its own rate, its command holding in between;
- a red light ahead becomes a row of standing agents on the stop line, which every planner
  avoids like pedestrians who never yield; other vehicles and bicycles are their outline
  points moving at constant velocity;
- hands the vehicle back at the goal, when it leaves the window, after ``max_time`` or on
  :meth:`release`: SUMO's speed and lane-change modes are restored and its models take over on
  the lane the vehicle is on.

The POMDP planners assume PORCA pedestrians who yield to the car; SUMO's striping model does not
yield (persons on a crossing with a green light walk on), which the study's collision rate shows.
Collisions are our own geometric checks (the car's footprint against persons' discs and other
vehicles' boxes), since SUMO misses many person-vehicle overlaps.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, replace

import numpy as np
from shapely.geometry import Polygon

from sumo_scenarios import Scenario, UserError
from sumo_scenarios.window import crossings_per_junction, read_net, scenario_from_net

from ..physics.collision import MIN_COLLISION_SPEED, hits_building, pedestrians_hit
from ..physics.vehicle import CarState, VehicleParams
from ..planners import Observation, Planner, Task, make_planner
from ..sim.drive import DecisionStats, peds_near
from ..sim.sumo_bridge import front_bumper, navigational_angle, yaw_of
from .route import resample, route_polyline

WAITING, DRIVING, RELEASED = "waiting", "driving", "released"
GOAL_INSET = 2.0  # m inside the window's edge: where the route's goal lies
TAKEOVER_INSET = 3.0  # m inside the window's edge before the controller takes the car over
SEE_VEHICLES = 30.0  # m; other vehicles within this range of the car are seen
STOP_LINE_POINTS = np.linspace(-1.5, 1.5, 7)  # m across the lane: a red light's standing agents
PERSON_RADIUS = 0.25  # m, as the crowd's


@dataclass(frozen=True)
class StudySettings:
    """size: m, the window's side.  center: network (x, y) of the window's centre (default: the
    junction on the vehicle's route ahead with the most pedestrian crossings).  max_time: s the controller may drive
    before it hands back.  goal_tolerance: m.  vclass: the ego's SUMO class (its drivable lanes)."""

    size: float = 40.0
    center: tuple[float, float] | None = None
    max_time: float = 120.0
    goal_tolerance: float = 2.0
    vclass: str = "passenger"


class LetsDriveController:
    """Drives SUMO vehicle ``vehicle_id`` with ``planner`` (a name or a :class:`Planner`) through
    one window of the network.  ``connection``: ``libsumo`` (default) or a ``traci``
    connection.  ``vehicle``: our car's size and limits; ``max_speed`` (m/s) and ``max_accel``
    (m/s^2, the size of Accelerate/Decelerate) override its own (a study's 6 m/s car needs more
    than the cart's 1.5 m/s^2 to stop within its planners' horizon).  ``seed``: the planner's randomness.  After a drive, :meth:`row` is its JSON row."""

    def __init__(self, vehicle_id: str, planner: str | Planner = "nh-porca", connection=None,
                 settings: StudySettings = StudySettings(), vehicle: VehicleParams = VehicleParams(),
                 max_speed: float | None = None, seed: int = 0, max_accel: float | None = None, **planner_config):
        if connection is None:
            import libsumo as connection
        self.conn, self.vid, self.settings, self.seed = connection, vehicle_id, settings, seed
        limits = {k: float(v) for k, v in (("max_speed", max_speed), ("max_accel", max_accel)) if v is not None}
        if any(not v > 0 for v in limits.values()):
            raise UserError(f"max_speed and max_accel must be positive, got {limits}")
        self.vehicle = replace(vehicle, **limits)
        self.planner = make_planner(planner, **planner_config) if isinstance(planner, str) else planner
        self.net_file = self._net_file()
        self.status = WAITING
        self.outcome: str | None = None
        self.scenario: Scenario | None = None
        self.stats = DecisionStats()
        self.ped_collisions = self.vehicle_collisions = self.building_collisions = self.red_light_violations = 0
        self.rear_end_collisions = 0
        self.path_length = 0.0
        self._contact = (False, False, False, False)
        self._tls: tuple | None = None

    def _net_file(self) -> str:
        files = self.conn.simulation.getOption("net-file")
        return files.split(",")[0]

    # --- the user's loop calls this once per simulation step -------------------------------
    def step(self) -> str:
        """Advance the controller by one of the user's steps; returns "waiting", "driving" or
        "released"."""
        if self.status == RELEASED:
            return self.status
        present = self.vid in self.conn.vehicle.getIDList()
        if self.status == WAITING:
            if present:
                self._maybe_take_over()
            return self.status
        if not present:  # removed by the user or SUMO while we drove
            self._finish("vanished", hand_back=False)
            return self.status
        self._drive_one_step()
        return self.status

    def release(self) -> None:
        """Hand the vehicle back to SUMO now."""
        if self.status == DRIVING:
            self._finish("released")
        self.status = RELEASED

    # --- taking over ------------------------------------------------------------------------
    def _sumo_pose(self) -> tuple[float, float, float, float]:
        """The vehicle's rear axle (x, y) in window coordinates, yaw (rad) and speed (m/s)."""
        fx, fy = self.conn.vehicle.getPosition(self.vid)
        yaw = yaw_of(self.conn.vehicle.getAngle(self.vid))
        ox, oy = self.scenario.origin
        front = self.vehicle.front
        return fx - ox - front * math.cos(yaw), fy - oy - front * math.sin(yaw), yaw, self.conn.vehicle.getSpeed(self.vid)

    def _window_center(self) -> tuple[float, float]:
        """The junction ahead on the vehicle's route with the most pedestrian crossings (the
        first of equals)."""
        if self.settings.center is not None:
            return self.settings.center
        net = read_net(self.net_file)
        route = self.conn.vehicle.getRoute(self.vid)
        index = max(self.conn.vehicle.getRouteIndex(self.vid), 0)
        nodes = [net.getEdge(e).getToNode() for e in route[index:]]
        crossings = crossings_per_junction(net)
        best = max(nodes, key=lambda n: crossings.get(n.getID(), 0))  # max keeps the first of equals
        return tuple(float(v) for v in best.getCoord()[:2])

    def _maybe_take_over(self) -> None:
        if self.scenario is None:
            self.scenario = scenario_from_net(self.net_file, self._window_center(), self.settings.size,
                                              self.settings.vclass)
        x, y, yaw, v = self._sumo_pose()
        h = self.scenario.half - TAKEOVER_INSET
        if not (abs(x) < h and abs(y) < h) or self._too_late_for(self._next_light(), min(v, self.vehicle.max_speed)):
            return
        path = self._reference_path(x, y)
        if path is None:
            return
        self.path, self.goal = path, path[-1, :2].copy()
        self.car = CarState(x, y, yaw, min(v, self.vehicle.max_speed))
        self.modes = (self.conn.vehicle.getSpeedMode(self.vid), self.conn.vehicle.getLaneChangeMode(self.vid))
        self.conn.vehicle.setSpeedMode(self.vid, 0)
        self.conn.vehicle.setLaneChangeMode(self.vid, 0)
        sc = self.scenario
        goal_node = sc.ego_goal_node(int(np.argmin(np.hypot(*(sc.ego_goals - self.goal).T)))) if len(sc.ego_goals) \
            else len(sc.waypoints) - 1
        self.planner.reset(Task(sc, self.vehicle, self.goal.copy(), goal_node, self.seed, path))
        self.start_time = self.conn.simulation.getTime()
        self.dt = self.conn.simulation.getDeltaT()
        self.next_decision = self.start_time
        self.command = None
        self.status = DRIVING

    def _reference_path(self, x: float, y: float) -> np.ndarray | None:
        """The route's lanes from the car to where they leave the window (inset ``GOAL_INSET``)."""
        net = read_net(self.net_file)
        lane = self.conn.vehicle.getLaneID(self.vid)
        if not lane:
            return None
        points = route_polyline(net, list(self.conn.vehicle.getRoute(self.vid)),
                                self.conn.vehicle.getRouteIndex(self.vid), lane, ahead=3 * self.scenario.half)
        ox, oy = self.scenario.origin
        path = resample([(px - ox, py - oy) for px, py in points])
        start = int(np.argmin(np.hypot(path[:, 0] - x, path[:, 1] - y)))
        path = path[start:]
        h = self.scenario.half - GOAL_INSET
        outside = np.flatnonzero((np.abs(path[:, 0]) > h) | (np.abs(path[:, 1]) > h))
        end = outside[0] if len(outside) else len(path)
        return path[:end] if end >= 4 else None

    # --- driving ----------------------------------------------------------------------------
    def _observe(self, now: float, vehicles: list, light: tuple | None) -> Observation:
        """What the planner sees at ``now``; ``vehicles`` and ``light`` are this step's
        (:meth:`_vehicle_boxes`, :meth:`_next_light`)."""
        conn, (ox, oy), h = self.conn, self.scenario.origin, self.scenario.half
        ids, pos, vel = [], [], []
        for pid in conn.person.getIDList():
            px, py = conn.person.getPosition(pid)
            px, py = px - ox, py - oy
            if abs(px) > h or abs(py) > h:
                continue
            speed, yaw = conn.person.getSpeed(pid), yaw_of(conn.person.getAngle(pid))
            ids.append(pid)
            pos.append((px, py))
            vel.append((speed * math.cos(yaw), speed * math.sin(yaw)))
        self.ped_pos = np.asarray(pos, float).reshape(-1, 2)
        others = _outline_points(vehicles) + self._stop_line(light)
        return Observation(now - self.start_time, self.car.as_array(), self.ped_pos,
                           np.asarray(vel, float).reshape(-1, 2), self.goal.copy(), np.asarray(ids),
                           np.asarray(others, float).reshape(-1, 4))

    def _vehicle_boxes(self) -> list[tuple[Polygon, float, float]]:
        """Other vehicles near the car: footprint polygon (window coordinates) and velocity."""
        conn, (ox, oy) = self.conn, self.scenario.origin
        out = []
        for other in conn.vehicle.getIDList():
            if other == self.vid:
                continue
            fx, fy = conn.vehicle.getPosition(other)
            fx, fy = fx - ox, fy - oy
            if math.hypot(fx - self.car.x, fy - self.car.y) > SEE_VEHICLES:
                continue
            yaw = yaw_of(conn.vehicle.getAngle(other))
            length, half_w, speed = conn.vehicle.getLength(other), conn.vehicle.getWidth(other) / 2, conn.vehicle.getSpeed(other)
            c, s = math.cos(yaw), math.sin(yaw)
            corners = [(fx - a * c - b * s, fy - a * s + b * c) for a, b in ((0, half_w), (length, half_w),
                                                                          (length, -half_w), (0, -half_w))]
            out.append((Polygon(corners), speed * c, speed * s))
        return out

    def _next_light(self) -> tuple | None:
        lights = self.conn.vehicle.getNextTLS(self.vid)
        return lights[0] if lights else None

    def _braking_distance(self, v: float) -> float:
        return v * v / (2 * self.vehicle.max_accel) + 1.0

    def _too_late_for(self, light, v: float) -> bool:
        """A red or yellow light closer than our car could stop from ``v``: SUMO, which is
        stopping for it, keeps the vehicle until it has stopped or the light has changed."""
        return light is not None and light[3] in "rRuyY" and light[2] < self._braking_distance(v)

    def _stop_line(self, light: tuple | None) -> list[tuple[float, float, float, float]]:
        """A red (or a yellow the car can still stop for) ``light`` ahead as standing agents
        across the path at the stop line."""
        if light is None:
            return []
        _, _, dist, state = light
        stop = state in "rRu" or (state in "yY" and dist > self._braking_distance(self.car.v))
        if not stop or dist > 60.0:
            return []
        # The stop line lies ``dist`` m beyond the front bumper along the path.
        fx, fy = front_bumper(self.car.x, self.car.y, self.car.yaw, self.vehicle.front)
        path = self.path
        start = int(np.argmin(np.hypot(path[:, 0] - fx, path[:, 1] - fy)))
        k = min(start + int(round(dist / 0.5)), len(path) - 1)
        x, y, yaw = path[k]
        nx, ny = -math.sin(yaw), math.cos(yaw)
        return [(x + d * nx, y + d * ny, 0.0, 0.0) for d in STOP_LINE_POINTS]

    def _count_red_light(self, light: tuple | None) -> None:
        """A light left behind while it was red, with the car at its stop line, is a red-light
        violation.  (A light can also drop out of SUMO's list when ``moveToXY`` maps the car onto
        another lane of its route far from the line; that is not a violation.)"""
        key = None if light is None else light[:2]
        if self._tls is not None and key != self._tls[0]:
            _, state, dist = self._tls
            self.red_light_violations += int(state in "rR" and dist <= 2.0 + self.car.v * self.dt)
        self._tls = None if light is None else (key, light[3], light[2])

    def _drive_one_step(self) -> None:
        now = self.conn.simulation.getTime()
        car, veh = self.car, self.vehicle
        # SUMO's state does not change within the step: read the other vehicles and the light once.
        vehicles, light = self._vehicle_boxes(), self._next_light()
        obs = self._observe(now, vehicles, light)
        if now + 1e-9 >= self.next_decision:
            t0 = time.perf_counter()
            self.command = self.planner.act(obs)
            self.stats.add((time.perf_counter() - t0) * 1e3, self.planner.stats(), self.command.accel, car.v,
                           peds_near(self.ped_pos, car.as_array()))
            self.next_decision += self.planner.decision_period * max(1, math.ceil(self.dt / self.planner.decision_period - 1e-9))
        x0, y0 = car.x, car.y
        car.step(self.command.steer, self.command.accel, self.dt, veh, self.command.gear)
        self.path_length += math.hypot(car.x - x0, car.y - y0)
        self._count_contacts(vehicles)
        self._count_red_light(light)
        fx, fy = front_bumper(car.x, car.y, car.yaw, veh.front)
        ox, oy = self.scenario.origin
        self.conn.vehicle.moveToXY(self.vid, "", -1, fx + ox, fy + oy, angle=navigational_angle(car.yaw), keepRoute=3)
        h = self.scenario.half
        if self._at_goal():
            self._finish("success")
        elif abs(car.x) > h or abs(car.y) > h:
            self._finish("left_window")
        elif now + self.dt - self.start_time >= self.settings.max_time - 1e-9:
            self._finish("timeout")

    def _at_goal(self) -> bool:
        """Within ``goal_tolerance`` of the goal, or across the goal line (the path's normal at
        its end) within a lane's width of it: a fast car may pass the goal between two steps."""
        car, (gx, gy, gyaw) = self.car, self.path[-1]
        dx, dy = car.x - gx, car.y - gy
        along, across = dx * math.cos(gyaw) + dy * math.sin(gyaw), -dx * math.sin(gyaw) + dy * math.cos(gyaw)
        tol = self.settings.goal_tolerance
        return math.hypot(dx, dy) <= tol or (along >= 0 and abs(across) <= tol + 1.5)

    def _count_contacts(self, vehicles: list) -> None:
        car, veh = self.car, self.vehicle
        hit_ped = abs(car.v) > MIN_COLLISION_SPEED and len(self.ped_pos) > 0 and len(
            pedestrians_hit(car.x, car.y, car.yaw, veh.front, veh.rear, veh.half_width, self.ped_pos, PERSON_RADIUS)) > 0
        c, s = math.cos(car.yaw), math.sin(car.yaw)

        def box(back: float, front: float) -> Polygon:
            return Polygon([(car.x + a * c - b * s, car.y + a * s + b * c) for a, b in (
                (front, veh.half_width), (back, veh.half_width), (back, -veh.half_width), (front, -veh.half_width))])

        # A vehicle touching only our rear half ran into us (SUMO's followers do not brake for a
        # car that is placed, not driven, by SUMO): counted apart from the ones we hit.
        middle = (veh.front - veh.rear) / 2
        front_half, rear_half = box(middle, veh.front), box(-veh.rear, middle)
        others = [b for b, _, _ in vehicles]
        hit_vehicle = any(front_half.intersects(b) for b in others)
        hit_from_behind = not hit_vehicle and any(rear_half.intersects(b) for b in others)
        hit_building = hits_building(car.x, car.y, car.yaw, veh.front, veh.rear, veh.half_width, self.scenario.grid)
        before = self._contact
        self.ped_collisions += int(hit_ped and not before[0])
        self.vehicle_collisions += int(hit_vehicle and not before[1])
        self.building_collisions += int(hit_building and not before[2])
        self.rear_end_collisions += int(hit_from_behind and not before[3])
        self._contact = (bool(hit_ped), bool(hit_vehicle), bool(hit_building), bool(hit_from_behind))

    def _finish(self, outcome: str, hand_back: bool = True) -> None:
        self.outcome = outcome
        self.end_time = self.conn.simulation.getTime() + (self.dt if hand_back else 0.0)
        if hand_back:
            speed_mode, lane_change_mode = self.modes
            self.conn.vehicle.setSpeedMode(self.vid, speed_mode)
            self.conn.vehicle.setLaneChangeMode(self.vid, lane_change_mode)
            self.conn.vehicle.setSpeed(self.vid, -1)  # SUMO's car-following model takes over again
        self.status = RELEASED

    def row(self) -> dict:
        """The drive's JSON row: the keys of ``letsdrive drive`` plus the study's own."""
        if self.outcome is None:
            raise UserError(f"vehicle {self.vid} was never driven by the controller (it did not enter the window)")
        t = round(self.end_time - self.start_time, 6)
        success = self.outcome == "success"
        return {
            "map": self.scenario.name, "planner": self.planner.name, "seed": self.seed, "outcome": self.outcome,
            "success": success, "collision": self.ped_collisions + self.vehicle_collisions + self.building_collisions > 0,
            "ped_collisions": self.ped_collisions, "building_collisions": self.building_collisions, "time": t,
            "time_to_goal": t if success else None, **self.stats.summary(), "path_length": self.path_length,
            "start_arm": None, "goal_arm": None, "vehicle": self.vid, "vehicle_collisions": self.vehicle_collisions,
            "rear_end_collisions": self.rear_end_collisions,
            "red_light_violations": self.red_light_violations, "max_speed": self.vehicle.max_speed,
            "max_accel": self.vehicle.max_accel,
            "step_length": self.dt, "window": [*self.scenario.origin, 2 * self.scenario.half],
        }


def _outline_points(vehicles: list) -> list[tuple[float, float, float, float]]:
    """Each vehicle (footprint, vx, vy) as its corners and the middles of its ends, moving at its
    velocity."""
    points = []
    for box, vx, vy in vehicles:
        ring = list(box.exterior.coords)[:4]
        mids = [((ring[0][0] + ring[3][0]) / 2, (ring[0][1] + ring[3][1]) / 2),
                ((ring[1][0] + ring[2][0]) / 2, (ring[1][1] + ring[2][1]) / 2)]
        points += [(x, y, vx, vy) for x, y in ring + mids]
    return points


__all__ = ["DRIVING", "LetsDriveController", "RELEASED", "StudySettings", "WAITING"]
