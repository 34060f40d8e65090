"""NH-PORCA, the paper's local collision-avoidance baseline.

The car is a PORCA agent (its discs, the vehicle's share of responsibility) whose preferred
velocity points at its goal along the roadmap (or along the task's reference path); the velocity is constrained to a cone around
the current heading (non-holonomic) and executed by pure pursuit toward the point that
velocity reaches in ``lookahead_time`` seconds.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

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
    ``min_lookahead + v path_lookahead_time`` ahead, and PORCA sets only its speed."""

    rate_hz: float = 10.0
    cone_deg: float = 30.0
    lookahead_time: float = 1.5
    min_lookahead: float = 2.0
    route_clearance: float = 1.2
    path_lookahead_time: float = 0.6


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
        vx, vy = vehicle_velocity(disc_pos, self.radii, disc_vel[0], pref[0], pref[1], yaw,
                                  math.radians(c.cone_deg), veh.max_speed, ped_pos, ped_vel,
                                  len(ped_pos), sc.obstacles, self.cfg, self.decision_period)
        target_speed = math.hypot(vx, vy)
        if self.task.path is not None:  # keep to the lanes: PORCA sets the speed, the path the steering
            target_speed = max(vx * math.cos(yaw) + vy * math.sin(yaw), 0.0)
            steer = pursuit_steer(x, y, yaw, tx, ty, veh.wheelbase, veh.max_steer)
        elif target_speed > 1e-3:
            ld = max(c.min_lookahead, target_speed * c.lookahead_time)
            steer = pursuit_steer(x, y, yaw, x + ld * vx / target_speed, y + ld * vy / target_speed,
                                  veh.wheelbase, veh.max_steer)
        else:
            steer = 0.0
        accel = float(np.clip((target_speed - v) / self.decision_period, -veh.max_accel, veh.max_accel))
        return Command(float(steer), accel)
