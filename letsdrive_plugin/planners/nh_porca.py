"""NH-PORCA, the paper's local collision-avoidance baseline.

The car is a PORCA agent (its discs, the vehicle's share of responsibility) whose preferred
velocity points at its goal along the roadmap (or along the task's reference path); the
velocity is constrained to a cone around the current heading (non-holonomic) and executed by
pure pursuit toward the point that velocity reaches in ``lookahead_time`` seconds.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from sumo_scenarios.visibility import route_target

from ..physics.collision import car_discs
from ..physics.porca import PorcaParams, vehicle_velocity
from ..physics.pursuit import path_target, pursuit_steer
from .base import Command, Observation, Planner, Task


@dataclass(frozen=True)
class NHPorcaConfig:
    """rate_hz: decisions per second.  cone_deg: half-angle of admissible velocity directions
    around the heading.  lookahead_time (s) and min_lookahead (m): the pure-pursuit target.
    route_clearance: m the car's centre line keeps from buildings when routing.  With a
    reference path (a SUMO route's lanes) the car steers along it, toward the point
    ``min_lookahead + v path_lookahead_time`` ahead, and PORCA sets only its speed, within
    ``path_cone_deg`` of the heading."""

    rate_hz: float = 10.0
    cone_deg: float = 30.0
    lookahead_time: float = 1.5
    min_lookahead: float = 2.0
    route_clearance: float = 1.2
    path_lookahead_time: float = 0.6
    path_cone_deg: float = 3.0


class NHPorca(Planner):
    name = "nh-porca"

    def __init__(self, config: NHPorcaConfig = NHPorcaConfig(), porca: PorcaParams = PorcaParams()):
        self.config = config
        self.porca = porca
        self.cfg = porca.as_array()
        self.decision_period = 1.0 / config.rate_hz

    def reset(self, task: Task) -> None:
        super().reset(task)
        self.offsets, self.radii = task.vehicle.discs()
        # The car must see what it has to stop for: a horizon no shorter than its braking time
        # and neighbours out to where it gets in that time (the paper's 1.5 m/s cart keeps the
        # authors' 1 s and 4 m; a study's 6 m/s car brakes for 2 s over 13 m).
        veh, p = task.vehicle, self.porca
        horizon = max(p.car_time_horizon, veh.max_speed / veh.max_accel)
        self.cfg = replace(p, car_time_horizon=horizon,
                           car_neighbor_dist=max(p.car_neighbor_dist, veh.max_speed * horizon + 1.0)).as_array()
        self.index = 0  # the car's nearest point on the reference path, if the task has one

    def act(self, obs: Observation) -> Command:
        sc, veh, c = self.task.scenario, self.task.vehicle, self.config
        x, y, yaw, v = obs.car
        if self.task.path is None:
            tx, ty = route_target(sc.grid, sc.roadmap, x, y, self.task.goal_node, c.route_clearance)
        else:
            self.index, tx, ty = path_target(self.task.path, x, y, self.index, c.min_lookahead + v * c.path_lookahead_time)
        ped_pos, ped_vel = obs.ped_pos, obs.ped_vel
        if obs.others is not None and len(obs.others):
            ped_pos, ped_vel = np.vstack([ped_pos, obs.others[:, :2]]), np.vstack([ped_vel, obs.others[:, 2:]])
        d = math.hypot(tx - x, ty - y)
        speed = min(veh.max_speed, d)
        pref = (speed * (tx - x) / max(d, 1e-9), speed * (ty - y) / max(d, 1e-9))
        disc_pos, disc_vel, _ = car_discs(x, y, yaw, v, self.offsets, self.radii)
        # Along a reference path PORCA may only pick a speed along the heading (a narrow cone):
        # a sideways escape, projected onto the heading, drove through stop lines.
        cone = c.path_cone_deg if self.task.path is not None else c.cone_deg
        vx, vy = vehicle_velocity(disc_pos, self.radii, disc_vel[0], pref[0], pref[1], yaw,
                                  math.radians(cone), veh.max_speed, ped_pos, ped_vel,
                                  len(ped_pos), sc.obstacles, self.cfg, self.decision_period)
        target_speed = math.hypot(vx, vy)
        if self.task.path is not None:  # keep to the lanes: PORCA sets the speed, the path the steering
            target_speed = max(vx * math.cos(yaw) + vy * math.sin(yaw), 0.0)
            if obs.others is not None and len(obs.others):
                target_speed = min(target_speed, self._stopping_speed(obs.others, x, y, yaw))
            steer = pursuit_steer(x, y, yaw, tx, ty, veh.wheelbase, veh.max_steer)
        elif target_speed > 1e-3:
            ld = max(c.min_lookahead, target_speed * c.lookahead_time)
            steer = pursuit_steer(x, y, yaw, x + ld * vx / target_speed, y + ld * vy / target_speed,
                                  veh.wheelbase, veh.max_steer)
        else:
            steer = 0.0
        accel = float(np.clip((target_speed - v) / self.decision_period, -veh.max_accel, veh.max_accel))
        return Command(float(steer), accel)

    def _stopping_speed(self, others: np.ndarray, x: float, y: float, yaw: float) -> float:
        """The fastest speed (m/s) at which the car still stops 1 m short of anything standing in
        its lane ahead (a red light's stop line, a queue): PORCA expects others to share the
        avoidance, and these never do."""
        veh = self.task.vehicle
        c, s = math.cos(yaw), math.sin(yaw)
        dx, dy = others[:, 0] - x, others[:, 1] - y
        lon, lat = c * dx + s * dy, -s * dx + c * dy
        standing = (np.hypot(others[:, 2], others[:, 3]) < 0.5) & (lon > veh.front) & (np.abs(lat) < veh.half_width + 0.5)
        if not standing.any():
            return math.inf
        gap = float(np.min(lon[standing])) - veh.front - 1.0
        # Braking at half the car's deceleration leaves room for the decisions' lag.
        return math.sqrt(veh.max_accel * max(gap, 0.0))
