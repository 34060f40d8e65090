"""The crowd-driving POMDP's transition, compiled: one particle, one decision step.

The car moves by bicycle sub-steps (:func:`..physics.vehicle.decision_step`); pedestrians
move in the tree by the configured model:
``goal`` walks toward the sampled goal with Gaussian heading noise (attentive pedestrians
refuse to step into the car), ``porca`` runs PORCA conditioned on the sampled intentions
(attentive ones).  Distracted pedestrians ignore the car in both: they walk straight to their
goal.  Then the reward (:mod:`.rewards`, plus the joint planner's path shaping), the
collision and goal checks, and the observation: a hash of the state rounded to the
observation grid, so the tree branches on what was seen.  Every random draw is derived from
the particle's scenario number, so a scenario replays exactly.
"""
from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit

from sumo_scenarios.geometry import ClearanceGrid, Obstacles

from ..physics.collision import (
    MIN_COLLISION_SPEED,
    box_gap_sq,
    footprint_clearance,
    hits_building,
)
from ..physics.porca import (
    crowd_constraints,
    crowd_step,
    pedestrian_velocity,
    solve_buffers,
    vehicle_free_velocities,
    vehicle_in_reach,
)
from ..physics.pursuit import path_target
from ..physics.vehicle import decision_step
from .actions import ACC, DEC, decode
from .drive_distance import DriveDistance
from .goal import goal_reached
from .layout import (
    ATTENTIVE,
    CAR_COLS,
    CAR_PATH_INDEX,
    CAR_V,
    CAR_X,
    CAR_Y,
    CAR_YAW,
    EMPTY,
    PED_COLS,
    PED_INTENTION,
    PED_MODE,
    PED_SPEED,
    PED_X,
    PED_Y,
)
from .params import (
    K_ACC,
    K_ACC_UP,
    K_BODY_FRONT,
    K_BODY_HW,
    K_BODY_REAR,
    K_CRASH,
    K_CRASH_BASE,
    K_DT,
    K_FRONT,
    K_GOAL_TOL,
    K_HEAD,
    K_HW,
    K_MAX_STEER,
    K_NOISE,
    K_PATH,
    K_PED_CLOSING,
    K_PED_R,
    K_POS,
    K_REAR,
    K_TIME,
    K_VEL,
    K_VMAX,
    K_WALL_CREEP,
    K_WALL_FRONT,
    K_WB,
)


class Context(NamedTuple):
    """What a transition reads besides the particle and its scenario number.

    joint: 45 joint actions (else the decoupled 3).  porca: pedestrians by PORCA (else
    goal-directed).  n_peds: pedestrian slots.  stop_id: the stop intention's index.  path:
    (P, 3) intended path.  goal: (2,) the car's goal; goal_heading: rad, the direction it
    leaves the goal along (:mod:`.goal`).  ped_dirs: (n_peds, G, 2) unit walking
    directions of each slot toward each goal.  prm: the packed settings (:mod:`.params`).
    porca_cfg: ``PorcaParams.as_array()``.  disc_offsets / disc_radii: the car's PORCA discs.
    obstacles / grid: the map's buildings (:mod:`sumo_scenarios.geometry`).  field: the forward
    drive distance to the goal that values leaves (:mod:`.drive_distance`; empty: the path's).
    """

    joint: bool
    porca: bool
    n_peds: int
    stop_id: int
    path: np.ndarray
    goal: np.ndarray
    goal_heading: float
    ped_dirs: np.ndarray
    prm: np.ndarray
    porca_cfg: np.ndarray
    disc_offsets: np.ndarray
    disc_radii: np.ndarray
    obstacles: Obstacles
    grid: ClearanceGrid
    field: DriveDistance


@njit(cache=True, inline="always")
def _splitmix(state):
    state = (state + np.uint64(0x9E3779B97F4A7C15)) & np.uint64(0xFFFFFFFFFFFFFFFF)
    z = state
    z = ((z ^ (z >> np.uint64(30))) * np.uint64(0xBF58476D1CE4E5B9)) & np.uint64(0xFFFFFFFFFFFFFFFF)
    z = ((z ^ (z >> np.uint64(27))) * np.uint64(0x94D049BB133111EB)) & np.uint64(0xFFFFFFFFFFFFFFFF)
    return state, z ^ (z >> np.uint64(31))


