"""PORCA (Luo et al. 2018): ORCA for pedestrians among vehicles, as in the authors' code.

Changes to ORCA (``porca-gppn-peers.md`` §2), all switchable through :class:`PorcaParams`:

- the car is a chain of discs (:meth:`VehicleParams.discs`), always a neighbour within
  ``force_vehicle_dist`` and ranked by its edge distance, with a ``vehicle_horizon_factor``
  times longer horizon (the authors' code leaks that horizon to later neighbours; we do not);
- responsibility: a pedestrian takes ``rho(gap)`` of the avoidance toward a vehicle, from
  ``rho_far`` beyond ``rho_range`` metres of gap to ``rho_near`` at contact; the vehicle takes
  the rest; pedestrian pairs split 1/2;
- patience: the LP objective adds ``w * | |v|^2 - |v_pref|^2 |`` (keep speed, detour rather than
  stop); a nearly stopped pedestrian re-plans with w = 1 / patience; patience decays while it
  is slow, and while it stays above ``no_backwards_patience`` it may not walk backwards
  (v . v_pref >= 0);
- a standing pedestrian in front of a moving car side-steps out of its lane.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, fields
from typing import NamedTuple

import numpy as np
from numba import njit

from .compiled import kernel
from .orca import agent_line, det, edge_buffers, obstacle_lines, solve_velocity

MAX_LINES = 96


@dataclass(frozen=True)
class PorcaParams:
    """Crowd parameters; defaults from the authors' NH-PORCA demo crowd (dt 0.1 s) and PORCA code.

    Distances in m, times in s, speeds in m/s.
    """

    neighbor_dist: float = 5.0
    max_neighbors: int = 5
    time_horizon: float = 2.5
    time_horizon_obst: float = 2.5
    radius: float = 0.25
    max_speed: float = 2.5
    pref_speed: float = 1.2
    vehicle_horizon_factor: float = 10.0
    force_vehicle_dist: float = 4.0
    rho_near: float = 0.95
    rho_far: float = 0.05
    rho_range: float = 10.0
    patience_weight: float = 1.0
    stall_ratio: float = 0.2
    patience_reset_ratio: float = 0.35
    patience_decay: float = 0.9
    no_backwards_patience: float = 0.3
    max_patience_weight: float = 10.0
    sidestep_speed: float = 1.5
    sidestep_lateral: float = 1.05
    sidestep_margin: float = 1.1
    # The car as an ORCA agent (used by NH-PORCA): the authors' car-disc settings.
    car_neighbor_dist: float = 4.0
    car_max_neighbors: int = 2
    car_time_horizon: float = 1.0
    car_time_horizon_obst: float = 2.0

    def __post_init__(self):
        for f in fields(self):
            v = getattr(self, f.name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v >= 0):
                raise ValueError(f"PorcaParams.{f.name} must be a finite number >= 0, got {v!r}")
        if self.max_neighbors < 1 or self.time_horizon <= 0 or self.time_horizon_obst <= 0:
            raise ValueError("PorcaParams: max_neighbors >= 1 and positive time horizons are required")
        if not 0 <= self.rho_far <= self.rho_near <= 1:
            raise ValueError("PorcaParams: need 0 <= rho_far <= rho_near <= 1")

    def as_array(self) -> np.ndarray:
        """The parameters as the float array the compiled code indexes by ``P_*``."""
        return np.array([float(getattr(self, name)) for name in SLOTS])


# Indices into PorcaParams.as_array(), each looked up by the field it holds.
SLOTS = tuple(f.name for f in fields(PorcaParams))
P_NDIST = SLOTS.index("neighbor_dist")
P_MAXN = SLOTS.index("max_neighbors")
P_TAU = SLOTS.index("time_horizon")
P_TAU_OBST = SLOTS.index("time_horizon_obst")
P_RADIUS = SLOTS.index("radius")
P_VMAX = SLOTS.index("max_speed")
P_VPREF = SLOTS.index("pref_speed")
P_VEH_TAU = SLOTS.index("vehicle_horizon_factor")
P_FORCE = SLOTS.index("force_vehicle_dist")
P_RHO_NEAR = SLOTS.index("rho_near")
P_RHO_FAR = SLOTS.index("rho_far")
P_RHO_RANGE = SLOTS.index("rho_range")
P_W = SLOTS.index("patience_weight")
P_STALL = SLOTS.index("stall_ratio")
P_RESET = SLOTS.index("patience_reset_ratio")
P_DECAY = SLOTS.index("patience_decay")
P_NOBACK = SLOTS.index("no_backwards_patience")
P_WMAX = SLOTS.index("max_patience_weight")
P_SIDE_V = SLOTS.index("sidestep_speed")
P_SIDE_LAT = SLOTS.index("sidestep_lateral")
P_SIDE_MARGIN = SLOTS.index("sidestep_margin")
P_CAR_NDIST = SLOTS.index("car_neighbor_dist")
P_CAR_MAXN = SLOTS.index("car_max_neighbors")
P_CAR_TAU = SLOTS.index("car_time_horizon")
P_CAR_TAU_OBST = SLOTS.index("car_time_horizon_obst")


@kernel
def pedestrian_share(gap, rho_near, rho_far, rho_range):
    """Pedestrian's responsibility toward a vehicle at edge-to-edge distance ``gap`` (m)."""
    if gap < 0.0:
        return rho_near
    if gap > rho_range:
        return rho_far
    return rho_far + (rho_near - rho_far) * (rho_range - gap) / rho_range


