"""Action types of the crowd-driving env, built by ``{"type": ...}`` configs
(:func:`action_factory`), in the manner of highway-env's ``ActionType``.

- ``JointDiscrete``: the paper's 45 joint actions, index = steering index x 3 + acceleration
  id (0 Maintain, 1 Accelerate, 2 Decelerate), steering -35 .. 35 degrees in 5 degree steps —
  the joint POMDP's own action numbering.
- ``Continuous``: [acceleration, steering] in [-1, 1]^2 (highway-env's order), scaled to the
  car's +-max_accel m/s^2 and +-max_steer rad.

Ours rather than highway-env's: its action types drive its own ``Vehicle`` classes; ours
return a :class:`Command` (steer, accel) for our bicycle model.
"""
from __future__ import annotations

import numpy as np
from gymnasium import spaces

from ..driving.actions import N_STEER, joint_command
from ..physics.vehicle import VehicleParams
from ..planners import Command
from .factory import build


class ActionType:
    def __init__(self, env) -> None:
        self.env = env

    def space(self) -> spaces.Space:
        raise NotImplementedError

    def command(self, action) -> Command:
        """The car's command (steer rad, accel m/s^2) for ``action``."""
        raise NotImplementedError


class JointDiscreteAction(ActionType):
    def space(self) -> spaces.Space:
        return spaces.Discrete(3 * N_STEER)

    def command(self, action) -> Command:
        return Command(*joint_command(int(action), self.env.vehicle))


class ContinuousAction(ActionType):
    def space(self) -> spaces.Space:
        return spaces.Box(-1.0, 1.0, (2,), np.float32)

    def command(self, action) -> Command:
        veh: VehicleParams = self.env.vehicle
        acc, steer = np.clip(np.asarray(action, np.float64), -1.0, 1.0)
        return Command(float(steer * veh.max_steer), float(acc * veh.max_accel))


ACTIONS = {"JointDiscrete": JointDiscreteAction, "Continuous": ContinuousAction}


def action_factory(env, config: dict) -> ActionType:
    return build(ACTIONS, "action", env, config)