@njit(cache=True)
def _uniforms(u, n):
    """``n`` uniforms derived deterministically from the scenario's number ``u``."""
    out = np.empty(n)
    state = np.uint64(int(u * 9007199254740992.0))
    for i in range(n):
        state, z = _splitmix(state)
        out[i] = (z >> np.uint64(11)) * (1.0 / 9007199254740992.0)
    return out


@njit(cache=True)
def observe(row, n_peds, prm):
    """The observation of a state: a hash of the car's position and speed and the
    pedestrians' positions, each rounded down to the observation grid."""
    h = np.uint64(1469598103934665603)
    prime = np.uint64(1099511628211)
    vals = np.empty(3 + 2 * n_peds)
    vals[0], vals[1] = row[CAR_X] / prm[K_POS], row[CAR_Y] / prm[K_POS]
    vals[2] = row[CAR_V] / prm[K_VEL]
    for j in range(n_peds):
        b = CAR_COLS + PED_COLS * j
        vals[3 + 2 * j], vals[4 + 2 * j] = row[b + PED_X] / prm[K_POS], row[b + PED_Y] / prm[K_POS]
    for v in vals:
        h = ((h ^ np.uint64(np.int64(math.floor(v)) & 0xFFFFFFFF)) * prime) & np.uint64(0xFFFFFFFFFFFFFFFF)
    return np.int64(h >> np.uint64(1))


@njit(cache=True)
def _crowd(row, ctx):
    """The particle's pedestrians as PORCA agents: positions, velocities and preferred
    velocities (m, 2) of its non-empty slots (walkers head for their intention at their speed,
    stoppers stand) and each agent's slot (m,)."""
    n_peds, stop_id, ped_dirs = ctx.n_peds, ctx.stop_id, ctx.ped_dirs
    pos = np.empty((n_peds, 2))
    vel = np.zeros((n_peds, 2))
    pref = np.zeros((n_peds, 2))
    m = 0
    slots = np.empty(n_peds, np.int64)
    for j in range(n_peds):
        b = CAR_COLS + PED_COLS * j
        it = int(row[b + PED_INTENTION])
        if it == EMPTY:
            continue
        pos[m, 0], pos[m, 1] = row[b + PED_X], row[b + PED_Y]
        if it != stop_id:
            speed = row[b + PED_SPEED]
            pref[m, 0], pref[m, 1] = speed * ped_dirs[j, it, 0], speed * ped_dirs[j, it, 1]
            vel[m, 0], vel[m, 1] = pref[m, 0], pref[m, 1]
        slots[m] = j
        m += 1
    return pos[:m].copy(), vel[:m].copy(), pref[:m].copy(), slots[:m].copy()


@njit(cache=True)
def _discs(row, ctx):
    """The particle's car as PORCA discs: positions and velocities (C, 2)."""
    c, s = math.cos(row[CAR_YAW]), math.sin(row[CAR_YAW])
    disc_off = ctx.disc_offsets
    dpos = np.empty((disc_off.shape[0], 2))
    dvel = np.empty((disc_off.shape[0], 2))
    for k in range(disc_off.shape[0]):
        dpos[k, 0], dpos[k, 1] = row[CAR_X] + disc_off[k] * c, row[CAR_Y] + disc_off[k] * s
        dvel[k, 0], dvel[k, 1] = row[CAR_V] * c, row[CAR_V] * s
    return dpos, dvel


@njit(cache=True)
def _place_attentive(row, slots, pos):
    """Write the PORCA positions of the attentive pedestrians; the distracted ones are moved
    by :func:`_walk`."""
    for q in range(slots.shape[0]):
        b = CAR_COLS + PED_COLS * slots[q]
        if int(row[b + PED_MODE]) == ATTENTIVE:
            row[b + PED_X], row[b + PED_Y] = pos[q, 0], pos[q, 1]