@njit(cache=True, inline="always")
def _insert_neighbour(nb, nb_d, k, cap, j, d):
    """Insertion of neighbour j at squared distance d into nb[:k], sorted by (distance, index);
    returns the new length (<= cap).  Ties go to the lower index, so the list does not depend
    on the order in which candidates come."""
    if k == cap and (d > nb_d[k - 1] or (d == nb_d[k - 1] and j > nb[k - 1])):
        return k
    if k < cap:
        k += 1
    pos = k - 1
    while pos > 0 and (nb_d[pos - 1] > d or (nb_d[pos - 1] == d and nb[pos - 1] > j)):
        nb[pos], nb_d[pos] = nb[pos - 1], nb_d[pos - 1]
        pos -= 1
    nb[pos], nb_d[pos] = j, d
    return k


@njit(cache=True)
def sweep_order(pos, n_peds):
    """The first ``n_peds`` pedestrians sorted by x: their indices (N,), each one's place in
    that order (N,) and the sorted x and y (N,), along which :func:`_pedestrian_neighbours`
    sweeps outward from a pedestrian."""
    by_x = np.argsort(pos[:n_peds, 0])
    rank = np.empty(n_peds, np.int64)
    rank[by_x] = np.arange(n_peds)
    return by_x, rank, pos[by_x, 0], pos[by_x, 1]


@njit(cache=True, inline="always")
def _sweep(r0, step, px, py, sweep, k, cap, range_sq, nb, nb_d):
    """One side of the sweep from sorted place r0; returns the new (k, range_sq)."""
    by_x, _, xs, ys = sweep
    r = r0 + step
    while 0 <= r < xs.shape[0]:
        dx = xs[r] - px
        dx_sq = dx * dx
        if dx_sq > range_sq or (dx_sq == range_sq and k < cap):
            break
        dy = ys[r] - py
        d = dx_sq + dy * dy
        if d < range_sq or (d == range_sq and k == cap):
            k = _insert_neighbour(nb, nb_d, k, cap, by_x[r], d)
            if k == cap:
                range_sq = nb_d[k - 1]
        r += step
    return k, range_sq


@njit(cache=True, inline="always")
def _pedestrian_neighbours(i, sweep, cfg, nb, nb_d):
    """The nearest pedestrians of pedestrian ``i`` (at most ``max_neighbors`` within
    ``neighbor_dist``) into nb[:k], by squared distance nb_d; returns k and the squared
    distance within which a vehicle disc's edge would join them.

    Sort and sweep (``sweep``: :func:`sweep_order`): candidates come in order of their x
    distance, each side stopping once that alone puts them beyond the nearest found so far.
    At 200 pedestrians it visits about 40 instead of everybody: 3.3x faster than the scan
    (a grid of ``neighbor_dist`` cells was slower than the scan; BENCHMARKS.md)."""
    r0 = sweep[1][i]
    px, py = sweep[2][r0], sweep[3][r0]
    cap = int(cfg[P_MAXN])
    k, range_sq = _sweep(r0, 1, px, py, sweep, 0, cap, cfg[P_NDIST] * cfg[P_NDIST], nb, nb_d)
    return _sweep(r0, -1, px, py, sweep, k, cap, range_sq, nb, nb_d)


