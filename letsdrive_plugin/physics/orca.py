"""ORCA (van den Berg et al. 2011) with RVO2's semantics, compiled with numba.

A constraint is a directed line stored as a row ``(px, py, dx, dy)``: point p, unit direction
d; the permitted velocities lie on its left, i.e. v is forbidden when det(d, p - v) > 0.

- :func:`agent_line`: the half-plane induced by one neighbour, with a responsibility share
  (RVO2 uses 1/2; PORCA changes it for pedestrian-vehicle pairs) and the colliding case.
- :func:`obstacle_lines`: half-planes of static polygon edges (no reciprocity).
- :func:`linear_program2` / :func:`linear_program3`: the incremental 2-D LP and its fallback
  that minimises the largest violation of agent lines while obstacle lines stay hard.

The 1-D objective inside the LP optionally carries PORCA's "patience" term
J(v) = |v - v_pref|^2 + w * | |v|^2 - |v_pref|^2 | (w = 0 is plain ORCA); it is minimised
exactly over the feasible segment (RVO2 minimises |v - v_pref|^2 only).
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from .compiled import kernel

EPS = 1e-5


@njit(cache=True, inline="always")
def det(ax, ay, bx, by):
    return ax * by - ay * bx


@njit(cache=True, inline="always")
def agent_line(vx, vy, rel_px, rel_py, rel_vx, rel_vy, combined_radius, inv_tau, inv_dt, share):
    """The ORCA line (px, py, dx, dy) for an agent with velocity (vx, vy) against a neighbour
    at relative position ``rel_p`` (neighbour minus agent) and relative velocity ``rel_v``
    (agent minus neighbour).  ``share`` is the agent's part of the avoidance effort."""
    dist_sq = rel_px * rel_px + rel_py * rel_py
    r_sq = combined_radius * combined_radius
    if dist_sq > r_sq:
        # Vector from the centre of the cut-off circle (rel_p / tau) to the relative velocity.
        wx, wy = rel_vx - inv_tau * rel_px, rel_vy - inv_tau * rel_py
        w_sq = wx * wx + wy * wy
        dot1 = wx * rel_px + wy * rel_py
        if dot1 < 0.0 and dot1 * dot1 > r_sq * w_sq:
            # Closest boundary point lies on the cut-off circle.
            w_len = math.sqrt(w_sq)
            ux, uy = wx / w_len, wy / w_len
            dx, dy = uy, -ux
            scale = combined_radius * inv_tau - w_len
            ux, uy = scale * ux, scale * uy
        else:
            # Project on the nearer leg of the truncated cone.
            leg = math.sqrt(dist_sq - r_sq)
            if det(rel_px, rel_py, wx, wy) > 0.0:
                dx = (rel_px * leg - rel_py * combined_radius) / dist_sq
                dy = (rel_px * combined_radius + rel_py * leg) / dist_sq
            else:
                dx = -(rel_px * leg + rel_py * combined_radius) / dist_sq
                dy = -(-rel_px * combined_radius + rel_py * leg) / dist_sq
            dot2 = rel_vx * dx + rel_vy * dy
            ux, uy = dot2 * dx - rel_vx, dot2 * dy - rel_vy
    else:
        # Already overlapping: resolve within one time step.
        wx, wy = rel_vx - inv_dt * rel_px, rel_vy - inv_dt * rel_py
        w_len = math.sqrt(wx * wx + wy * wy)
        if w_len < EPS:  # coincident centres and velocities: pick any separating direction
            wx, wy, w_len = 1.0, 0.0, 1.0
        ux, uy = wx / w_len, wy / w_len
        dx, dy = uy, -ux
        scale = combined_radius * inv_dt - w_len
        ux, uy = scale * ux, scale * uy
    return vx + share * ux, vy + share * uy, dx, dy


