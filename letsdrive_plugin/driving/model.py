"""The crowd-driving POMDP of the paper's §IV-A behind the solver's :class:`POMDP` interface.

State of one particle, a row of D = 5 + 5 N floats:
    car: x, y, yaw (rear axle, rad), v (m/s), path index (nearest point of the intended path);
    pedestrian j (N = 20 nearest): x, y, walking speed, intention (goal index, G = stop,
    -1 = empty slot), mode (0 attentive, 1 distracted).
Actions: decoupled (the expert): {Maintain, Accelerate, Decelerate}, steering by pure pursuit
along the intended path; joint: 15 steering angles (-35..35 deg, 5 deg steps) x those three.
One step is 0.3 s (three 0.1 s bicycle sub-steps, as the simulator).  Pedestrians move in the
tree by a configurable model: ``goal`` walks toward the sampled goal with Gaussian heading
noise (attentive pedestrians refuse to step into the car), ``porca`` runs PORCA conditioned on
the sampled intentions (attentive ones).  Rewards (paper §IV-A, constants in :class:`Rewards`): collision
crash x (v^2 + base), terminal; -0.1 per step; -0.1 for Accelerate or Decelerate; goal 0,
terminal; the joint planner also pays ``path_weight`` per metre off the intended path.
Distracted pedestrians ignore the car in both models: they walk straight to their goal.
Observations hash the state rounded to 0.4 m and 0.3 m/s, so the tree branches on what was seen.

The discount is 1 by default, as in the authors' RSS code: with -0.1 per step and a 9-step
tree, gamma = 0.95 leaves almost no difference between driving on and waiting (a step of
progress is worth 0.005, an Accelerate costs 0.1), and the car stalls.  Leaves are valued
with the time penalty of the remaining path at full speed (:func:`cost_to_go`).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from sumo_scenarios import Scenario
from sumo_scenarios.scenario import RASTER_RES

from ..despot.model import POMDP
from ..physics.collision import hits_building
from ..physics.orca import polygon_obstacles
from ..physics.porca import PorcaParams, crowd_step
from ..physics.pursuit import path_target, pursuit_steer
from ..physics.vehicle import VehicleParams, bicycle_step

CUR, ACC, DEC = 0, 1, 2
N_STEER = 15
CAR_COLS, PED_COLS = 5, 5
MOTION_MODELS = ("goal", "porca")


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


@dataclass(frozen=True)
class ModelParams:
    """dt: decision step (s).  n_peds: pedestrians in the state.  speed_noise: chance that an
    acceleration is not applied (authors 0.05).  heading_noise: rad, in-tree walking noise.
    lookahead: m, pure pursuit along the path.  goal_tolerance: m.  pos_res / vel_res:
    observation grid.  front / rear / half_width: the search's collision box about the rear
    axle: the car's 3.6 / 0.8 / 0.95 m plus margins of 0.4 m ahead and 0.1-0.25 m elsewhere (the
    authors' RSS search used 0.1 m).  in_front_deg / stop_dist / slow_dist: the smart rollout
    policy; it brakes when the gap ahead of the bumper is below the braking distance plus
    ``stop_dist`` and holds 0.5-1.0 m/s within ``slow_dist`` more (the authors' fixed 3.5 / 5 m
    froze the car in our crowds).  motion_model: "porca" (default: on 4 drives 4 successes against 2 for "goal",
    whose pedestrians never yield to the car) or "goal"."""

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
    half_width: float = 1.2
    in_front_deg: float = 70.0
    stop_dist: float = 0.5
    slow_dist: float = 2.0
    motion_model: str = "porca"

    def __post_init__(self):
        if self.motion_model not in MOTION_MODELS:
            raise ValueError(f"motion_model must be one of {MOTION_MODELS}, got {self.motion_model!r}")
        if not (self.dt > 0 and self.n_peds >= 1 and 0 <= self.speed_noise <= 1):
            raise ValueError("ModelParams: dt > 0, n_peds >= 1, speed_noise in [0, 1]")


def state_history(rows: np.ndarray, n_peds: int) -> tuple[np.ndarray, np.ndarray]:
    """A particle's history for the history images (:mod:`.raster`): ``rows`` (T, D) its states
    at a tree node and the node's ancestors, newest first; returns (T, 3) car poses and
    (T, n_peds, 2) pedestrian positions, empty slots as inf (absent)."""
    rows = np.asarray(rows, float)
    peds = rows[:, CAR_COLS:CAR_COLS + PED_COLS * n_peds].reshape(len(rows), n_peds, PED_COLS)
    pos = peds[..., :2].copy()
    pos[peds[..., 3] < 0] = np.inf
    return rows[:, :3].copy(), pos


def acceleration(acc_id: int, vehicle: VehicleParams) -> float:
    """m/s^2 of Maintain / Accelerate / Decelerate (0 / 1 / 2)."""
    return 0.0 if acc_id == CUR else (vehicle.max_accel if acc_id == ACC else -vehicle.max_accel)


def joint_command(action: int, vehicle: VehicleParams) -> tuple[float, float]:
    """(steer rad, accel m/s^2) of joint action ``action`` = steering index x 3 + acceleration
    id, steering indices 0 .. 14 spanning -35 .. 35 degrees."""
    steer = ((int(action) // 3) / (N_STEER // 2) - 1.0) * vehicle.max_steer
    return float(steer), acceleration(int(action) % 3, vehicle)


# Indices of the packed float parameters handed to the compiled code.
(K_DT, K_NOISE, K_HEAD, K_LOOK, K_GOAL_TOL, K_POS, K_VEL, K_FRONT, K_REAR, K_HW, K_INFRONT, K_STOP,
 K_SLOW, K_CRASH, K_CRASH_BASE, K_TIME, K_ACC, K_PATH, K_WB, K_MAX_STEER, K_VMAX, K_AMAX, K_PED_R,
 K_GAMMA, K_ACC_UP) = range(25)


def pack(params: ModelParams, rewards: Rewards, vehicle: VehicleParams, ped_radius: float, gamma: float) -> np.ndarray:
    p = params
    return np.array([p.dt, p.speed_noise, p.heading_noise, p.lookahead, p.goal_tolerance, p.pos_res, p.vel_res,
                     p.front, p.rear, p.half_width, math.radians(p.in_front_deg), p.stop_dist, p.slow_dist,
                     rewards.crash, rewards.crash_base, rewards.time, rewards.accel, rewards.path_weight,
                     vehicle.wheelbase, vehicle.max_steer, vehicle.max_speed, vehicle.max_accel, ped_radius, gamma,
                     float(rewards.charge_accelerate)])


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
def _nearest_in_front(row, n_peds, prm):
    """Distance (m) from the car's front bumper to the nearest pedestrian ahead within
    ``in_front_deg`` of the heading, and that pedestrian's speed (inf, 0 if none)."""
    x, y, yaw = row[0], row[1], row[2]
    c, s = math.cos(yaw), math.sin(yaw)
    fx, fy = x + prm[K_FRONT] * c, y + prm[K_FRONT] * s
    best, speed = np.inf, 0.0
    for j in range(n_peds):
        b = CAR_COLS + PED_COLS * j
        if row[b + 3] < 0:
            continue
        dx, dy = row[b] - x, row[b + 1] - y
        d = math.hypot(dx, dy)
        if d < 1e-9 or (c * dx + s * dy) / d < math.cos(prm[K_INFRONT]):
            continue
        g = math.hypot(row[b] - fx, row[b + 1] - fy)
        if g < best:
            best, speed = g, row[b + 2]
    return best, speed


