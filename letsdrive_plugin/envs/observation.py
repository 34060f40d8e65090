"""Observation types of the crowd-driving env, built by ``{"type": ...}`` configs
(:func:`observation_factory`), in the manner of highway-env's ``ObservationType``.

- ``HistoryImage``: the networks' input, (9, 32, 32) float32 in [0, 1] (:mod:`..features.raster`).
- ``Kinematics``: a (2 + N, F) float32 table: row 0 the car, row 1 its goal, then the N
  nearest pedestrians, with features from ``presence, x, y, vx, vy, cos_h, sin_h``.
- ``Highway``: any of highway-env's own observation types over a view of our world
  (:mod:`.highway`, the ``[highway]`` extra).

Why our own classes beside highway-env's: its observation module imports pandas and pygame, and
its classes read ``env.road`` / ``env.vehicle`` objects that a crowd without lanes does not have
(the ``Highway`` type builds them per observation, which costs what the table below says).
We keep its interface (``space()``, ``observe()``, constructed with the env and the config's
other keys), so code written against highway-env's observation types reads the same.
"""
from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from gymnasium import spaces

from ..features.raster import HistoryLayout, HistoryRaster
from .factory import build

if TYPE_CHECKING:
    from .crowd_env import CrowdDrivingEnv


class ObservationType:
    history_frames = 4  # decisions of history the env keeps for this observation

    def __init__(self, env: "CrowdDrivingEnv") -> None:
        self.env = env

    def space(self) -> spaces.Space:
        raise NotImplementedError

    def observe(self) -> np.ndarray:
        raise NotImplementedError


class HistoryImageObservation(ObservationType):
    """The paper's H and I: pedestrians + map, intended path, car footprint over ``frames``
    decisions.  Options: ``frames`` (4), ``size`` (32), ``levels`` (5)."""

    def __init__(self, env, frames: int = 4, size: int = 32, levels: int = 5) -> None:
        super().__init__(env)
        self.layout = HistoryLayout(frames=frames, size=size, levels=levels, frame_dt=1.0 / env.config["policy_frequency"])
        self.history_frames = frames
        self._rasters: dict[str, HistoryRaster] = {}

    def space(self) -> spaces.Space:
        n = self.layout.size
        return spaces.Box(0.0, 1.0, (self.layout.channels, n, n), np.float32)

    def observe(self) -> np.ndarray:
        env = self.env
        sc = env.world.scenario
        if sc.name not in self._rasters:
            self._rasters[sc.name] = HistoryRaster(sc, self.layout, env.world.vehicle)
        cars, peds = env.history.arrays()
        img = self._rasters[sc.name].image(cars, peds, env.intended.remaining())
        return np.clip(img, 0.0, 1.0)


class KinematicsObservation(ObservationType):
    """Options: ``pedestrians_count`` (20), ``features``, ``absolute`` (False: positions
    relative to the car), ``normalize`` (True: divide by ``scale``, m and m/s, then clip to
    [-1, 1]).  Absent pedestrians are rows of zeros."""

    FEATURES = ("presence", "x", "y", "vx", "vy", "cos_h", "sin_h")

    def __init__(self, env, pedestrians_count: int = 20, features: list[str] | None = None, absolute: bool = False,
                 normalize: bool = True, scale: tuple[float, float] = (40.0, 2.0)) -> None:
        super().__init__(env)
        self.features = list(features or self.FEATURES)
        unknown = set(self.features) - set(self.FEATURES)
        if unknown:
            raise ValueError(f"Kinematics features {sorted(unknown)} unknown; choose from {', '.join(self.FEATURES)}")
        self.count, self.absolute, self.normalize, self.scale = pedestrians_count, absolute, normalize, scale

    def space(self) -> spaces.Space:
        lo = -1.0 if self.normalize else -np.inf
        return spaces.Box(lo, -lo, (2 + self.count, len(self.features)), np.float32)

    def observe(self) -> np.ndarray:
        world = self.env.world
        car = world.car
        full = {k: np.zeros(2 + self.count) for k in self.FEATURES}
        origin = np.zeros(2) if self.absolute else np.array([car.x, car.y])
        pos, vel = world.crowd.pos, world.crowd.vel
        present = np.flatnonzero(np.all(np.isfinite(pos), axis=1))
        near = present[np.argsort(np.hypot(*(pos[present] - (car.x, car.y)).T))][: self.count]
        rows = np.arange(2, 2 + len(near))
        full["presence"][: 2 + len(near)] = 1.0
        full["x"][0], full["y"][0] = np.array([car.x, car.y]) - origin
        full["vx"][0], full["vy"][0] = car.v * np.cos(car.yaw), car.v * np.sin(car.yaw)
        full["cos_h"][0], full["sin_h"][0] = np.cos(car.yaw), np.sin(car.yaw)
        full["x"][1], full["y"][1] = world.goal - origin
        full["x"][rows], full["y"][rows] = (pos[near] - origin).T
        full["vx"][rows], full["vy"][rows] = vel[near].T
        if self.normalize:
            for k, s in (("x", self.scale[0]), ("y", self.scale[0]), ("vx", self.scale[1]), ("vy", self.scale[1])):
                full[k] = np.clip(full[k] / s, -1.0, 1.0)
        return np.stack([full[k] for k in self.features], 1).astype(np.float32)


OBSERVATIONS = {"HistoryImage": HistoryImageObservation, "Kinematics": KinematicsObservation}


def observation_factory(env, config: dict) -> ObservationType:
    if config.get("type") == "Highway":  # highway-env's own types (.highway), only when asked for
        from .highway import HighwayObservation

        return build({"Highway": HighwayObservation}, "observation", env, config)
    return build(OBSERVATIONS, "observation", env, config)