@kernel
def vehicle_in_reach(px, py, range_sq, veh_pos, veh_r, cfg):
    """Whether a pedestrian at (px, py) whose neighbour range is ``range_sq`` has the vehicle
    among its neighbours: a disc's edge within the range, or the front disc within
    ``force_vehicle_dist``.  Without it the pedestrian's PORCA velocity is the one it would have
    with no vehicle at all."""
    for c in range(veh_pos.shape[0]):
        dx, dy = veh_pos[c, 0] - px, veh_pos[c, 1] - py
        e = max(math.sqrt(dx * dx + dy * dy) - veh_r[c], 0.0)
        if e * e < range_sq:
            return True
    if veh_pos.shape[0] == 0:
        return False
    c = veh_pos.shape[0] - 1
    dx, dy = veh_pos[c, 0] - px, veh_pos[c, 1] - py
    return dx * dx + dy * dy < cfg[P_FORCE] * cfg[P_FORCE]


class CrowdConstraints(NamedTuple):
    """The part of every pedestrian's PORCA problem that does not depend on the vehicle, for
    pedestrians 0..m-1 (row i is pedestrian i): its nearest pedestrians ``nb[i, :k[i]]`` by
    squared distance ``nb_d``, the squared range ``range_sq`` within which a vehicle disc's edge
    joins them, its ``n_obs[i]`` obstacle lines ``obs_lines[i]`` and its neighbours' agent lines
    ``ped_lines[i, q]`` (neighbour q).  Built once, solved against any vehicle position."""

    k: np.ndarray
    nb: np.ndarray
    nb_d: np.ndarray
    range_sq: np.ndarray
    n_obs: np.ndarray
    obs_lines: np.ndarray
    ped_lines: np.ndarray


@njit(cache=True)
def _no_constraints(n_peds, n_obstacle_vertices, cfg):
    cap = int(cfg[P_MAXN])
    return CrowdConstraints(np.zeros(n_peds, np.int64), np.empty((n_peds, cap), np.int64), np.empty((n_peds, cap)),
                            np.empty(n_peds), np.zeros(n_peds, np.int64), np.empty((n_peds, n_obstacle_vertices, 4)),
                            np.empty((n_peds, cap, 4)))


@kernel
def _pedestrian_constraints(i, row, pos, vel, sweep, obstacles, cfg, dt, cc, edges):
    """Pedestrian ``i``'s car-free constraints into row ``row`` of ``cc`` (``sweep``:
    :func:`sweep_order`; ``edges``: :func:`~.orca.edge_buffers`)."""
    nb, ped_lines = cc.nb, cc.ped_lines
    px, py, vx, vy = pos[i, 0], pos[i, 1], vel[i, 0], vel[i, 1]
    r = cfg[P_RADIUS]
    k, cc.range_sq[row] = _pedestrian_neighbours(i, sweep, cfg, nb[row], cc.nb_d[row])
    cc.k[row] = k
    cc.n_obs[row] = obstacle_lines(px, py, vx, vy, r, cfg[P_VMAX], cfg[P_TAU_OBST], obstacles, cc.obs_lines[row],
                                   int(0), edges)
    inv_tau, inv_dt = 1.0 / cfg[P_TAU], 1.0 / dt
    for q in range(k):
        j = nb[row, q]
        ped_lines[row, q, 0], ped_lines[row, q, 1], ped_lines[row, q, 2], ped_lines[row, q, 3] = agent_line(
            vx, vy, pos[j, 0] - px, pos[j, 1] - py, vx - vel[j, 0], vy - vel[j, 1], 2.0 * r, inv_tau, inv_dt, 0.5)


@njit(cache=True)
def crowd_constraints(pos, vel, n_peds, obstacles, cfg, dt):
    """:class:`CrowdConstraints` of the first ``n_peds`` pedestrians."""
    cc = _no_constraints(n_peds, obstacles.point.shape[0], cfg)
    edges = edge_buffers(obstacles)
    sweep = sweep_order(pos, n_peds)
    for i in range(n_peds):
        _pedestrian_constraints(i, i, pos, vel, sweep, obstacles, cfg, dt, cc, edges)
    return cc


