"""The crowd-driving model's settings and their packed form for the compiled code.

The compiled transition, bounds and default policy read one float array ``prm``; its slots
are named once in :data:`SLOTS`, each ``K_*`` index is looked up by its name, and
:func:`pack` fills the array by name, so the index of a setting cannot drift from its value.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..physics.vehicle import VehicleParams
from .rewards import Rewards

MOTION_MODELS = ("goal", "porca")
UPPER_BOUNDS = ("goal", "zero")
LEAF_DISTANCES = ("path", "drive")
PED_MARGINS = ("always", "closing")


@dataclass(frozen=True)
class ModelParams:
    """dt: decision step (s).  n_peds: pedestrians in the state.  speed_noise: chance that an
    acceleration is not applied (authors 0.05).  heading_noise: rad, in-tree walking noise.
    lookahead: m, pure pursuit along the path.  goal_tolerance: m.  pos_res / vel_res:
    observation grid.  front / rear / half_width: the search's collision box about the rear
    axle: the car's 3.6 / 0.8 / 0.95 m plus margins of 0.4 m ahead and 0.1 m elsewhere (the
    authors' RSS margin; with 0.25 m at the sides, pedestrians walking beside the car booked
    crashes the real footprint does not have, and the expert stood still among them: 100 paired
    training drives took 8.8 +- 1.6 s longer at equal safety, ``results/README.md``).  A car
    already within the margins of a building only crashes into it by moving closer or touching
    it (:func:`.transition._outcome`): otherwise a joint planner that had steered within 0.1 m of
    a wall found every action a crash and stood there until the timeout.  wall_front: the
    box's front against buildings (m from the rear axle; its back and sides are the box's).
    Buildings do not step into the car's way as pedestrians may, so their margin ahead need
    not be the pedestrians' 0.4 m: with it, a car whose bumper came within 0.4 m of the wall
    where its goal arm bends found every forward move a crash (each brings the bumper closer)
    and stood 3 m from its goal.  wall_creep: a car inside the margin ahead that moves closer to
    the building crashes only once its own footprint comes nearer than this (m); inf (default):
    any move closer is a crash, and a car that stopped with its bumper inside the margin where
    the way on first closes on the wall (a corner it must turn past) has no move left.
    in_front_deg / stop_dist / slow_dist: the smart rollout
    policy; it brakes when the gap ahead of the bumper is below the braking distance plus
    ``stop_dist`` and holds 0.5-1.0 m/s within ``slow_dist`` more (the authors' fixed 3.5 / 5 m
    froze the car in our crowds).  motion_model: "porca" (default: on 4 drives 4 successes against 2 for "goal",
    whose pedestrians never yield to the car) or "goal".  upper_bound: "goal" (the time penalty
    of the straight-line distance to the goal region at full speed) or "zero" (the largest
    reward, the authors' RSS code's trivial bound, which never meets a learned value).
    leaf_distance: the progress left at a leaf, "path" (the intended path from the car's
    nearest point on it) or "drive" (that, or the shortest forward drive around the buildings
    where longer: :mod:`.drive_distance`).  ped_margin: when a pedestrian within the box's
    margins is a crash, "always" (the car moving) or "closing" (only where the car's own move
    brought the box nearer to her, or her disc touches the car's footprint: walkers pressing
    against the side of a standing car, whose way the car blocks, otherwise make every move a
    crash and the car waits for them while they wait for it)."""

    dt: float = 0.3
    n_peds: int = 20
    speed_noise: float = 0.05
    heading_noise: float = math.radians(18.0)
    lookahead: float = 3.0
    goal_tolerance: float = 2.0
    pos_res: float = 0.4
    vel_res: float = 0.3
    front: float = 4.0
    rear: float = 0.9
    half_width: float = 1.05
    wall_front: float = 4.0
    wall_creep: float = math.inf
    in_front_deg: float = 70.0
    stop_dist: float = 0.5
    slow_dist: float = 2.0
    motion_model: str = "porca"
    upper_bound: str = "goal"
    leaf_distance: str = "path"
    ped_margin: str = "always"

    def __post_init__(self):
        if self.motion_model not in MOTION_MODELS:
            raise ValueError(f"motion_model must be one of {MOTION_MODELS}, got {self.motion_model!r}")
        if self.upper_bound not in UPPER_BOUNDS:
            raise ValueError(f"upper_bound must be one of {UPPER_BOUNDS}, got {self.upper_bound!r}")
        if self.leaf_distance not in LEAF_DISTANCES:
            raise ValueError(f"leaf_distance must be one of {LEAF_DISTANCES}, got {self.leaf_distance!r}")
        if self.ped_margin not in PED_MARGINS:
            raise ValueError(f"ped_margin must be one of {PED_MARGINS}, got {self.ped_margin!r}")
        if not (self.dt > 0 and self.n_peds >= 1 and 0 <= self.speed_noise <= 1):
            raise ValueError("ModelParams: dt > 0, n_peds >= 1, speed_noise in [0, 1]")
        check_distance("wall_front", self.wall_front, positive=True)
        check_distance("wall_creep", self.wall_creep)


def check_distance(name: str, value, positive: bool = False, unit: str = "m") -> None:
    """Raise a ValueError unless ``value`` is a number of metres (or of the ``unit`` given:
    "m/s", "deg") >= 0 (> 0 with ``positive``)."""
    bad = (isinstance(value, bool) or not isinstance(value, (int, float)) or value != value or value < 0
           or (positive and value == 0))
    if bad:
        kind = {"m": "distance", "m/s": "speed", "deg": "angle"}[unit]
        article = "an" if kind[0] in "aeiou" else "a"
        raise ValueError(f"{name} must be {article} {kind} {'>' if positive else '>='} 0 {unit}, got {value!r}")


SLOTS = ("dt", "speed_noise", "heading_noise", "lookahead", "goal_tolerance", "pos_res", "vel_res", "front", "rear",
         "half_width", "in_front", "stop_dist", "slow_dist", "crash", "crash_base", "time", "accel", "path_weight",
         "wheelbase", "max_steer", "max_speed", "max_accel", "ped_radius", "gamma", "charge_accelerate",
         "body_front", "body_rear", "body_half_width", "wall_front", "wall_creep", "ped_margin_closing")

K_DT = SLOTS.index("dt")
K_NOISE = SLOTS.index("speed_noise")
K_HEAD = SLOTS.index("heading_noise")
K_LOOK = SLOTS.index("lookahead")
K_GOAL_TOL = SLOTS.index("goal_tolerance")
K_POS = SLOTS.index("pos_res")
K_VEL = SLOTS.index("vel_res")
K_FRONT = SLOTS.index("front")
K_REAR = SLOTS.index("rear")
K_HW = SLOTS.index("half_width")
K_INFRONT = SLOTS.index("in_front")  # rad
K_STOP = SLOTS.index("stop_dist")
K_SLOW = SLOTS.index("slow_dist")
K_CRASH = SLOTS.index("crash")
K_CRASH_BASE = SLOTS.index("crash_base")
K_TIME = SLOTS.index("time")
K_ACC = SLOTS.index("accel")
K_PATH = SLOTS.index("path_weight")
K_WB = SLOTS.index("wheelbase")
K_MAX_STEER = SLOTS.index("max_steer")
K_VMAX = SLOTS.index("max_speed")
K_AMAX = SLOTS.index("max_accel")
K_PED_R = SLOTS.index("ped_radius")
K_GAMMA = SLOTS.index("gamma")
K_ACC_UP = SLOTS.index("charge_accelerate")  # 1.0 charges Accelerate too
K_BODY_FRONT, K_BODY_REAR, K_BODY_HW = (SLOTS.index(n) for n in ("body_front", "body_rear", "body_half_width"))
K_WALL_FRONT = SLOTS.index("wall_front")
K_WALL_CREEP = SLOTS.index("wall_creep")
K_PED_CLOSING = SLOTS.index("ped_margin_closing")  # 1.0: ped_margin="closing"


def pack(params: ModelParams, rewards: Rewards, vehicle: VehicleParams, ped_radius: float, gamma: float) -> np.ndarray:
    """The settings as the float array ``prm`` the compiled code indexes by ``K_*``."""
    p = params
    values = {
        "dt": p.dt, "speed_noise": p.speed_noise, "heading_noise": p.heading_noise, "lookahead": p.lookahead,
        "goal_tolerance": p.goal_tolerance, "pos_res": p.pos_res, "vel_res": p.vel_res, "front": p.front,
        "rear": p.rear, "half_width": p.half_width, "in_front": math.radians(p.in_front_deg),
        "stop_dist": p.stop_dist, "slow_dist": p.slow_dist, "crash": rewards.crash, "crash_base": rewards.crash_base,
        "time": rewards.time, "accel": rewards.accel, "path_weight": rewards.path_weight,
        "wheelbase": vehicle.wheelbase, "max_steer": vehicle.max_steer, "max_speed": vehicle.max_speed,
        "max_accel": vehicle.max_accel, "ped_radius": ped_radius, "gamma": gamma,
        "charge_accelerate": float(rewards.charge_accelerate),
        "body_front": vehicle.front, "body_rear": vehicle.rear, "body_half_width": vehicle.half_width,
        "wall_front": p.wall_front, "wall_creep": p.wall_creep, "ped_margin_closing": float(p.ped_margin == "closing"),
    }
    if set(values) != set(SLOTS):
        raise AssertionError(f"pack() and SLOTS disagree: {sorted(set(values) ^ set(SLOTS))}")
    return np.array([values[name] for name in SLOTS], np.float64)
