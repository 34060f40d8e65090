"""Backing out of a dead end: the way on for a car no forward path can take to its goal.

The paper's car has no reverse gear, so a car that ran past a tight turn into a dead end, or
stopped nose-in against a building at a corner it must turn past, stands there until the drive
times out (BENCHMARKS.md, the frozen timeouts).  A :class:`Manoeuvre` is planned by Hybrid A*
with reverse arcs (:func:`~letsdrive_plugin.driving.hybrid_astar.plan_manoeuvre`) from where the
car stands and driven up to the end of its first reversing stretch, slowly, by pure pursuit
(mirrored for reverse) and waiting for any pedestrian in the way; then the car stops and the
planner's own search takes over on a forward path from there.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from sumo_scenarios import Scenario

from ..driving.hybrid_astar import NoPathError, plan_manoeuvre
from ..physics.collision import box_gap_sq, hits_building
from ..physics.pursuit import path_target, pursuit_steer
from ..physics.vehicle import VehicleParams, bicycle_step
from .base import Command

STOPPED = 0.02  # m/s: slower than this the car counts as standing, and may change gear


@dataclass(frozen=True)
class ManoeuvreConfig:
    """speed: m/s, forward or backing up.  lookahead: m, pure pursuit along the manoeuvre.
    end_tolerance: m short of a stretch's end at which the car stops.  clear: m of the arc ahead
    (or behind, backing up) checked for pedestrians; the car waits while that stretch would take
    its footprint within ``margin`` m of a pedestrian's disc."""

    speed: float = 0.75
    lookahead: float = 1.0
    end_tolerance: float = 0.1
    clear: float = 1.0
    margin: float = 0.3


class Manoeuvre:
    """One manoeuvre: its stretches of one gear each, up to the end of the first reversing one,
    driven by :meth:`command` until it returns None.  ``ped_radius``: m, the pedestrians' disc
    (the crowd's)."""

    def __init__(self, stretches: list[tuple[np.ndarray, int]], scenario: Scenario, vehicle: VehicleParams,
                 ped_radius: float, config: ManoeuvreConfig = ManoeuvreConfig()):
        self.stretches, self.scenario, self.vehicle, self.config = stretches, scenario, vehicle, config
        self.ped_radius = ped_radius
        self.current, self.index = 0, 0

    @classmethod
    def plan(cls, scenario: Scenario, vehicle: VehicleParams, car: np.ndarray, goal: np.ndarray, ped_radius: float,
             config: ManoeuvreConfig = ManoeuvreConfig()) -> Manoeuvre | None:
        """The manoeuvre from the car (x, y, yaw, ...) towards its goal, or None where Hybrid A*
        finds none or it never backs up (a forward path the car can take by itself)."""
        try:
            path, gear = plan_manoeuvre(scenario, tuple(car[:3]), tuple(goal[:2]), vehicle)
        except NoPathError:
            return None
        if not (gear < 0).any():
            return None
        # Stretches of one gear; each starts at the pose the one before ends on.
        cut = np.nonzero(np.diff(gear))[0] + 1
        bounds = [0, *cut, len(gear)]
        stretches = []
        for a, b in zip(bounds[:-1], bounds[1:]):
            stretches.append((path[max(a - 1, 0):b], int(gear[a])))
            if gear[a] < 0:
                break
        return cls(stretches, scenario, vehicle, ped_radius, config)

    def command(self, car: np.ndarray, ped_pos: np.ndarray, dt: float) -> Command | None:
        """The command for the next ``dt`` s for the car (x, y, yaw, v) among pedestrians
        (N, 2) m, or None once the manoeuvre is done and the car stands at its end."""
        cfg, veh = self.config, self.vehicle
        x, y, yaw, v = (float(c) for c in car[:4])
        while True:
            points, gear = self.stretches[self.current]
            self.index, tx, ty = path_target(points, x, y, self.index, cfg.lookahead)
            left = _length(points[self.index:])  # m to the stretch's end
            done = left <= cfg.end_tolerance
            if not (done and abs(v) < STOPPED):
                break
            if self.current == len(self.stretches) - 1:
                return None
            self.current, self.index = self.current + 1, 0
        if gear > 0:
            steer = pursuit_steer(x, y, yaw, tx, ty, veh.wheelbase, veh.max_steer)
        else:  # backing up is driving forward with the heading turned round and the wheel mirrored
            steer = -pursuit_steer(x, y, yaw + math.pi, tx, ty, veh.wheelbase, veh.max_steer)
        target = 0.0 if done or self._blocked(x, y, yaw, gear, steer, ped_pos) else min(
            cfg.speed, math.sqrt(2.0 * veh.max_accel * max(left - cfg.end_tolerance, 0.0)))
        if target > 0.0 and self._would_hit_building(x, y, yaw, gear * target, steer, dt):
            target = 0.0
        # Braking is full: the gear's speed limit at 0 then stops the car exactly.
        accel = -gear * veh.max_accel if target == 0.0 else min(max((gear * target - v) / dt, -veh.max_accel),
                                                               veh.max_accel)
        return Command(float(steer), float(accel), gear)

    def _blocked(self, x: float, y: float, yaw: float, gear: int, steer: float, ped_pos: np.ndarray) -> bool:
        """Whether the next ``clear`` m of the arc the car is on bring its footprint within
        ``margin`` m of a pedestrian, and nearer to her than it stands now (one pressed
        against a standing car's side does not hold it there when it moves away from her)."""
        cfg, veh = self.config, self.vehicle
        if len(ped_pos) == 0:
            return False
        ped_pos = np.asarray(ped_pos, float)
        now = _gaps(x, y, yaw, veh, ped_pos)
        reach = cfg.margin + self.ped_radius
        for d in np.linspace(0.25, cfg.clear, 4):
            nx, ny, nyaw, _ = bicycle_step(x, y, yaw, float(gear), steer, 0.0, d, veh.wheelbase, veh.max_steer, 1.0)
            gap = _gaps(nx, ny, nyaw, veh, ped_pos)
            if np.any((gap < reach) & (gap < now - 1e-3)):
                return True
        return False

    def _would_hit_building(self, x, y, yaw, v, steer, dt) -> bool:
        veh = self.vehicle
        nx, ny, nyaw, _ = bicycle_step(x, y, yaw, v, steer, 0.0, dt, veh.wheelbase, veh.max_steer, veh.max_speed)
        return hits_building(nx, ny, nyaw, veh.front, veh.rear, veh.half_width, self.scenario.grid)


def _gaps(x: float, y: float, yaw: float, veh: VehicleParams, ped_pos: np.ndarray) -> np.ndarray:
    """(N,) m from the car's footprint at (x, y, yaw) to each pedestrian's centre."""
    c, s = math.cos(yaw), math.sin(yaw)
    return np.sqrt([box_gap_sq(p[0], p[1], x, y, c, s, veh.front, veh.rear, veh.half_width) for p in ped_pos])


def _length(points: np.ndarray) -> float:
    """m along a (P, >=2) polyline."""
    return float(np.hypot(*np.diff(points[:, :2], axis=0).T).sum()) if len(points) > 1 else 0.0