@kernel
def _solve_pedestrian(i, row, cc, pos, vel, ox, oy, patience, n_peds, veh_pos, veh_vel, veh_r, cfg, dt, buf):
    """Pedestrian ``i``'s PORCA velocity into ``buf.result``, for preferred velocity (ox, oy)
    and patience in (0, 1], from its car-free constraints (row ``row`` of ``cc``) and the
    vehicle's discs (C may be 0); returns its new patience."""
    lines, scratch, nb, nb_d, result = buf
    px, py = pos[i, 0], pos[i, 1]
    vx, vy = vel[i, 0], vel[i, 1]
    r = cfg[P_RADIUS]
    vmax = cfg[P_VMAX]
    cap = int(cfg[P_MAXN])
    # Neighbours: pedestrians j < n_peds, vehicle discs encoded as n_peds + k.  Discs join the
    # pedestrians' sorted list; the pedestrians keep their order (and so their lines' order).
    k, range_sq = cc.k[row], cc.range_sq[row]
    ped_nb, ped_nb_d, ped_lines, obs_lines = cc.nb, cc.nb_d, cc.ped_lines, cc.obs_lines
    for q in range(k):
        nb[q], nb_d[q] = ped_nb[row, q], ped_nb_d[row, q]
    n_disc = veh_pos.shape[0]
    has_vehicle = False
    for c in range(n_disc):
        dx, dy = veh_pos[c, 0] - px, veh_pos[c, 1] - py
        e = max(math.sqrt(dx * dx + dy * dy) - veh_r[c], 0.0)
        if e * e < range_sq:
            k = _insert_neighbour(nb, nb_d, k, cap, n_peds + c, e * e)
    for q in range(k):
        if nb[q] >= n_peds:
            has_vehicle = True
    if n_disc > 0 and not has_vehicle:
        c = n_disc - 1  # the front disc, as the authors force-insert
        dx, dy = veh_pos[c, 0] - px, veh_pos[c, 1] - py
        if dx * dx + dy * dy < cfg[P_FORCE] * cfg[P_FORCE]:
            nb[k], nb_d[k] = n_peds + c, 0.0
            k += 1
            has_vehicle = True

    # A standing pedestrian in the car's way steps aside, perpendicular to the car's motion.
    if has_vehicle and ox * ox + oy * oy <= 0.01:
        cvx, cvy = veh_vel[0, 0], veh_vel[0, 1]
        cs = math.sqrt(cvx * cvx + cvy * cvy)
        if cs > 1e-3:
            ux, uy = cvx / cs, cvy / cs
            bx, by = px - veh_pos[0, 0], py - veh_pos[0, 1]
            ahead = bx * ux + by * uy
            lateral = det(ux, uy, bx, by)
            reach = veh_pos[n_disc - 1, 0] * ux + veh_pos[n_disc - 1, 1] * uy - (veh_pos[0, 0] * ux + veh_pos[0, 1] * uy)
            if -0.5 < ahead < reach + 2.0 * cs + cfg[P_SIDE_MARGIN] and abs(lateral) < cfg[P_SIDE_LAT]:
                side = 1.0 if lateral >= 0.0 else -1.0
                ox, oy = -uy * side * cfg[P_SIDE_V], ux * side * cfg[P_SIDE_V]

    n = cc.n_obs[row]
    for q in range(n):
        for a in range(4):
            lines[q, a] = obs_lines[row, q, a]
    pref_sp = math.sqrt(ox * ox + oy * oy)
    if pref_sp > 0.05 and patience > cfg[P_NOBACK]:
        # No walking backwards: v . v_pref >= 0 (a hard line through the origin).
        lines[n, 0], lines[n, 1], lines[n, 2], lines[n, 3] = 0.0, 0.0, oy / pref_sp, -ox / pref_sp
        n += 1
    n_hard = n
    inv_dt = 1.0 / dt
    ped = 0  # the next pedestrian neighbour's precomputed line
    for q in range(k):
        if n >= lines.shape[0]:
            break
        j = nb[q]
        if j < n_peds:
            for a in range(4):
                lines[n, a] = ped_lines[row, ped, a]
            ped += 1
        else:
            c = j - n_peds
            rx, ry = veh_pos[c, 0] - px, veh_pos[c, 1] - py
            R = r + veh_r[c]
            share = pedestrian_share(math.sqrt(rx * rx + ry * ry) - R, cfg[P_RHO_NEAR], cfg[P_RHO_FAR], cfg[P_RHO_RANGE])
            lines[n, 0], lines[n, 1], lines[n, 2], lines[n, 3] = agent_line(
                vx, vy, rx, ry, vx - veh_vel[c, 0], vy - veh_vel[c, 1], R, 1.0 / (cfg[P_TAU] * cfg[P_VEH_TAU]), inv_dt,
                share)
        n += 1
    solve_velocity(lines, n, n_hard, vmax, ox, oy, cfg[P_W], result, scratch)
    sp = math.sqrt(result[0] * result[0] + result[1] * result[1])
    if pref_sp > 0.05 and sp < cfg[P_STALL] * pref_sp:
        w2 = min(1.0 / max(patience, 1e-6), cfg[P_WMAX])
        solve_velocity(lines, n, n_hard, vmax, ox, oy, w2, result, scratch)
        sp = math.sqrt(result[0] * result[0] + result[1] * result[1])
    if pref_sp <= 0.05 or sp >= cfg[P_RESET] * pref_sp:
        return 1.0
    return patience * cfg[P_DECAY]