@njit(cache=True)
def _steps_penalty(n, reward, gamma):
    """Value of ``n`` steps of ``reward``, discounted."""
    if gamma >= 1.0:
        return n * reward
    return reward * (1.0 - gamma ** n) / (1.0 - gamma)


@njit(cache=True)
def cost_to_go(row, path, prm):
    """Time penalty of driving the rest of the intended path at full speed (<= 0)."""
    n = path.shape[0]
    idx = int(row[4])
    if n < 2:
        return 0.0
    spacing = math.hypot(path[1, 0] - path[0, 0], path[1, 1] - path[0, 1])
    remaining = max((n - 1 - idx) * spacing - prm[K_GOAL_TOL], 0.0)
    return _steps_penalty(math.ceil(remaining / (prm[K_VMAX] * prm[K_DT])), prm[K_TIME], prm[K_GAMMA])


@njit(cache=True)
def braking_bound(row, n_peds, path, prm):
    """Analytic lower value of one particle (after the authors' TRO bound): brake at full
    deceleration; if the nearest pedestrian ahead, walking head-on, is reached before the car
    stops, crash there; otherwise stop, then drive the rest of the path (:func:`cost_to_go`)."""
    gamma, dt = prm[K_GAMMA], prm[K_DT]
    v = row[3]
    d, vp = _nearest_in_front(row, n_peds, prm)
    stop_steps = int(math.ceil(v / (prm[K_AMAX] * dt) - 1e-9))
    closing = v + vp
    hit = int(math.ceil(d / (closing * dt))) if closing > 1e-6 and np.isfinite(d) else 1 << 30
    if hit <= stop_steps:
        v_hit = max(v - prm[K_AMAX] * dt * hit, 0.0)
        return (_steps_penalty(hit, prm[K_TIME] + prm[K_ACC], gamma)
                + gamma ** hit * prm[K_CRASH] * (v_hit * v_hit + prm[K_CRASH_BASE]))
    restart = 2  # one step to stand, one to accelerate again
    return (_steps_penalty(stop_steps, prm[K_TIME] + prm[K_ACC], gamma)
            + gamma ** stop_steps * (_steps_penalty(restart, prm[K_TIME] + prm[K_ACC], gamma)
                                     + gamma ** restart * cost_to_go(row, path, prm)))


