"""The interface every planner implements: observe -> command, at its own decision rate."""
from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass

import numpy as np

from sumo_scenarios import Scenario

from ..physics.vehicle import VehicleParams


@dataclass(frozen=True)
class Command:
    """What the car executes until the next decision: front-wheel angle (rad), longitudinal
    acceleration (m/s^2, along the heading) and gear (1 forward, -1 reverse: the speed is then
    kept in [-max_speed, 0])."""

    steer: float
    accel: float
    gear: int = 1


@dataclass(frozen=True)
class Observation:
    """What a planner sees at a decision: time (s), the car (rear-axle x, y in m, yaw in rad,
    speed in m/s), pedestrian positions and velocities (N, 2) — but not their intentions —
    and the car's goal point (2,).  ``ped_ids`` (N,) name the pedestrians when the crowd
    changes between decisions (default: the same N in the same order).  ``others`` (M, 4):
    x, y, vx, vy of agents seen but not tracked (other vehicles' outline points, a red
    light's stop line), which the planners avoid like pedestrians who never yield."""

    time: float
    car: np.ndarray
    ped_pos: np.ndarray
    ped_vel: np.ndarray
    goal: np.ndarray
    ped_ids: np.ndarray | None = None
    others: np.ndarray | None = None

    def pedestrians(self) -> np.ndarray:
        """(N, 4) x, y, vx, vy of the pedestrians."""
        return np.hstack([self.ped_pos, self.ped_vel])

    def agents(self) -> np.ndarray:
        """(N + M, 4) x, y, vx, vy of the pedestrians, then of the agents seen but not tracked."""
        return self.pedestrians() if self.others is None else np.vstack([self.pedestrians(), self.others])


@dataclass(frozen=True)
class Task:
    """The static part of a drive, given to :meth:`Planner.reset`: the map, the car's
    parameters, its goal (2,) and that goal's roadmap node, and a seed for any randomness.
    ``path`` (P, 3): x, y, yaw of a reference path to follow (a SUMO route's lanes) instead of
    one the planner searches for itself.  ``goal_heading``: rad, the direction the car leaves
    its goal along (the goal arm's; :mod:`~letsdrive_plugin.driving.goal`), None for the
    intended path's final heading."""

    scenario: Scenario
    vehicle: VehicleParams
    goal: np.ndarray
    goal_node: int
    seed: int
    path: np.ndarray | None = None
    goal_heading: float | None = None


class Planner(ABC):
    """A driving policy.  ``decision_period`` (s) is how often :meth:`act` is called; the
    command holds in between."""

    name: str = "planner"
    decision_period: float = 0.1

    def reset(self, task: Task) -> None:
        self.task = task

    @abstractmethod
    def act(self, obs: Observation) -> Command:
        """The command for the next ``decision_period`` seconds."""

    def intended_path(self) -> np.ndarray | None:
        """The path (P, 2) m the planner means to drive from the last decision on, if it has
        one (the history images' path channel)."""
        return None

    def believed_intentions(self) -> tuple[np.ndarray, np.ndarray] | None:
        """Each observed pedestrian's most likely intention (goal index, or the stop index G)
        and its probability ((N,), (N,)), for planners that keep a belief (renders show it)."""
        return None

    def stats(self) -> dict:
        """Per-decision statistics of the last :meth:`act` (e.g. a search's tree size)."""
        return {}