class SolveBuffers(NamedTuple):
    """Scratch space of :func:`_solve_pedestrian`, allocated once per crowd and reused."""

    lines: np.ndarray
    scratch: np.ndarray
    nb: np.ndarray
    nb_d: np.ndarray
    result: np.ndarray


@njit(cache=True)
def solve_buffers(n_obstacle_vertices, cfg, n_disc):
    lines = np.empty((MAX_LINES + n_obstacle_vertices, 4))
    cap = int(cfg[P_MAXN]) + 1
    return SolveBuffers(lines, np.empty_like(lines), np.empty(cap + n_disc, np.int64), np.empty(cap + n_disc),
                        np.empty(2))


@kernel
def pedestrian_velocity(i, cc, pos, vel, pref, n_peds, veh_pos, veh_vel, veh_r, cfg, dt, buf):
    """Pedestrian ``i``'s PORCA velocity (vx, vy) at patience 1 against the vehicle's discs,
    from the crowd's :class:`CrowdConstraints` ``cc``: the velocity :func:`crowd_step` gives it
    from the same state.  ``buf``: :func:`solve_buffers` with room for the discs."""
    _solve_pedestrian(i, i, cc, pos, vel, pref[i, 0], pref[i, 1], 1.0, n_peds, veh_pos, veh_vel, veh_r, cfg, dt,
                      buf)
    return buf.result[0], buf.result[1]


@njit(cache=True)
def vehicle_free_velocities(cc, pos, vel, pref, n_peds, cfg, dt, buf):
    """What every pedestrian's PORCA velocity (N, 2) would be with no vehicle: shared by every
    position of the car that stays out of that pedestrian's reach (:func:`vehicle_in_reach`
    with ``cc.range_sq``)."""
    none = np.empty((0, 2))
    out = np.empty((n_peds, 2))
    for i in range(n_peds):
        out[i, 0], out[i, 1] = pedestrian_velocity(i, cc, pos, vel, pref, n_peds, none, none, np.empty(0), cfg, dt, buf)
    return out


@njit(cache=True)
def crowd_step(pos, vel, pref, patience, n_peds, veh_pos, veh_vel, veh_r,
               obstacles, cfg, dt):
    """One synchronous PORCA step of the first ``n_peds`` pedestrians (in place).

    pos, vel, pref: (N, 2) positions (m), velocities and preferred velocities (m/s).
    patience: (N,) in (0, 1].  veh_pos, veh_vel, veh_r: (C, 2), (C, 2), (C,) the car's discs
    (C may be 0).  obstacles: the map's :class:`~sumo_scenarios.geometry.Obstacles`.  cfg:
    :meth:`PorcaParams.as_array`.  All new velocities are computed from the old state, then
    every pedestrian moves by v dt.
    """
    # One row of constraints, reused pedestrian after pedestrian: it stays in cache.
    cc = _no_constraints(int(1), obstacles.point.shape[0], cfg)
    buf = solve_buffers(obstacles.point.shape[0], cfg, veh_pos.shape[0])
    edges = edge_buffers(obstacles)
    sweep = sweep_order(pos, n_peds)
    new_vel = np.empty((n_peds, 2))
    for i in range(n_peds):
        _pedestrian_constraints(i, int(0), pos, vel, sweep, obstacles, cfg, dt, cc, edges)
        patience[i] = _solve_pedestrian(i, int(0), cc, pos, vel, pref[i, 0], pref[i, 1], patience[i], n_peds, veh_pos,
                                        veh_vel, veh_r, cfg, dt, buf)
        new_vel[i, 0], new_vel[i, 1] = buf.result[0], buf.result[1]
    for i in range(n_peds):
        vel[i, 0], vel[i, 1] = new_vel[i, 0], new_vel[i, 1]
        pos[i, 0] += new_vel[i, 0] * dt
        pos[i, 1] += new_vel[i, 1] * dt


