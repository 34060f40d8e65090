"""``letsdrive bench``: speed figures for BENCHMARKS.md.

- ``bench porca --agents N``: microseconds per PORCA crowd step (N pedestrians and the car's
  discs on cross-10, after warm-up; the median of repeated timed blocks).
- ``bench drive --peds N --mirror sumo|none``: simulated seconds per wall second of NH-PORCA
  drives (planner, crowd, collisions and the SUMO mirror all included).
"""
from __future__ import annotations

import json
import time
from dataclasses import replace

import numpy as np

from sumo_scenarios.errors import ArgumentParser


def bench_porca(agents: int, steps: int = 200, repeats: int = 7, map_name: str = "cross-10") -> dict:
    from sumo_scenarios import load_scenario

    from .collision import car_discs
    from .crowd import Crowd, CrowdConfig
    from .porca import crowd_step
    from .vehicle import VehicleParams

    sc = load_scenario(map_name)
    veh = VehicleParams()
    x, y, yaw = sc.ego_starts[0]
    offsets, radii = veh.discs()
    disc_pos, disc_vel, _ = car_discs(x, y, yaw, 1.0, offsets, radii)
    crowd = Crowd(sc, np.random.default_rng(0), CrowdConfig(n_peds=agents), keep_clear=disc_pos)
    for _ in range(20):  # warm-up: compile and let the crowd start walking
        crowd.step(0.1, disc_pos, disc_vel, radii)
    args = (crowd.pos, crowd.vel, crowd.pref, crowd.patience, agents, disc_pos, disc_vel, radii,
            *crowd.obstacles, crowd.cfg, 0.1)
    snapshot = [a.copy() if isinstance(a, np.ndarray) else a for a in args]
    times = []
    for _ in range(repeats):
        run = [a.copy() if isinstance(a, np.ndarray) else a for a in snapshot]
        t0 = time.perf_counter()
        for _ in range(steps):
            crowd_step(*run)
        times.append((time.perf_counter() - t0) / steps)
    return {"agents": agents, "us_per_step": float(np.median(times) * 1e6), "map": map_name, "steps": steps}


def bench_drive(peds: int, mirror: str, drives: int = 3, map_name: str = "cross-10") -> dict:
    from .crowd import CrowdConfig
    from .drive import DriveConfig, run_drive

    base = DriveConfig(map=map_name, mirror=mirror, max_time=60.0, crowd=CrowdConfig(n_peds=peds))
    run_drive(replace(base, max_time=1.0))  # warm-up (numba cache, SUMO libraries)
    sim = wall = 0.0
    for seed in range(drives):
        t0 = time.perf_counter()
        r = run_drive(replace(base, seed=seed))
        wall += time.perf_counter() - t0
        sim += r.time
    return {"peds": peds, "mirror": mirror, "map": map_name, "drives": drives,
            "sim_seconds": sim, "wall_seconds": wall, "realtime_factor": sim / wall}


def main(argv: list[str]) -> int:
    p = ArgumentParser(prog="letsdrive bench", description="Speed benchmarks (results go to BENCHMARKS.md).")
    sub = p.add_subparsers(dest="what", required=True)
    a = sub.add_parser("porca", help="PORCA crowd step, microseconds per step")
    a.add_argument("--agents", type=int, default=20)
    a.add_argument("--steps", type=int, default=200)
    a.add_argument("--json", action="store_true")
    d = sub.add_parser("drive", help="simulated seconds per wall second of NH-PORCA drives")
    d.add_argument("--peds", type=int, default=40)
    d.add_argument("--mirror", default="sumo", choices=("sumo", "none"))
    d.add_argument("--drives", type=int, default=3)
    d.add_argument("--json", action="store_true")
    args = p.parse_args(argv)
    if args.what == "porca":
        if not 1 <= args.agents <= 2000 or args.steps < 1:
            p.error("--agents must be in [1, 2000] and --steps >= 1")
        out = bench_porca(args.agents, args.steps)
        text = f"PORCA step, {args.agents} agents: {out['us_per_step']:.1f} us"
    else:
        if not 0 <= args.peds <= 2000 or args.drives < 1:
            p.error("--peds must be in [0, 2000] and --drives >= 1")
        out = bench_drive(args.peds, args.mirror, args.drives)
        text = f"drive, {args.peds} pedestrians, mirror={args.mirror}: {out['realtime_factor']:.0f}x real time"
    print(json.dumps(out) if args.json else text)
    return 0
