"""The ego car: a kinematic bicycle about the rear axle, as in the authors' RSS code.

State (x, y, yaw, v): rear-axle position (m), heading (rad, counter-clockwise from +x, wrapped
to (-pi, pi]) and speed (m/s; negative only in reverse gear, which the planners' actions never
select: only a manoeuvre out of a dead end backs up).  Control (steer, accel): front-wheel angle
(rad) and longitudinal acceleration (m/s^2).  One step integrates the exact circular arc of
radius L / tan(steer) at the current speed, then updates the speed, so the same function
serves the simulator (0.1 s) and the planners (0.3 s).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit


@dataclass(frozen=True)
class VehicleParams:
    """Car geometry and limits; defaults are the RSS-era LeTS-Drive car (authors' code §2.3).

    wheelbase: m.  max_steer: rad (35 deg).  max_speed: m/s.  max_accel: m/s^2 (the size of
    Accelerate/Decelerate).  front, rear, half_width: collision footprint about the rear axle,
    m (3.6 ahead, 0.8 behind, +-0.95 sideways).
    """

    wheelbase: float = 2.68
    max_steer: float = math.radians(35.0)
    max_speed: float = 1.5
    max_accel: float = 1.5
    front: float = 3.6
    rear: float = 0.8
    half_width: float = 0.95

    def __post_init__(self):
        for name in ("wheelbase", "max_steer", "max_speed", "max_accel", "front", "half_width"):
            if not getattr(self, name) > 0:
                raise ValueError(f"VehicleParams.{name} must be positive, got {getattr(self, name)}")
        if self.max_steer >= math.pi / 2:
            raise ValueError("VehicleParams.max_steer must be below 90 degrees")

    @property
    def length(self) -> float:
        return self.front + self.rear

    def discs(self, n: int = 4, margin: float = 0.1) -> tuple[np.ndarray, np.ndarray]:
        """PORCA's picture of the car: ``n`` equal discs on the axis that cover the footprint.

        Returns offsets along the heading from the rear axle (m) and radii (m).  Each disc is
        the circumcircle of one n-th of the footprint plus ``margin``.  The authors' chain
        (radii 1.15-1.6 m from the rear axle forward) leaves the rear corners uncovered; with it
        about 95% of our collisions were pedestrians clipping those corners.
        """
        piece = self.length / n
        offsets = -self.rear + piece * (np.arange(n) + 0.5)
        radius = math.hypot(piece / 2, self.half_width) + margin
        return offsets, np.full(n, radius)


@njit(cache=True)
def wrap_angle(a: float) -> float:
    return math.atan2(math.sin(a), math.cos(a))


@njit(cache=True)
def bicycle_step(x, y, yaw, v, steer, accel, dt, wheelbase, max_steer, max_speed):
    """Advance the car by ``dt`` seconds; returns the new (x, y, yaw, v).

    The position moves along the arc at the *current* speed; then v <- clip(v + a dt, 0, v_max).
    """
    steer = min(max(steer, -max_steer), max_steer)
    d = v * dt
    if abs(steer) < 1e-9:
        x += d * math.cos(yaw)
        y += d * math.sin(yaw)
    else:
        radius = wheelbase / math.tan(steer)
        dyaw = d / radius
        x += radius * (math.sin(yaw + dyaw) - math.sin(yaw))
        y += radius * (math.cos(yaw) - math.cos(yaw + dyaw))
        yaw += dyaw
    v = min(max(v + accel * dt, 0.0), max_speed)
    return x, y, wrap_angle(yaw), v


SUBSTEPS = 3  # bicycle steps per planner decision: 0.1 s each at the 0.3 s decision step


@njit(cache=True)
def decision_step(x, y, yaw, v, steer, accel, dt, wheelbase, max_steer, max_speed):
    """The car through one planner decision of ``dt`` s, as the search's model moves it:
    :data:`SUBSTEPS` bicycle steps, so a 0.3 s turn follows the arc the simulator drives."""
    for _ in range(SUBSTEPS):
        x, y, yaw, v = bicycle_step(x, y, yaw, v, steer, accel, dt / SUBSTEPS, wheelbase, max_steer, max_speed)
    return x, y, yaw, v


@dataclass
class CarState:
    """Mutable ego state; see the module docstring for units."""

    x: float
    y: float
    yaw: float
    v: float = 0.0

    def step(self, steer: float, accel: float, dt: float, params: VehicleParams, gear: int = 1) -> None:
        """``dt`` s under (steer rad, accel m/s^2); in reverse (``gear`` -1) the speed stays in
        [-max_speed, 0], so a negative ``accel`` backs up faster and a positive one brakes."""
        if gear >= 0:
            self.x, self.y, self.yaw, self.v = bicycle_step(
                self.x, self.y, self.yaw, self.v, steer, accel, dt,
                params.wheelbase, params.max_steer, params.max_speed,
            )
            return
        # The arc runs backwards at the current (negative) speed; the speed update is reverse's own.
        self.x, self.y, self.yaw, _ = bicycle_step(self.x, self.y, self.yaw, self.v, steer, 0.0, dt,
                                                   params.wheelbase, params.max_steer, params.max_speed)
        self.v = min(max(self.v + accel * dt, -params.max_speed), 0.0)

    def as_array(self) -> np.ndarray:
        return np.array([self.x, self.y, self.yaw, self.v])