@njit(cache=True, inline="always")
def _segment_dist_sq(px, py, ax, ay, bx, by):
    ex, ey = bx - ax, by - ay
    l2 = ex * ex + ey * ey
    t = 0.0 if l2 <= 0.0 else min(max(((px - ax) * ex + (py - ay) * ey) / l2, 0.0), 1.0)
    qx, qy = ax + t * ex - px, ay + t * ey - py
    return qx * qx + qy * qy


@njit(cache=True, inline="always")
def _add_line(lines, n, px, py, dx, dy):
    lines[n, 0], lines[n, 1], lines[n, 2], lines[n, 3] = px, py, dx, dy
    return n + 1


@njit(cache=True)
def edge_buffers(obstacles):
    """Scratch space of :func:`obstacle_lines` for a map's obstacles, allocated once per crowd."""
    m = obstacles.point.shape[0]
    return np.empty(m, np.int64), np.empty(m)


@njit(cache=True, inline="always")
def _edges_in_reach(px, py, reach, obstacles, order, dists):
    """The edges within ``reach`` of (px, py), nearest first, into order[:k]; returns k."""
    ob_pt, ob_next = obstacles.point, obstacles.next
    reach_sq = reach * reach
    k = 0
    for i in range(ob_pt.shape[0]):
        ax, ay = ob_pt[i, 0], ob_pt[i, 1]
        bx, by = ob_pt[ob_next[i], 0], ob_pt[ob_next[i], 1]
        # The edge's bounding box first: most edges of a map are far, and the box is no farther.
        if (px + reach <= min(ax, bx) or px - reach >= max(ax, bx)
                or py + reach <= min(ay, by) or py - reach >= max(ay, by)):
            continue
        d = _segment_dist_sq(px, py, ax, ay, bx, by)
        if d < reach_sq:
            pos = k
            while pos > 0 and dists[pos - 1] > d:
                dists[pos], order[pos] = dists[pos - 1], order[pos - 1]
                pos -= 1
            dists[pos], order[pos] = d, i
            k += 1
    return k