@njit(cache=True)
def _pursuit(row, path, prm):
    idx, tx, ty = path_target(path, row[0], row[1], int(row[4]), prm[K_LOOK])
    return idx, pursuit_steer(row[0], row[1], row[2], tx, ty, prm[K_WB], prm[K_MAX_STEER])


@njit(cache=True)
def smart_action(row, n_peds, joint, path, prm):
    """The smart default policy (after the authors' §2.8): steer along the path; decelerate
    when a pedestrian ahead is closer than the braking distance plus ``stop_dist`` (hold if
    stopped), keep 0.5-1.0 m/s within ``slow_dist`` more, else accelerate."""
    d, _ = _nearest_in_front(row, n_peds, prm)
    v = row[3]
    d -= v * v / (2.0 * prm[K_AMAX])  # what is left once braked to a stop
    if d < prm[K_STOP]:
        acc = DEC if v > 1e-3 else CUR
    elif d < prm[K_SLOW]:
        acc = ACC if v < 0.5 else (DEC if v > 1.0 else CUR)
    else:
        acc = ACC if v < prm[K_VMAX] - 1e-9 else CUR
    if not joint:
        return acc
    _, steer = _pursuit(row, path, prm)
    sid = int(round((steer / prm[K_MAX_STEER] + 1.0) * (N_STEER // 2)))
    return min(max(sid, 0), N_STEER - 1) * 3 + acc


@njit(cache=True)
def _hash(row, n_peds, prm):
    h = np.uint64(1469598103934665603)
    prime = np.uint64(1099511628211)
    vals = np.empty(3 + 2 * n_peds)
    vals[0], vals[1] = row[0] / prm[K_POS], row[1] / prm[K_POS]
    vals[2] = row[3] / prm[K_VEL]
    for j in range(n_peds):
        b = CAR_COLS + PED_COLS * j
        vals[3 + 2 * j], vals[4 + 2 * j] = row[b] / prm[K_POS], row[b + 1] / prm[K_POS]
    for v in vals:
        h = ((h ^ np.uint64(np.int64(math.floor(v)) & 0xFFFFFFFF)) * prime) & np.uint64(0xFFFFFFFFFFFFFFFF)
    return np.int64(h >> np.uint64(1))


@njit(cache=True)
def advance(row, action, u, joint, path, goal, ped_dirs, n_peds, stop_id, prm, porca_model, porca_cfg,
            ob_pt, ob_next, ob_prev, ob_dir, ob_convex, disc_off, disc_r, clearance, half, res):
    """Step one particle ``row`` in place by one decision; returns (reward, observation, terminal)."""
    noise = _uniforms(u, 2 + 2 * n_peds)
    dt = prm[K_DT]
    acc_id = action % 3 if joint else action
    if joint:
        steer = ((action // 3) / (N_STEER // 2) - 1.0) * prm[K_MAX_STEER]
        idx = int(row[4])
    else:
        idx, steer = _pursuit(row, path, prm)
    accel = 0.0 if acc_id == CUR else (prm[K_AMAX] if acc_id == ACC else -prm[K_AMAX])
    if noise[0] < prm[K_NOISE]:
        accel = 0.0
    x, y, yaw, v = row[0], row[1], row[2], row[3]
    for _ in range(3):
        x, y, yaw, v = bicycle_step(x, y, yaw, v, steer, accel, dt / 3.0, prm[K_WB], prm[K_MAX_STEER], prm[K_VMAX])
    row[0], row[1], row[2], row[3] = x, y, yaw, v
    idx, _, _ = path_target(path, x, y, idx, 0.0)
    row[4] = idx
    c, s = math.cos(yaw), math.sin(yaw)
    if porca_model:  # attentive pedestrians by PORCA; the distracted ones walk on below
        _porca_pedestrians(row, n_peds, stop_id, ped_dirs, porca_cfg, ob_pt, ob_next, ob_prev, ob_dir, ob_convex,
                           disc_off, disc_r, dt)
    for j in range(n_peds):
        b = CAR_COLS + PED_COLS * j
        it = int(row[b + 3])
        if it < 0 or it == stop_id or (porca_model and row[b + 4] < 0.5):
            continue
        # Heading noise: Box-Muller on two of the scenario's derived uniforms.
        z = math.sqrt(-2.0 * math.log(max(noise[2 + 2 * j], 1e-12))) * math.cos(2.0 * math.pi * noise[3 + 2 * j])
        a = math.atan2(ped_dirs[j, it, 1], ped_dirs[j, it, 0]) + z * prm[K_HEAD]
        nx, ny = row[b] + row[b + 2] * dt * math.cos(a), row[b + 1] + row[b + 2] * dt * math.sin(a)
        if row[b + 4] < 0.5:  # attentive: never step into the car (plus half a metre)
            dx, dy = nx - x, ny - y
            lon, lat = c * dx + s * dy, -s * dx + c * dy
            if -prm[K_REAR] - 0.5 < lon < prm[K_FRONT] + 0.5 and abs(lat) < prm[K_HW] + 0.5:
                continue
        row[b], row[b + 1] = nx, ny
    reward = prm[K_TIME] + (prm[K_ACC] if acc_id == DEC or (acc_id == ACC and prm[K_ACC_UP] > 0) else 0.0)
    if joint:
        d_path = math.hypot(path[idx, 0] - x, path[idx, 1] - y)
        reward -= prm[K_PATH] * d_path
    crash = hits_building(x, y, yaw, prm[K_FRONT], prm[K_REAR], prm[K_HW], clearance, half, res)
    if not crash and v > 1e-3:
        for j in range(n_peds):
            b = CAR_COLS + PED_COLS * j
            if row[b + 3] < 0:
                continue
            dx, dy = row[b] - x, row[b + 1] - y
            lon, lat = c * dx + s * dy, -s * dx + c * dy
            ex = max(lon - prm[K_FRONT], -prm[K_REAR] - lon, 0.0)
            ey = max(abs(lat) - prm[K_HW], 0.0)
            if ex * ex + ey * ey < prm[K_PED_R] * prm[K_PED_R]:
                crash = True
                break
    if crash:
        return reward + prm[K_CRASH] * (v * v + prm[K_CRASH_BASE]), _hash(row, n_peds, prm), True
    if math.hypot(x - goal[0], y - goal[1]) <= prm[K_GOAL_TOL]:
        return reward, _hash(row, n_peds, prm), True
    return reward, _hash(row, n_peds, prm), False


@njit(cache=True)
def _porca_pedestrians(row, n_peds, stop_id, ped_dirs, cfg, ob_pt, ob_next, ob_prev, ob_dir, ob_convex,
                       disc_off, disc_r, dt):
    pos = np.empty((n_peds, 2))
    vel = np.zeros((n_peds, 2))
    pref = np.zeros((n_peds, 2))
    m = 0
    slots = np.empty(n_peds, np.int64)
    for j in range(n_peds):
        b = CAR_COLS + PED_COLS * j
        it = int(row[b + 3])
        if it < 0:
            continue
        pos[m, 0], pos[m, 1] = row[b], row[b + 1]
        if it != stop_id:
            pref[m, 0], pref[m, 1] = row[b + 2] * ped_dirs[j, it, 0], row[b + 2] * ped_dirs[j, it, 1]
            vel[m, 0], vel[m, 1] = pref[m, 0], pref[m, 1]
        slots[m] = j
        m += 1
    c, s = math.cos(row[2]), math.sin(row[2])
    dpos = np.empty((disc_off.shape[0], 2))
    dvel = np.empty((disc_off.shape[0], 2))
    for k in range(disc_off.shape[0]):
        dpos[k, 0], dpos[k, 1] = row[0] + disc_off[k] * c, row[1] + disc_off[k] * s
        dvel[k, 0], dvel[k, 1] = row[3] * c, row[3] * s
    patience = np.ones(m)
    crowd_step(pos[:m], vel[:m], pref[:m], patience, m, dpos, dvel, disc_r, ob_pt, ob_next, ob_prev, ob_dir,
               ob_convex, cfg, dt)
    for q in range(m):
        b = CAR_COLS + PED_COLS * slots[q]
        if row[b + 4] < 0.5:  # attentive; distracted pedestrians are moved by the caller
            row[b], row[b + 1] = pos[q, 0], pos[q, 1]


@njit(cache=True)
def _step_all(states, action, randoms, joint, path, goal, ped_dirs, n_peds, stop_id, prm, porca_model, porca_cfg,
              ob_pt, ob_next, ob_prev, ob_dir, ob_convex, disc_off, disc_r, clearance, half, res):
    k = states.shape[0]
    nxt = states.copy()
    rewards = np.empty(k)
    obs = np.empty(k, np.int64)
    term = np.empty(k, np.bool_)
    for i in range(k):
        rewards[i], obs[i], term[i] = advance(nxt[i], action, randoms[i], joint, path, goal, ped_dirs, n_peds, stop_id,
                                              prm, porca_model, porca_cfg, ob_pt, ob_next, ob_prev, ob_dir, ob_convex,
                                              disc_off, disc_r, clearance, half, res)
    return nxt, rewards, obs, term


@njit(cache=True)
def _rollouts(states, streams, scenarios, depth, horizon, first, joint, path, goal, ped_dirs, n_peds, stop_id, prm,
              porca_model, porca_cfg, ob_pt, ob_next, ob_prev, ob_dir, ob_convex, disc_off, disc_r, clearance, half, res):
    """Smart-policy rollouts, one per scenario (all start with the node's default move), ended
    by the braking bound."""
    k = states.shape[0]
    gamma = prm[K_GAMMA]
    values = np.zeros(k)
    for i in range(k):
        row = states[i].copy()
        disc, done = 1.0, False
        for t in range(horizon):
            a = first if t == 0 else smart_action(row, n_peds, joint, path, prm)
            r, _, done = advance(row, a, streams[depth + t, scenarios[i]], joint, path, goal, ped_dirs, n_peds, stop_id,
                                 prm, porca_model, porca_cfg, ob_pt, ob_next, ob_prev, ob_dir, ob_convex, disc_off, disc_r,
                                 clearance, half, res)
            values[i] += disc * r
            disc *= gamma
            if done:
                break
        if not done:
            values[i] += disc * braking_bound(row, n_peds, path, prm)
    return values


class CrowdDrivingPOMDP(POMDP):
    """The driving POMDP on a map; :meth:`set_context` gives it each decision's intended path,
    goal and the pedestrians' walking directions per goal."""

    def __init__(self, scenario: Scenario, vehicle: VehicleParams = VehicleParams(), joint: bool = False,
                 params: ModelParams = ModelParams(), rewards: Rewards = Rewards(), porca: PorcaParams = PorcaParams(),
                 discount: float = 1.0):
        self.scenario, self.vehicle, self.joint, self.params, self.rewards = scenario, vehicle, joint, params, rewards
        self.discount = discount
        self.n_actions = 3 * N_STEER if joint else 3
        self.stop_id = len(scenario.ped_goals)
        self.prm = pack(params, rewards, vehicle, porca.radius, discount)
        self.porca_cfg = porca.as_array()
        self.obstacles = polygon_obstacles(scenario.buildings)
        self.discs = vehicle.discs()

    def set_context(self, path: np.ndarray, goal: np.ndarray, ped_dirs: np.ndarray) -> None:
        """path (P, 3) intended path; goal (2,); ped_dirs (n_peds, G, 2) unit walking
        directions of each state pedestrian toward each goal."""
        self.path = np.ascontiguousarray(path)
        self.goal = np.asarray(goal, float)
        self.ped_dirs = np.ascontiguousarray(ped_dirs, float)

    def _args(self):
        sc = self.scenario
        return (self.joint, self.path, self.goal, self.ped_dirs, self.params.n_peds, self.stop_id, self.prm,
                self.params.motion_model == "porca", self.porca_cfg, *self.obstacles, *self.discs,
                sc.clearance, sc.half, RASTER_RES)

    def step(self, states, action, randoms):
        return _step_all(states, int(action), randoms, *self._args())

    def upper_bound(self, states):
        """Every step until the goal costs at least the time penalty, and the car covers at
        most v_max dt per step: the time penalty of the straight-line distance at full speed."""
        d = np.hypot(states[:, 0] - self.goal[0], states[:, 1] - self.goal[1]) - self.params.goal_tolerance
        n = np.ceil(np.maximum(d, 0.0) / (self.vehicle.max_speed * self.params.dt))
        if self.discount >= 1.0:
            return self.rewards.time * n
        return self.rewards.time * (1.0 - self.discount ** n) / (1.0 - self.discount)

    def lower_bound(self, states):
        values = np.array([braking_bound(row, self.params.n_peds, self.path, self.prm) for row in states])
        return values, (DEC if not self.joint else (N_STEER // 2) * 3 + DEC)

    def default_action(self, states, weights):
        return int(smart_action(states[0], self.params.n_peds, self.joint, self.path, self.prm))

    def rollout(self, states, streams, scenarios, depth, horizon):
        first = self.default_action(states, None)
        return float(_rollouts(states, streams, scenarios, depth, horizon, first, *self._args()).sum()), first