@njit(cache=True)
def _porca_pedestrians(row, ctx, dt):
    """Move the attentive pedestrians of ``row`` one PORCA step around the car (in place)."""
    pos, vel, pref, slots = _crowd(row, ctx)
    dpos, dvel = _discs(row, ctx)
    m = slots.shape[0]
    crowd_step(pos, vel, pref, np.ones(m), m, dpos, dvel, ctx.disc_radii, ctx.obstacles, ctx.porca_cfg, dt)
    _place_attentive(row, slots, pos)


@njit(cache=True)
def _move_car(row, action, noise, ctx):
    """The car's part of a step (in place): returns (path index, acceleration id)."""
    prm, path = ctx.prm, ctx.path
    idx, steer, acc_id, accel = decode(action, ctx.joint, row, path, prm)
    if noise[0] < prm[K_NOISE]:
        accel = 0.0
    dt = prm[K_DT]
    x, y, yaw, v = row[CAR_X], row[CAR_Y], row[CAR_YAW], row[CAR_V]
    x, y, yaw, v = decision_step(x, y, yaw, v, steer, accel, dt, prm[K_WB], prm[K_MAX_STEER], prm[K_VMAX])
    row[CAR_X], row[CAR_Y], row[CAR_YAW], row[CAR_V] = x, y, yaw, v
    idx, _, _ = path_target(path, x, y, idx, 0.0)
    row[CAR_PATH_INDEX] = idx
    return idx, acc_id


@njit(cache=True)
def _walk_targets(row, noise, ctx):
    """Where the pedestrians PORCA does not move would walk this step (n_peds, 2), and which
    of them walk (n_peds,): with goal-directed pedestrians in the tree all walkers, with PORCA
    the distracted ones; each toward its goal with heading noise.  Independent of the car."""
    prm, dt = ctx.prm, ctx.prm[K_DT]
    targets = np.empty((ctx.n_peds, 2))
    walking = np.zeros(ctx.n_peds, np.bool_)
    for j in range(ctx.n_peds):
        b = CAR_COLS + PED_COLS * j
        it = int(row[b + PED_INTENTION])
        if it == EMPTY or it == ctx.stop_id or (ctx.porca and int(row[b + PED_MODE]) == ATTENTIVE):
            continue
        # Heading noise: Box-Muller on two of the scenario's derived uniforms.
        z = math.sqrt(-2.0 * math.log(max(noise[2 + 2 * j], 1e-12))) * math.cos(2.0 * math.pi * noise[3 + 2 * j])
        a = math.atan2(ctx.ped_dirs[j, it, 1], ctx.ped_dirs[j, it, 0]) + z * prm[K_HEAD]
        speed = row[b + PED_SPEED]
        targets[j, 0] = row[b + PED_X] + speed * dt * math.cos(a)
        targets[j, 1] = row[b + PED_Y] + speed * dt * math.sin(a)
        walking[j] = True
    return targets, walking


@njit(cache=True)
def _walk(row, targets, walking, ctx):
    """Move the walkers of :func:`_walk_targets` (in place), an attentive one never into the
    car (plus half a metre)."""
    prm = ctx.prm
    x, y, yaw = row[CAR_X], row[CAR_Y], row[CAR_YAW]
    c, s = math.cos(yaw), math.sin(yaw)
    for j in range(ctx.n_peds):
        if not walking[j]:
            continue
        b = CAR_COLS + PED_COLS * j
        nx, ny = targets[j, 0], targets[j, 1]
        if int(row[b + PED_MODE]) == ATTENTIVE:
            dx, dy = nx - x, ny - y
            lon, lat = c * dx + s * dy, -s * dx + c * dy
            if -prm[K_REAR] - 0.5 < lon < prm[K_FRONT] + 0.5 and abs(lat) < prm[K_HW] + 0.5:
                continue
        row[b + PED_X], row[b + PED_Y] = nx, ny


