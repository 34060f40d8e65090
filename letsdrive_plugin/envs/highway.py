"""highway-env's own observation types (Kinematics, OccupancyGrid, LidarObservation, ...) on our
crowd-driving envs, so agents written against highway-env's observations run here unchanged.

``{"type": "Highway", "observation": {"type": "Kinematics", "vehicles_count": 10}}`` builds
highway-env's class (the ``[highway]`` extra) over a :class:`HighwayView` of the current world:
a highway-env ``Road`` with one straight lane along the car's heading (a crowd has no lanes, so
"lane" coordinates are the car's own frame), our car as the observer ``Vehicle`` and every
pedestrian as a ``Vehicle`` of the pedestrian's size, heading and speed.  The view is rebuilt
at every observation; highway-env's classes are used as they are.
"""
from __future__ import annotations

import math

import numpy as np
from gymnasium import spaces

from .observation import ObservationType

LANE_HALF_LENGTH = 100.0  # m of the car-frame lane either side of the car


class HighwayView:
    """What highway-env's observation types read from an env: ``road``, ``vehicle``,
    ``np_random``, ``PERCEPTION_DISTANCE``, built from our env's world by :meth:`sync`."""

    PERCEPTION_DISTANCE = 40.0  # m, the size of our maps

    def __init__(self, env, lane_width: float = 4.0) -> None:
        self.env, self.lane_width = env, lane_width
        self.np_random = np.random.RandomState(0)
        self.road = self.vehicle = None

    def sync(self) -> None:
        from highway_env.road.lane import StraightLane
        from highway_env.road.road import Road, RoadNetwork
        from highway_env.vehicle.kinematics import Vehicle

        world = self.env.world
        veh, car = world.vehicle, world.car
        heading = np.array([math.cos(car.yaw), math.sin(car.yaw)])
        centre = np.array([car.x, car.y]) + 0.5 * (veh.front - veh.rear) * heading  # highway-env uses centres
        network = RoadNetwork()
        network.add_lane("behind", "ahead", StraightLane(centre - LANE_HALF_LENGTH * heading,
                                                         centre + LANE_HALF_LENGTH * heading, width=self.lane_width))
        road = Road(network, np_random=self.np_random)
        ego = Vehicle(road, centre, car.yaw, car.v)
        ego.LENGTH, ego.WIDTH = veh.length, 2 * veh.half_width
        walkers = []
        size = 2 * world.porca.radius
        for p, v in zip(world.crowd.pos, world.crowd.vel):
            if np.all(np.isfinite(p)):
                walker = Vehicle(road, p.copy(), math.atan2(v[1], v[0]), float(np.hypot(*v)))
                walker.LENGTH = walker.WIDTH = size
                walkers.append(walker)
        road.vehicles = [ego, *walkers]
        self.road, self.vehicle = road, ego


class HighwayObservation(ObservationType):
    """Option ``observation``: highway-env's own observation config, e.g. ``{"type":
    "OccupancyGrid", "grid_size": [[-20, 20], [-20, 20]], "grid_step": [1, 1]}``."""

    def __init__(self, env, observation: dict | None = None) -> None:
        super().__init__(env)
        try:
            from highway_env.envs.common.observation import observation_factory
        except ImportError:
            raise ValueError("the Highway observation needs highway-env: pip install 'letsdrive[highway]'") from None
        self.view = HighwayView(env)
        self.inner = observation_factory(self.view, dict(observation or {"type": "Kinematics"}))

    def space(self) -> spaces.Space:
        return self.inner.space()

    def observe(self) -> np.ndarray:
        self.view.sync()
        return self.inner.observe()
