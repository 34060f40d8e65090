"""The car's intended path I (paper §IV-B): a Hybrid A* path to the goal, tracked from the
car's nearest point ahead and replanned when the car strays from it or can no longer reach it
driving forward — or a given reference path (a SUMO route's lanes), followed as it is.

The POMDP planners steer along it, and the history images draw what is left of it.
"""
from __future__ import annotations

import math

import numpy as np

from sumo_scenarios import Scenario

from ..physics.pursuit import path_target, pursuit_steer
from ..physics.vehicle import VehicleParams, wrap_angle
from .hybrid_astar import NoPathError, plan_path


class IntendedPath:
    """path: (P, 3) x, y, yaw (m, rad); index: the car's nearest point on it (only moves on,
    until a replan).  replan_offset: m off the path that triggers a new Hybrid A* search.
    lookahead: m, the pure-pursuit target's distance; once the car is ``drift`` m off the path
    and that target lies behind its rear axle or inside its tightest turning circle, the path is
    replanned too.  reference: (P, 3) a path to follow instead; it is never replanned."""

    def __init__(self, scenario: Scenario, vehicle: VehicleParams, goal: np.ndarray, replan_offset: float = 3.0,
                 reference: np.ndarray | None = None, lookahead: float = 3.0, drift: float = 0.5):
        self.scenario, self.vehicle, self.goal, self.replan_offset = scenario, vehicle, goal, replan_offset
        self.lookahead, self.drift = lookahead, drift
        self.reference = None if reference is None else np.ascontiguousarray(reference, float)
        self.path: np.ndarray | None = self.reference
        self.index = 0
        self._no_path_from: np.ndarray | None = None  # the pose of the last failed search
        self._lost = False

    def _replan(self, car: np.ndarray) -> bool:
        """A new path from the car's pose; False (the old path kept) if there is none."""
        try:
            self.path = plan_path(self.scenario, tuple(car[:3]), tuple(self.goal), self.vehicle)
        except NoPathError:
            self._no_path_from = np.array(car[:3], float)
            if self.path is not None:
                return False
            self.path = np.linspace([car[0], car[1], car[2]], [*self.goal, car[2]], 40)  # head for the goal
        self.index = 0
        return True

    def _reachable(self, car: np.ndarray, tx: float, ty: float) -> bool:
        """Whether driving forward can take the car (x, y, yaw) to (tx, ty): ahead of its rear
        axle and outside both circles it turns on at full steering lock, i.e. on an arc that
        pure pursuit, unclipped, steers no harder than the lock (behind, it asks for 90°)."""
        veh = self.vehicle
        return abs(pursuit_steer(car[0], car[1], car[2], tx, ty, veh.wheelbase, math.pi / 2)) <= veh.max_steer

    def _moved_since_failure(self, car: np.ndarray) -> bool:
        # A search that found nothing from (nearly) this pose would find nothing again.
        f = self._no_path_from
        return f is None or math.hypot(car[0] - f[0], car[1] - f[1]) > 0.2 or abs(
            wrap_angle(car[2] - f[2])) > math.radians(5.0)

    def update(self, car: np.ndarray) -> int:
        """Follow the car (x, y, yaw, ...) to its nearest path point; returns that index."""
        if self.path is None:
            self._replan(car)
        idx, tx, ty = path_target(self.path, car[0], car[1], self.index, self.lookahead)
        offset = math.hypot(self.path[idx, 0] - car[0], self.path[idx, 1] - car[1])
        lost = offset > self.replan_offset or (offset > self.drift and not self._reachable(car, tx, ty))
        if lost and self.reference is None and self._moved_since_failure(car) and self._replan(car):
            idx, lost = 0, False
        self.index, self._lost = idx, lost
        return idx

    @property
    def no_path_from(self) -> np.ndarray | None:
        """The pose (x, y, yaw) of the last search that found no forward path (None: none)."""
        return self._no_path_from

    def stranded(self, car: np.ndarray) -> bool:
        """Whether, at the last :meth:`update`, the car (x, y, yaw, ...) had lost its path and no
        forward path leads from (nearly) its pose to the goal: a dead end without reverse."""
        return self._lost and self._no_path_from is not None and not self._moved_since_failure(car)

    def turn_near(self, behind: float, ahead: float) -> float:
        """rad the path's heading sweeps from ``behind`` m before the car's nearest point to
        ``ahead`` m after it (0 before there is a path)."""
        if self.path is None:
            return 0.0
        along = np.concatenate(([0.0], np.cumsum(np.hypot(*np.diff(self.path[:, :2], axis=0).T))))
        lo, hi = np.searchsorted(along, (along[self.index] - behind, along[self.index] + ahead))
        return float(np.ptp(np.unwrap(self.path[lo:hi + 1, 2])))

    def remaining(self) -> np.ndarray:
        """(P', 2) the path from the car's nearest point on (a view)."""
        return self.path[self.index:, :2]