@njit(cache=True)
def _building_gap(row, ctx):
    """Whether the car's box with the search's margins touches a building, and if so its own
    footprint's clearance (m; inf otherwise: not needed)."""
    prm, x, y, yaw = ctx.prm, row[CAR_X], row[CAR_Y], row[CAR_YAW]
    if not hits_building(x, y, yaw, prm[K_WALL_FRONT], prm[K_REAR], prm[K_HW], ctx.grid):
        return False, np.inf
    return True, footprint_clearance(x, y, yaw, prm[K_BODY_FRONT], prm[K_BODY_REAR], prm[K_BODY_HW], ctx.grid)


@njit(cache=True)
def _outcome(row, idx, acc_id, gap_before, car_before, ctx):
    """The step's (reward, observation, terminal) once everybody has moved.  The car hits a
    building when its box with the search's margins (ahead: ``wall_front``) touches one; a
    car whose box already did before the step (``gap_before``: :func:`_building_gap`) only
    when its own footprint touches it or moves closer to it, to within ``wall_creep``: it may
    drive out along or away from the wall, where otherwise every action, waiting included,
    would be a crash.
    A moving car hits a pedestrian whose disc touches the box; with ``ped_margin="closing"``
    only if the car's own move (from ``car_before``, its (x, y, yaw) before the step) brought
    the box nearer to her or her disc touches the car's footprint.  A
    rear axle beyond the map square is a crash too (the simulator ends the drive there,
    "left_map").  The goal region is :func:`.goal.goal_reached`'s."""
    prm, n_peds, path, goal = ctx.prm, ctx.n_peds, ctx.path, ctx.goal
    x, y, yaw, v = row[CAR_X], row[CAR_Y], row[CAR_YAW], row[CAR_V]
    c, s = math.cos(yaw), math.sin(yaw)
    reward = prm[K_TIME] + (prm[K_ACC] if acc_id == DEC or (acc_id == ACC and prm[K_ACC_UP] > 0) else 0.0)
    if ctx.joint:
        d_path = math.hypot(path[idx, 0] - x, path[idx, 1] - y)
        reward -= prm[K_PATH] * d_path
    was_near, clear_before = gap_before
    at_goal = goal_reached(x, y, goal[0], goal[1], ctx.goal_heading, prm[K_GOAL_TOL])
    if not at_goal and (abs(x) > ctx.grid.half or abs(y) > ctx.grid.half):
        crash = True  # off the map: the drive fails there, as in the authors' TRO model
    elif was_near:
        clear = footprint_clearance(x, y, yaw, prm[K_BODY_FRONT], prm[K_BODY_REAR], prm[K_BODY_HW], ctx.grid)
        crash = v > MIN_COLLISION_SPEED and (clear <= 0.0 or (clear < clear_before and clear < prm[K_WALL_CREEP]))
    else:
        crash = hits_building(x, y, yaw, prm[K_WALL_FRONT], prm[K_REAR], prm[K_HW], ctx.grid)
    if not crash and v > MIN_COLLISION_SPEED:
        r2, closing = prm[K_PED_R] * prm[K_PED_R], prm[K_PED_CLOSING] > 0.0
        c0, s0 = (math.cos(car_before[2]), math.sin(car_before[2])) if closing else (1.0, 0.0)
        for j in range(n_peds):
            b = CAR_COLS + PED_COLS * j
            if int(row[b + PED_INTENTION]) == EMPTY:
                continue
            px, py = row[b + PED_X], row[b + PED_Y]
            gap = box_gap_sq(px, py, x, y, c, s, prm[K_FRONT], prm[K_REAR], prm[K_HW])
            if gap >= r2:
                continue
            if (not closing
                    or gap < box_gap_sq(px, py, car_before[0], car_before[1], c0, s0, prm[K_FRONT], prm[K_REAR],
                                         prm[K_HW]) - 1e-9
                    or box_gap_sq(px, py, x, y, c, s, prm[K_BODY_FRONT], prm[K_BODY_REAR], prm[K_BODY_HW]) < r2):
                crash = True
                break
    if crash:
        return reward + prm[K_CRASH] * (v * v + prm[K_CRASH_BASE]), observe(row, n_peds, prm), True
    if at_goal:
        return reward, observe(row, n_peds, prm), True
    return reward, observe(row, n_peds, prm), False


