"""The paper's reward (§IV-A), shared by the POMDP's transition and the gymnasium env."""
from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Rewards:
    """The paper's reward (§IV-A); ``path_weight`` (per m per step) is the joint planner's
    shaping toward the intended path.  ``accel`` is charged for Decelerate, and for Accelerate
    too when ``charge_accelerate`` (the paper's text).  The authors' code charges Decelerate
    only; charging both, accelerating now and accelerating a step later cost the same within
    a 9-step tree, and our expert stood still at the start of every drive."""

    crash: float = -1000.0
    crash_base: float = 0.5
    time: float = -0.1
    accel: float = -0.1
    charge_accelerate: bool = False
    path_weight: float = 0.1

    def of_step(self, accel: float, crash_speed: float | None = None) -> float:
        """The reward of one executed decision step (what the tree's model pays, without the
        joint planner's path shaping): time, the action charge for accel < 0 (and > 0 with
        ``charge_accelerate``), and the crash penalty after a collision at ``crash_speed`` m/s."""
        r = self.time + (self.accel if accel < 0 or (accel > 0 and self.charge_accelerate) else 0.0)
        if crash_speed is not None:
            r += self.crash * (crash_speed * crash_speed + self.crash_base)
        return r