@kernel
def obstacle_lines(px, py, vx, vy, radius, max_speed, tau_obst, obstacles, lines, n, edges):
    """Append the lines of every obstacle edge the agent at (px, py), moving at (vx, vy), can
    reach within ``tau_obst`` at ``max_speed``; ``obstacles``: the map's
    :class:`~sumo_scenarios.geometry.Obstacles`, whose edges run from vertex i to next[i] of
    counter-clockwise polygons; ``edges``: :func:`edge_buffers`.  Returns the new count.

    Edges are taken nearest first, and an edge already covered by earlier lines is skipped,
    as in RVO2 (the order matters for that test).
    """
    ob_pt, ob_next, ob_prev, ob_dir, ob_convex = obstacles
    inv_t = 1.0 / tau_obst
    order, dists = edges
    k = _edges_in_reach(px, py, tau_obst * max_speed + radius, obstacles, order, dists)
    r_sq = radius * radius
    for idx in range(k):
        o1 = order[idx]
        o2 = ob_next[o1]
        r1x, r1y = ob_pt[o1, 0] - px, ob_pt[o1, 1] - py
        r2x, r2y = ob_pt[o2, 0] - px, ob_pt[o2, 1] - py
        covered = False
        for j in range(n):
            if (det(inv_t * r1x - lines[j, 0], inv_t * r1y - lines[j, 1], lines[j, 2], lines[j, 3]) - inv_t * radius >= -EPS
                    and det(inv_t * r2x - lines[j, 0], inv_t * r2y - lines[j, 1], lines[j, 2], lines[j, 3]) - inv_t * radius >= -EPS):
                covered = True
                break
        if covered:
            continue
        d1 = r1x * r1x + r1y * r1y
        d2 = r2x * r2x + r2y * r2y
        ex, ey = ob_pt[o2, 0] - ob_pt[o1, 0], ob_pt[o2, 1] - ob_pt[o1, 1]
        s = (-r1x * ex - r1y * ey) / (ex * ex + ey * ey)
        lx, ly = -r1x - s * ex, -r1y - s * ey
        d_line = lx * lx + ly * ly
        # Collisions with the edge: push straight out of it.
        if s < 0.0 and d1 <= r_sq:
            if ob_convex[o1]:
                nrm = math.sqrt(d1)
                n = _add_line(lines, n, 0.0, 0.0, -r1y / nrm, r1x / nrm)
            continue
        if s > 1.0 and d2 <= r_sq:
            if ob_convex[o2] and det(r2x, r2y, ob_dir[o2, 0], ob_dir[o2, 1]) >= 0.0:
                nrm = math.sqrt(d2)
                n = _add_line(lines, n, 0.0, 0.0, -r2y / nrm, r2x / nrm)
            continue
        if 0.0 <= s <= 1.0 and d_line <= r_sq:
            n = _add_line(lines, n, 0.0, 0.0, -ob_dir[o1, 0], -ob_dir[o1, 1])
            continue
        # No collision: the two legs of the velocity obstacle.
        if s < 0.0 and d_line <= r_sq:
            # Edge seen obliquely from its start: both legs from vertex o1.
            if not ob_convex[o1]:
                continue
            o2 = o1
            leg = math.sqrt(d1 - r_sq)
            llx, lly = (r1x * leg - r1y * radius) / d1, (r1x * radius + r1y * leg) / d1
            rlx, rly = (r1x * leg + r1y * radius) / d1, (-r1x * radius + r1y * leg) / d1
        elif s > 1.0 and d_line <= r_sq:
            if not ob_convex[o2]:
                continue
            o1 = o2
            leg = math.sqrt(d2 - r_sq)
            llx, lly = (r2x * leg - r2y * radius) / d2, (r2x * radius + r2y * leg) / d2
            rlx, rly = (r2x * leg + r2y * radius) / d2, (-r2x * radius + r2y * leg) / d2
        else:
            if ob_convex[o1]:
                leg = math.sqrt(d1 - r_sq)
                llx, lly = (r1x * leg - r1y * radius) / d1, (r1x * radius + r1y * leg) / d1
            else:
                llx, lly = -ob_dir[o1, 0], -ob_dir[o1, 1]
            if ob_convex[o2]:
                leg = math.sqrt(d2 - r_sq)
                rlx, rly = (r2x * leg + r2y * radius) / d2, (-r2x * radius + r2y * leg) / d2
            else:
                rlx, rly = ob_dir[o1, 0], ob_dir[o1, 1]
        # A leg pointing into the neighbouring edge is replaced by that edge ("foreign" leg).
        left_foreign = False
        right_foreign = False
        prev = ob_prev[o1]
        if ob_convex[o1] and det(llx, lly, -ob_dir[prev, 0], -ob_dir[prev, 1]) >= 0.0:
            llx, lly = -ob_dir[prev, 0], -ob_dir[prev, 1]
            left_foreign = True
        if ob_convex[o2] and det(rlx, rly, ob_dir[o2, 0], ob_dir[o2, 1]) <= 0.0:
            rlx, rly = ob_dir[o2, 0], ob_dir[o2, 1]
            right_foreign = True
        lcx, lcy = inv_t * (ob_pt[o1, 0] - px), inv_t * (ob_pt[o1, 1] - py)
        rcx, rcy = inv_t * (ob_pt[o2, 0] - px), inv_t * (ob_pt[o2, 1] - py)
        cvx, cvy = rcx - lcx, rcy - lcy
        same = o1 == o2
        t = 0.5 if same else ((vx - lcx) * cvx + (vy - lcy) * cvy) / (cvx * cvx + cvy * cvy)
        t_left = (vx - lcx) * llx + (vy - lcy) * lly
        t_right = (vx - rcx) * rlx + (vy - rcy) * rly
        if (t < 0.0 and t_left < 0.0) or (same and t_left < 0.0 and t_right < 0.0):
            wx, wy = vx - lcx, vy - lcy
            wl = math.sqrt(wx * wx + wy * wy)
            wx, wy = wx / wl, wy / wl
            n = _add_line(lines, n, lcx + radius * inv_t * wx, lcy + radius * inv_t * wy, wy, -wx)
            continue
        if t > 1.0 and t_right < 0.0:
            wx, wy = vx - rcx, vy - rcy
            wl = math.sqrt(wx * wx + wy * wy)
            wx, wy = wx / wl, wy / wl
            n = _add_line(lines, n, rcx + radius * inv_t * wx, rcy + radius * inv_t * wy, wy, -wx)
            continue
        inf = np.inf
        if t < 0.0 or t > 1.0 or same:
            dc = inf
        else:
            qx, qy = vx - (lcx + t * cvx), vy - (lcy + t * cvy)
            dc = qx * qx + qy * qy
        if t_left < 0.0:
            dl = inf
        else:
            qx, qy = vx - (lcx + t_left * llx), vy - (lcy + t_left * lly)
            dl = qx * qx + qy * qy
        if t_right < 0.0:
            dr = inf
        else:
            qx, qy = vx - (rcx + t_right * rlx), vy - (rcy + t_right * rly)
            dr = qx * qx + qy * qy
        if dc <= dl and dc <= dr:
            dx, dy = -ob_dir[o1, 0], -ob_dir[o1, 1]
            n = _add_line(lines, n, lcx + radius * inv_t * -dy, lcy + radius * inv_t * dx, dx, dy)
        elif dl <= dr:
            if left_foreign:
                continue
            n = _add_line(lines, n, lcx + radius * inv_t * -lly, lcy + radius * inv_t * llx, llx, lly)
        else:
            if right_foreign:
                continue
            dx, dy = -rlx, -rly
            n = _add_line(lines, n, rcx + radius * inv_t * -dy, rcy + radius * inv_t * dx, dx, dy)
    return n