@njit(cache=True)
def advance(row, action, u, ctx):
    """Step one particle ``row`` in place by one decision; returns (reward, observation, terminal)."""
    noise = _uniforms(u, 2 + 2 * ctx.n_peds)
    targets, walking = _walk_targets(row, noise, ctx)
    gap_before = _building_gap(row, ctx)
    car_before = (row[CAR_X], row[CAR_Y], row[CAR_YAW])
    idx, acc_id = _move_car(row, action, noise, ctx)
    if ctx.porca:  # attentive pedestrians by PORCA; the distracted ones walk on below
        _porca_pedestrians(row, ctx, ctx.prm[K_DT])
    _walk(row, targets, walking, ctx)
    return _outcome(row, idx, acc_id, gap_before, car_before, ctx)


@njit(cache=True)
def step_all(states, action, randoms, ctx):
    """All particles (K, D) under ``action``: (next states, rewards, observations, terminals)."""
    k = states.shape[0]
    nxt = states.copy()
    rewards = np.empty(k)
    obs = np.empty(k, np.int64)
    term = np.empty(k, np.bool_)
    for i in range(k):
        rewards[i], obs[i], term[i] = advance(nxt[i], action, randoms[i], ctx)
    return nxt, rewards, obs, term


@njit(cache=True)
def step_every_action(states, randoms, n_actions, ctx):
    """All particles (K, D) under every action, as one expansion needs them: next states
    (A, K, D), rewards, observations, terminals (A, K) — the same numbers as :func:`step_all`
    per action.  The PORCA step shares what does not depend on the car: each scenario's
    pedestrians get their neighbours, obstacle and pedestrian lines and car-free velocities
    once, and only those within reach of the car's discs after an action are solved again for
    it, against those constraints plus the car's."""
    k, width = states.shape
    nxt = np.empty((n_actions, k, width))
    rewards = np.empty((n_actions, k))
    obs = np.empty((n_actions, k), np.int64)
    term = np.empty((n_actions, k), np.bool_)
    dt, cfg = ctx.prm[K_DT], ctx.porca_cfg
    for i in range(k):
        noise = _uniforms(randoms[i], 2 + 2 * ctx.n_peds)
        targets, walking = _walk_targets(states[i], noise, ctx)
        gap_before = _building_gap(states[i], ctx)
        car_before = (states[i, CAR_X], states[i, CAR_Y], states[i, CAR_YAW])
        pos, vel, pref, slots = _crowd(states[i], ctx)
        m = slots.shape[0]
        if ctx.porca:
            cc = crowd_constraints(pos, vel, m, ctx.obstacles, cfg, dt)
            buf = solve_buffers(ctx.obstacles.point.shape[0], cfg, ctx.disc_radii.shape[0])
            free = vehicle_free_velocities(cc, pos, vel, pref, m, cfg, dt, buf)
        moved = np.empty_like(pos)
        for a in range(n_actions):
            row = nxt[a, i]
            row[:] = states[i]
            idx, acc_id = _move_car(row, a, noise, ctx)
            if ctx.porca:
                dpos, dvel = _discs(row, ctx)
                for q in range(m):
                    if vehicle_in_reach(pos[q, 0], pos[q, 1], cc.range_sq[q], dpos, ctx.disc_radii, cfg):
                        vx, vy = pedestrian_velocity(q, cc, pos, vel, pref, m, dpos, dvel, ctx.disc_radii, cfg, dt,
                                                     buf)
                    else:
                        vx, vy = free[q, 0], free[q, 1]
                    moved[q, 0], moved[q, 1] = pos[q, 0] + vx * dt, pos[q, 1] + vy * dt
                _place_attentive(row, slots, moved)
            _walk(row, targets, walking, ctx)
            rewards[a, i], obs[a, i], term[a, i] = _outcome(row, idx, acc_id, gap_before, car_before, ctx)
    return nxt, rewards, obs, term
