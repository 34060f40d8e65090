"""The car's intended path I (paper §IV-B): a Hybrid A* path to the goal, tracked from the
car's nearest point ahead and replanned when the car strays from it — or a given reference
path (a SUMO route's lanes), followed as it is.

The POMDP planners steer along it, and the history images draw what is left of it.
"""
from __future__ import annotations

import math

import numpy as np

from sumo_scenarios import Scenario

from ..physics.pursuit import path_target
from ..physics.vehicle import VehicleParams
from .hybrid_astar import NoPathError, plan_path


class IntendedPath:
    """path: (P, 3) x, y, yaw (m, rad); index: the car's nearest point on it (only moves on,
    until a replan).  replan_offset: m off the path that triggers a new Hybrid A* search.
    reference: (P, 3) a path to follow instead; it is never replanned."""

    def __init__(self, scenario: Scenario, vehicle: VehicleParams, goal: np.ndarray, replan_offset: float = 3.0,
                 reference: np.ndarray | None = None):
        self.scenario, self.vehicle, self.goal, self.replan_offset = scenario, vehicle, goal, replan_offset
        self.reference = None if reference is None else np.ascontiguousarray(reference, float)
        self.path: np.ndarray | None = self.reference
        self.index = 0

    def _replan(self, car: np.ndarray) -> None:
        try:
            self.path = plan_path(self.scenario, tuple(car[:3]), tuple(self.goal), self.vehicle)
        except NoPathError:
            if self.path is None:  # nothing better: head straight for the goal
                self.path = np.linspace([car[0], car[1], car[2]], [*self.goal, car[2]], 40)
        self.index = 0

    def update(self, car: np.ndarray) -> int:
        """Follow the car (x, y, yaw, ...) to its nearest path point; returns that index."""
        if self.path is None:
            self._replan(car)
        idx, _, _ = path_target(self.path, car[0], car[1], self.index, 0.0)
        far = math.hypot(self.path[idx, 0] - car[0], self.path[idx, 1] - car[1]) > self.replan_offset
        if far and self.reference is None:
            self._replan(car)
            idx = 0
        self.index = idx
        return idx

    def remaining(self) -> np.ndarray:
        """(P', 2) the path from the car's nearest point on (a view)."""
        return self.path[self.index:, :2]