@njit(cache=True, inline="always")
def _objective(vx, vy, ox, oy, w, s_sq):
    dx, dy = vx - ox, vy - oy
    return dx * dx + dy * dy + w * abs(vx * vx + vy * vy - s_sq)


@njit(cache=True, inline="always")
def _best_on_segment(px, py, dx, dy, t_lo, t_hi, ox, oy, w):
    """argmin over t in [t_lo, t_hi] of J(p + t d) (see the module docstring)."""
    t_plain = dx * (ox - px) + dy * (oy - py)
    if w <= 0.0:
        return min(max(t_plain, t_lo), t_hi)
    s_sq = ox * ox + oy * oy
    pd = px * dx + py * dy
    disc = pd * pd - (px * px + py * py) + s_sq
    sq = math.sqrt(disc) if disc >= 0.0 else 0.0
    best_t, best_j = t_lo, np.inf
    # Candidates: the segment's ends; the unconstrained minimiser of the part outside the
    # circle |v| = |v_pref|; of the part inside it (convex only for w < 1); the kinks where the
    # segment crosses that circle.
    for c in range(6):
        if c == 0:
            t = t_lo
        elif c == 1:
            t = t_hi
        elif c == 2:
            t = (dx * (ox - (1.0 + w) * px) + dy * (oy - (1.0 + w) * py)) / (1.0 + w)
        elif c == 3:
            t = (dx * (ox - (1.0 - w) * px) + dy * (oy - (1.0 - w) * py)) / (1.0 - w) if w < 1.0 else t_lo
        elif disc < 0.0:
            break
        else:
            t = -pd - sq if c == 4 else -pd + sq
        t = min(max(t, t_lo), t_hi)
        j = _objective(px + t * dx, py + t * dy, ox, oy, w, s_sq)
        if j < best_j:
            best_t, best_j = t, j
    return best_t


