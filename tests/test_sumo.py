"""The libsumo mirror against a real SUMO process."""
import math

import numpy as np
import pytest

from letsdrive_plugin.sim.sumo_bridge import (
    SimulationRunning,
    SumoMirror,
    front_bumper,
    navigational_angle,
)
from sumo_scenarios import load_scenario, map_sets


def test_navigational_angle_conversion():
    assert navigational_angle(0.0) == 90.0  # east
    assert navigational_angle(math.pi / 2) == 0.0  # north
    assert navigational_angle(math.pi) == 270.0
    assert navigational_angle(-math.pi / 2) == 180.0


@pytest.mark.parametrize("name", [m for names in map_sets().values() for m in names])
def test_every_map_loads_in_sumo_and_poses_read_back_within_1cm(name):
    sc = load_scenario(name)
    rng = np.random.default_rng(7)
    with SumoMirror(sc.sumocfg, 30, seed=1, front=3.6, rear=0.8, width=1.9) as sim:
        for _ in range(20):
            x, y = rng.uniform(-15, 15, 2)
            yaw = rng.uniform(-math.pi, math.pi)
            peds = rng.uniform(-sc.half + 0.5, sc.half - 0.5, (30, 2))
            sim.push(x, y, yaw, peds)
            (fx, fy, angle), ped_back = sim.read_back()
            ex, ey = front_bumper(x, y, yaw, 3.6)
            assert math.hypot(fx - ex, fy - ey) < 0.01
            assert (angle - navigational_angle(yaw) + 180) % 360 - 180 == pytest.approx(0.0, abs=1e-6)
            assert np.max(np.hypot(*(np.asarray(ped_back) - peds).T)) < 0.01


def test_a_second_libsumo_simulation_is_refused_and_auto_runs_it_over_traci():
    sc = load_scenario("cross-10")
    with SumoMirror(sc.sumocfg, 2, seed=0, front=3.6, rear=0.8, width=1.9) as first:
        assert first.backend == "libsumo"
        with pytest.raises(SimulationRunning, match="already running"):
            SumoMirror(sc.sumocfg, 1, seed=0, front=3.6, rear=0.8, width=1.9, backend="libsumo")
        with SumoMirror(sc.sumocfg, 2, seed=0, front=3.6, rear=0.8, width=1.9) as second:
            assert second.backend == "traci"
            peds = np.array([[1.0, 2.0], [-3.0, 0.5]])
            for sim in (first, second):
                sim.push(-10.0, -2.0, 0.3, peds)
            (a, pa), (b, pb) = first.read_back(), second.read_back()
            assert np.allclose(a, b, atol=1e-6) and np.allclose(pa, pb, atol=1e-6)
            assert first.time == second.time
    # Once closed, libsumo is free again.
    with SumoMirror(sc.sumocfg, 1, seed=0, front=3.6, rear=0.8, width=1.9) as again:
        assert again.backend == "libsumo"
