import math

import numpy as np
import pytest

from letsdrive_plugin.physics.orca import (
    agent_line,
    det,
    edge_buffers,
    linear_program1,
    linear_program2,
    linear_program3,
    obstacle_lines,
    solve_velocity,
)
from sumo_scenarios.geometry import polygon_obstacles

TAU, DT = 2.5, 0.1


def orca_velocity(p, v, pref, neighbours, vmax=2.5, r=0.25, share=0.5, w=0.0, obstacles=None):
    """New velocity of one agent against (position, velocity) neighbours, all radius r."""
    lines = np.zeros((64, 4))
    n = 0
    if obstacles is not None:
        n = obstacle_lines(p[0], p[1], v[0], v[1], r, vmax, TAU, obstacles, lines, 0, edge_buffers(obstacles))
    n_hard = n
    for q, u in neighbours:
        lines[n] = agent_line(v[0], v[1], q[0] - p[0], q[1] - p[1], v[0] - u[0], v[1] - u[1], 2 * r, 1 / TAU, 1 / DT, share)
        n += 1
    out = np.zeros(2)
    solve_velocity(lines, n, n_hard, vmax, pref[0], pref[1], w, out, np.zeros_like(lines))
    return out


def min_distance(p_rel, v_rel, horizon):
    """Closest approach of relative motion p_rel + t v_rel over t in [0, horizon]."""
    t = np.clip(-np.dot(p_rel, v_rel) / max(np.dot(v_rel, v_rel), 1e-12), 0, horizon)
    return float(np.linalg.norm(p_rel + t * v_rel))


def test_head_on_agents_avoid_symmetrically_with_shared_effort():
    pa, pb = np.array([-2.0, 0.0]), np.array([2.0, 0.0])
    va, vb = np.array([1.0, 0.0]), np.array([-1.0, 0.0])
    na = orca_velocity(pa, va, va, [(pb, vb)])
    nb = orca_velocity(pb, vb, vb, [(pa, va)])
    assert nb == pytest.approx(-na, abs=1e-9)  # point symmetry of the reciprocal solution
    assert abs(na[1]) > 0.05  # each swerves ...
    # ... by half, so together they just clear each other within the horizon.
    assert min_distance(pb - pa, nb - na, TAU) == pytest.approx(0.5, abs=1e-6)


def test_agent_at_its_goal_stays_put_and_far_agents_are_ignored():
    v = orca_velocity(np.zeros(2), np.zeros(2), np.zeros(2), [(np.array([20.0, 0]), np.array([-1.0, 0]))])
    assert v == pytest.approx([0.0, 0.0], abs=1e-12)


def test_preferred_velocity_above_max_speed_is_clipped():
    v = orca_velocity(np.zeros(2), np.zeros(2), np.array([3.0, 4.0]), [], vmax=2.5)
    assert v == pytest.approx([1.5, 2.0])


def test_overlapping_agents_separate_within_one_step():
    v = orca_velocity(np.zeros(2), np.zeros(2), np.zeros(2), [(np.array([0.3, 0.0]), np.zeros(2))])
    # Half of the 0.2 m overlap within one 0.1 s step: at least 1 m/s away from the neighbour.
    assert v[0] == pytest.approx(-1.0, abs=1e-9)


def test_infeasible_program_falls_back_to_least_violation():
    lines = np.array([[1.0, 0.0, 0.0, -1.0],    # v_x >= 1
                      [-1.0, 0.0, 0.0, 1.0]])   # v_x <= -1
    out = np.zeros(2)
    assert linear_program2(lines, 2, 5.0, 0.0, 0.0, False, 0.0, out) == 1
    linear_program3(lines, 2, 0, 1, 5.0, out, np.zeros((4, 4)))
    assert out[0] == pytest.approx(0.0, abs=1e-9)  # both violated by 1: the minimax point
    out = np.zeros(2)
    linear_program2(lines, 2, 5.0, 0.0, 0.0, False, 0.0, out)
    linear_program3(lines, 2, 1, 1, 5.0, out, np.zeros((4, 4)))  # first line hard
    assert out[0] == pytest.approx(1.0, abs=1e-9)


@pytest.mark.parametrize("w", [0.0, 0.5, 1.0, 3.0])
def test_patience_objective_is_minimised_exactly_on_the_segment(w):
    rng = np.random.default_rng(int(w * 10))
    for _ in range(50):
        p = rng.uniform(-2, 2, 2)
        d = rng.normal(size=2)
        d /= np.linalg.norm(d)
        pref = rng.uniform(-1.5, 1.5, 2)
        lines = np.array([[p[0], p[1], d[0], d[1]]])
        out = np.zeros(2)
        if not linear_program1(lines, 0, 2.5, pref[0], pref[1], False, w, out):
            continue
        pd = p @ d
        disc = math.sqrt(pd * pd + 2.5 ** 2 - p @ p)
        ts = np.linspace(-pd - disc, -pd + disc, 20001)
        vs = p[None] + ts[:, None] * d[None]
        j = ((vs - pref) ** 2).sum(1) + w * np.abs((vs ** 2).sum(1) - pref @ pref)
        got = ((out - pref) ** 2).sum() + w * abs(out @ out - pref @ pref)
        assert got <= j.min() + 1e-6
        assert abs(det(d[0], d[1], p[0] - out[0], p[1] - out[1])) < 1e-9  # on the line


def test_static_obstacle_is_never_entered():
    from shapely.geometry import box

    obstacles = polygon_obstacles([box(1.0, -1.0, 3.0, 1.0)])
    r = 0.25
    for start_y, goal_y in ((0.0, 0.0), (0.4, 1.5), (-0.9, -1.5)):
        p, v = np.array([-2.0, start_y]), np.zeros(2)
        for _ in range(150):
            pref = np.array([6.0, goal_y]) - p
            pref = 1.2 * pref / np.linalg.norm(pref)
            v = orca_velocity(p, v, pref, [], obstacles=obstacles)
            p = p + v * DT
            gap = math.hypot(max(1.0 - p[0], 0, p[0] - 3.0), max(-1.0 - p[1], 0, p[1] - 1.0))
            assert gap >= r - 1e-6
        # With the goal beyond a corner it slides round the block; straight behind the block's
        # middle is ORCA's local minimum (why agents route through the roadmap).
        assert p[0] > 3.0 if goal_y else p[0] < 1.0