@njit(cache=True, inline="always")
def linear_program1(lines, i, max_speed, ox, oy, dir_opt, w, result):
    """Optimise on line i subject to lines 0..i-1 and |v| <= max_speed; False if infeasible."""
    px, py, dx, dy = lines[i, 0], lines[i, 1], lines[i, 2], lines[i, 3]
    dot = px * dx + py * dy
    disc = dot * dot + max_speed * max_speed - (px * px + py * py)
    if disc < 0.0:
        return False
    sq = math.sqrt(disc)
    t_lo, t_hi = -dot - sq, -dot + sq
    for j in range(i):
        den = det(dx, dy, lines[j, 2], lines[j, 3])
        num = det(lines[j, 2], lines[j, 3], px - lines[j, 0], py - lines[j, 1])
        if abs(den) <= EPS:
            if num < 0.0:
                return False
            continue
        t = num / den
        if den >= 0.0:
            t_hi = min(t_hi, t)
        else:
            t_lo = max(t_lo, t)
        if t_lo > t_hi:
            return False
    if dir_opt:
        t = t_hi if ox * dx + oy * dy > 0.0 else t_lo
    else:
        t = _best_on_segment(px, py, dx, dy, t_lo, t_hi, ox, oy, w)
    result[0] = px + t * dx
    result[1] = py + t * dy
    return True


@kernel
def linear_program2(lines, n, max_speed, ox, oy, dir_opt, w, result):
    """Incremental LP over lines[:n]; returns n on success, else the index of the failing line
    (``result`` then holds the best velocity before it)."""
    if dir_opt:
        result[0], result[1] = ox * max_speed, oy * max_speed
    else:
        sp = math.sqrt(ox * ox + oy * oy)
        scale = max_speed / sp if sp > max_speed else 1.0
        result[0], result[1] = ox * scale, oy * scale
    for i in range(n):
        if det(lines[i, 2], lines[i, 3], lines[i, 0] - result[0], lines[i, 1] - result[1]) > 0.0:
            bx, by = result[0], result[1]
            if not linear_program1(lines, i, max_speed, ox, oy, dir_opt, w, result):
                result[0], result[1] = bx, by
                return i
    return n


@kernel
def linear_program3(lines, n, n_hard, begin, max_speed, result, scratch):
    """Fallback when the LP is infeasible from line ``begin`` on: minimise the largest violation
    of the soft lines ``lines[n_hard:n]`` keeping ``lines[:n_hard]`` hard."""
    distance = 0.0
    for i in range(begin, n):
        px, py, dx, dy = lines[i, 0], lines[i, 1], lines[i, 2], lines[i, 3]
        if det(dx, dy, px - result[0], py - result[1]) <= distance:
            continue
        for j in range(n_hard):
            for a in range(4):
                scratch[j, a] = lines[j, a]
        m = n_hard
        for j in range(n_hard, i):
            qx, qy, ex, ey = lines[j, 0], lines[j, 1], lines[j, 2], lines[j, 3]
            den = det(dx, dy, ex, ey)
            if abs(den) <= EPS:
                if dx * ex + dy * ey > 0.0:
                    continue  # same direction: line j is implied
                ax, ay = 0.5 * (px + qx), 0.5 * (py + qy)
            else:
                t = det(ex, ey, px - qx, py - qy) / den
                ax, ay = px + t * dx, py + t * dy
            bx, by = ex - dx, ey - dy
            bl = math.sqrt(bx * bx + by * by)
            m = _add_line(scratch, m, ax, ay, bx / bl, by / bl)
        keep_x, keep_y = result[0], result[1]
        if linear_program2(scratch, m, max_speed, -dy, dx, bool(True), 0.0, result) < m:
            # Only float error can make this fail; keep the previous answer.
            result[0], result[1] = keep_x, keep_y
        distance = det(dx, dy, px - result[0], py - result[1])


@kernel
def solve_velocity(lines, n, n_hard, max_speed, ox, oy, w, result, scratch):
    """The ORCA velocity: the LP optimum, or the least-violating velocity if infeasible."""
    fail = linear_program2(lines, n, max_speed, ox, oy, bool(False), w, result)
    if fail < n:
        linear_program3(lines, n, n_hard, fail, max_speed, result, scratch)
