"""The POMDP's actions: decoupled {Maintain, Accelerate, Decelerate} with steering by pure
pursuit along the intended path, or joint: 15 steering angles (-35..35 deg, 5 deg steps) x
those three, numbered steering index x 3 + acceleration id."""
from __future__ import annotations

from numba import njit

from ..physics.pursuit import path_target, pursuit_steer
from ..physics.vehicle import VehicleParams
from .layout import CAR_PATH_INDEX, CAR_X, CAR_Y, CAR_YAW
from .params import K_AMAX, K_LOOK, K_MAX_STEER, K_WB

CUR, ACC, DEC = 0, 1, 2
N_STEER = 15
N_JOINT = 3 * N_STEER


def acceleration(acc_id: int, vehicle: VehicleParams) -> float:
    """m/s^2 of Maintain / Accelerate / Decelerate (0 / 1 / 2)."""
    return 0.0 if acc_id == CUR else (vehicle.max_accel if acc_id == ACC else -vehicle.max_accel)


def joint_command(action: int, vehicle: VehicleParams) -> tuple[float, float]:
    """(steer rad, accel m/s^2) of joint action ``action`` = steering index x 3 + acceleration
    id, steering indices 0 .. 14 spanning -35 .. 35 degrees."""
    steer = ((int(action) // 3) / (N_STEER // 2) - 1.0) * vehicle.max_steer
    return float(steer), acceleration(int(action) % 3, vehicle)


@njit(cache=True)
def path_steer(row, path, prm):
    """Pure pursuit along the intended path from the particle's car: (its new nearest path
    index, steering angle rad)."""
    idx, tx, ty = path_target(path, row[CAR_X], row[CAR_Y], int(row[CAR_PATH_INDEX]), prm[K_LOOK])
    return idx, pursuit_steer(row[CAR_X], row[CAR_Y], row[CAR_YAW], tx, ty, prm[K_WB], prm[K_MAX_STEER])


@njit(cache=True)
def decode(action, joint, row, path, prm):
    """Action ``action`` for the particle's car: (path index, steer rad, acceleration id, m/s^2)."""
    acc_id = action % 3 if joint else action
    if joint:
        steer = ((action // 3) / (N_STEER // 2) - 1.0) * prm[K_MAX_STEER]
        idx = int(row[CAR_PATH_INDEX])
    else:
        idx, steer = path_steer(row, path, prm)
    accel = 0.0 if acc_id == CUR else (prm[K_AMAX] if acc_id == ACC else -prm[K_AMAX])
    return idx, steer, acc_id, accel


@njit(cache=True)
def joint_action(steer, acc_id, prm):
    """The joint action nearest to steering ``steer`` rad with acceleration ``acc_id``."""
    sid = int(round((steer / prm[K_MAX_STEER] + 1.0) * (N_STEER // 2)))
    return min(max(sid, 0), N_STEER - 1) * 3 + acc_id