@njit(cache=True)
def vehicle_velocity(disc_pos, disc_r, car_vel, pref_x, pref_y, heading, cone_half_angle, car_max_speed,
                     ped_pos, ped_vel, n_peds, obstacles, cfg, dt):
    """The car's PORCA velocity (NH-PORCA): every disc avoids its nearest pedestrians with the
    vehicle's share 1 - rho, avoids the buildings, and the velocity must lie in a cone of
    ``cone_half_angle`` around ``heading`` (the non-holonomic constraint).  Returns (vx, vy)."""
    lines = np.empty((MAX_LINES + 4 * obstacles.point.shape[0], 4))
    scratch = np.empty_like(lines)
    cvx, cvy = car_vel[0], car_vel[1]
    # The heading cone: angle(v) >= heading - a and angle(v) <= heading + a.
    lines[0, 0], lines[0, 1] = 0.0, 0.0
    lines[0, 2], lines[0, 3] = math.cos(heading - cone_half_angle), math.sin(heading - cone_half_angle)
    lines[1, 0], lines[1, 1] = 0.0, 0.0
    lines[1, 2], lines[1, 3] = -math.cos(heading + cone_half_angle), -math.sin(heading + cone_half_angle)
    n = int(2)
    edges = edge_buffers(obstacles)
    for c in range(disc_pos.shape[0]):
        if n + obstacles.point.shape[0] < lines.shape[0]:
            n = obstacle_lines(disc_pos[c, 0], disc_pos[c, 1], cvx, cvy, disc_r[c], car_max_speed,
                               cfg[P_CAR_TAU_OBST], obstacles, lines, n, edges)
    n_hard = n
    cap = int(cfg[P_CAR_MAXN])
    nb = np.empty(cap + 1, np.int64)
    nb_d = np.empty(cap + 1)
    r_ped = cfg[P_RADIUS]
    for c in range(disc_pos.shape[0]):
        range_sq = cfg[P_CAR_NDIST] ** 2
        k = 0
        for j in range(n_peds):
            dx, dy = ped_pos[j, 0] - disc_pos[c, 0], ped_pos[j, 1] - disc_pos[c, 1]
            e = max(math.sqrt(dx * dx + dy * dy) - disc_r[c], 0.0)
            if e * e < range_sq:
                k = _insert_neighbour(nb, nb_d, k, cap, j, e * e)
                if k == cap:
                    range_sq = nb_d[k - 1]
        for q in range(k):
            if n >= lines.shape[0]:
                break
            j = nb[q]
            rx, ry = ped_pos[j, 0] - disc_pos[c, 0], ped_pos[j, 1] - disc_pos[c, 1]
            R = r_ped + disc_r[c]
            share = 1.0 - pedestrian_share(math.sqrt(rx * rx + ry * ry) - R, cfg[P_RHO_NEAR], cfg[P_RHO_FAR], cfg[P_RHO_RANGE])
            lines[n, 0], lines[n, 1], lines[n, 2], lines[n, 3] = agent_line(
                cvx, cvy, rx, ry, cvx - ped_vel[j, 0], cvy - ped_vel[j, 1], R, 1.0 / cfg[P_CAR_TAU], 1.0 / dt, share)
            n += 1
    result = np.empty(2)
    solve_velocity(lines, n, n_hard, car_max_speed, pref_x, pref_y, 0.0, result, scratch)
    return result[0], result[1]


@njit(cache=True)
def pedestrian_responses(i, prefs, pos, vel, patience, n_peds, veh_pos, veh_vel, veh_r,
                         obstacles, cfg, dt):
    """PORCA velocity (G, 2) of pedestrian ``i`` for each candidate preferred velocity in
    ``prefs`` (G, 2), everybody else as they are: the attentive prediction of the belief."""
    cc = _no_constraints(int(1), obstacles.point.shape[0], cfg)
    _pedestrian_constraints(i, int(0), pos, vel, sweep_order(pos, n_peds), obstacles, cfg, dt, cc,
                            edge_buffers(obstacles))
    buf = solve_buffers(obstacles.point.shape[0], cfg, veh_pos.shape[0])
    out = np.empty((prefs.shape[0], 2))
    for g in range(prefs.shape[0]):
        _solve_pedestrian(i, int(0), cc, pos, vel, prefs[g, 0], prefs[g, 1], patience[i], n_peds, veh_pos, veh_vel,
                          veh_r, cfg, dt, buf)
        out[g, 0], out[g, 1] = buf.result[0], buf.result[1]
    return out
