"""``letsdrive bench``: speed figures for BENCHMARKS.md.

- ``bench porca --agents N``: microseconds per PORCA crowd step (N pedestrians and the car's
  discs on cross-10, after warm-up; the median of repeated timed blocks) and the crowd's mean
  speed after them.
- ``bench drive --peds N --mirror sumo|none``: simulated seconds per wall second of NH-PORCA
  drives (planner, crowd, collisions and the SUMO mirror all included).
- ``bench planner --planner decoupled-pomdp|joint-pomdp --scenarios K --motion goal|porca``:
  decisions per second, trials per decision, p95 decision wall time, nodes, depths and the
  decision's time split (model, bounds, tree; history images and nets for the LeTS-Drive
  planners) of a POMDP planner at its default 0.3 s budget, on a 15 s drive among 20
  pedestrians.
- ``bench hybrid-astar``: Hybrid A* time for every start/goal pair of every shipped map.
- ``bench despot --problem P --time T --episodes N``: DESPOT on RockSample / Tag with the
  authors' settings (K 500, D 90, gamma 0.95, xi 0.95, lambda per problem): mean discounted
  return +- standard error (sqrt(population variance / N), as the authors' tool), trials per
  step, decision wall time.  With ``--out FILE`` every episode is a JSON line and a rerun
  resumes.
- ``bench raster``: microseconds per 9 x 32 x 32 history image, one at a time and batched,
  on the histories of a recorded drive (cross-10, 30 pedestrians, the Hybrid A* path), and
  the largest difference from the OpenCV 1024-pixel pyramid reference.
- ``bench env --mirror sumo|none``: env steps (decisions) per second of
  ``letsdrive/Map-v0`` with random joint actions and history-image observations.
- ``bench memory --drives N``: resident memory of one process driving N NH-PORCA drives
  (SUMO mirror on, a new SUMO each), sampled every 100 drives.
- ``bench nets --arch NAME``: multiply-adds per image and milliseconds per batch of 20 images
  (a search expansion's new nodes) of a network on one thread, in ONNX Runtime (what the
  planners run) and in torch, the median of repeats.
"""
from __future__ import annotations

import json
import os
import sys
import time
from dataclasses import replace

import numpy as np

from sumo_scenarios.errors import ArgumentParser, UserError


def bench_porca(agents: int, steps: int = 200, repeats: int = 7, map_name: str = "cross-10",
                vs_rvo2: bool = False) -> dict:
    from sumo_scenarios import load_scenario

    from .physics.collision import car_discs
    from .physics.porca import crowd_step
    from .physics.vehicle import VehicleParams
    from .sim.crowd import Crowd, CrowdConfig

    sc = load_scenario(map_name)
    veh = VehicleParams()
    x, y, yaw = sc.ego_starts[0]
    offsets, radii = veh.discs()
    disc_pos, disc_vel, _ = car_discs(x, y, yaw, 1.0, offsets, radii)
    crowd = Crowd(sc, np.random.default_rng(0), CrowdConfig(n_peds=agents), keep_clear=disc_pos)
    for _ in range(20):  # warm-up: compile and let the crowd start walking
        crowd.step(0.1, disc_pos, disc_vel, radii)
    args = (crowd.pos, crowd.vel, crowd.pref, crowd.patience, agents, disc_pos, disc_vel, radii,
            sc.obstacles, crowd.cfg, 0.1)
    snapshot = [a.copy() if isinstance(a, np.ndarray) else a for a in args]
    times = []
    for _ in range(repeats):
        run = [a.copy() if isinstance(a, np.ndarray) else a for a in snapshot]
        t0 = time.perf_counter()
        for _ in range(steps):
            crowd_step(*run)
        times.append((time.perf_counter() - t0) / steps)
    # What the timed steps did: the crowd's mean walking speed after them (m/s).
    speed = float(np.mean(np.hypot(*run[1].T)))
    out = {"agents": agents, "us_per_step": float(np.median(times) * 1e6), "map": map_name, "steps": steps,
           "mean_speed": speed}
    if vs_rvo2:
        out["rvo2_us_per_step"] = _rvo2_step_us(snapshot, sc, crowd.params, steps, repeats)
        out["ratio_to_rvo2"] = out["us_per_step"] / out["rvo2_us_per_step"]
    return out


def _rvo2_step_us(snapshot, sc, porca, steps: int, repeats: int) -> float:
    """RVO2's own C++ step (the ``pyrvo`` wheel) on the same crowd: the pedestrians with their
    preferred velocities, the car's discs as agents that do not move, the same buildings and
    neighbour settings; median microseconds of ``do_step`` alone."""
    try:
        import pyrvo
    except ImportError:
        raise UserError("--vs-rvo2 needs RVO2's Python wheel: pip install pyrvo") from None
    pos, vel, pref, _, n, disc_pos, _, radii = snapshot[:8]
    times = []
    for _ in range(repeats):
        sim = pyrvo.RVOSimulator()
        sim.set_time_step(0.1)
        sim.set_agent_defaults(porca.neighbor_dist, porca.max_neighbors, porca.time_horizon, porca.time_horizon_obst,
                               porca.radius, porca.max_speed)
        for i in range(n):
            a = sim.add_agent(tuple(map(float, pos[i])))
            sim.set_agent_velocity(a, tuple(map(float, vel[i])))
        for p, r in zip(disc_pos, radii):
            a = sim.add_agent(tuple(map(float, p)))
            sim.set_agent_radius(a, float(r))
            sim.set_agent_max_speed(a, 0.0)
        for poly in sc.buildings:
            sim.add_obstacle([tuple(map(float, v)) for v in np.asarray(poly.exterior.coords)[:-1]])
        sim.process_obstacles()
        total = 0.0
        for _ in range(steps):
            for i in range(n):
                sim.set_agent_pref_velocity(i, tuple(map(float, pref[i])))
            t0 = time.perf_counter()
            sim.do_step()
            total += time.perf_counter() - t0
        times.append(total / steps)
    return float(np.median(times) * 1e6)


def bench_drive(peds: int, mirror: str, drives: int = 3, map_name: str = "cross-10") -> dict:
    from .sim.crowd import CrowdConfig
    from .sim.drive import DriveConfig, run_drive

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


def _rss_mb() -> float:
    """This process's resident memory now (MB), from /proc (Linux)."""
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE") / 1e6


def bench_memory(drives: int, every: int = 100, map_names: tuple[str, ...] = ("cross-10", "t-12", "y-12")) -> dict:
    """Resident memory of one process that drives ``drives`` NH-PORCA drives one after the
    other, SUMO mirror on (a new SUMO each), sampled every ``every`` drives."""
    from .sim.drive import DriveConfig, run_drive

    samples = [(0, _rss_mb())]
    for seed in range(drives):
        run_drive(DriveConfig(map=map_names[seed % len(map_names)], seed=seed, max_time=30.0))
        if (seed + 1) % every == 0 or seed + 1 == drives:
            samples.append((seed + 1, _rss_mb()))
    after_first = samples[1][1]
    return {"drives": drives, "rss_mb": samples, "growth_mb_after_first_block": samples[-1][1] - after_first,
            "maps": list(map_names)}


def bench_planner(planner: str, scenarios: int, motion: str, seconds: float = 15.0, peds: int = 20,
                  map_name: str = "cross-10", checkpoint: str | None = None, search: str | None = None,
                  settings: str | None = None) -> dict:
    """``settings``: more planner options, as ``--set NAME=VALUE,...``."""
    from .planners import make_planner, planner_options, with_settings
    from .sim.crowd import CrowdConfig
    from .sim.drive import DriveConfig, run_drive

    lazy = {} if search is None else {"lazy": search == "lazy"}
    options = {"scenarios": scenarios, "motion_model": motion, **lazy, **planner_options(planner, checkpoint=checkpoint)}
    inner = make_planner(planner, **with_settings(options, settings))
    stats: list[dict] = []
    walls: list[float] = []
    act = inner.act

    def recording_act(obs):
        t0 = time.perf_counter()
        command = act(obs)
        walls.append(time.perf_counter() - t0)
        stats.append(inner.stats())
        return command

    inner.act = recording_act
    run_drive(DriveConfig(map=map_name, seed=0, mirror="none", max_time=seconds, crowd=CrowdConfig(n_peds=peds)), inner)
    w = np.asarray(walls[1:])  # the first decision also loads compiled code

    def mean(key: str) -> float:
        return float(np.mean([s[key] for s in stats[1:]]))

    # Per decision: the search's nodes and depths, and its wall time split into the model's
    # steps, the new nodes' bounds (rollouts, or history images and nets) and the tree's own work.
    split = ["nodes", "mean_depth", "max_depth", "model_s", "bounds_s", "tree_s"]
    split += [k for k in ("raster_s", "nets_s") if k in stats[-1]]
    return {"planner": planner, "scenarios": scenarios, "motion_model": motion, "peds": peds,
            "search": "lazy" if inner.config.search.lazy else "eager", "decisions": len(w),
            "decisions_per_s": float(1.0 / w.mean()), "trials_per_decision": mean("trials"),
            "decision_wall_p95_s": float(np.percentile(w, 95)), "decision_wall_mean_s": float(w.mean()),
            **{k: mean(k) for k in split}}


def bench_hybrid_astar() -> dict:
    from sumo_scenarios import load_scenario, map_sets

    from .driving.hybrid_astar import plan_path

    times = []
    for name in [m for names in map_sets().values() for m in names]:
        sc = load_scenario(name)
        plan_path(sc, sc.ego_starts[0], sc.ego_goals[1])  # warm-up
        for a in range(len(sc.ego_starts)):
            for b in range(len(sc.ego_goals)):
                if a != b:
                    t0 = time.perf_counter()
                    plan_path(sc, sc.ego_starts[a], sc.ego_goals[b])
                    times.append(time.perf_counter() - t0)
    t = np.asarray(times) * 1e3
    return {"paths": len(t), "ms_median": float(np.median(t)), "ms_p95": float(np.percentile(t, 95)), "ms_max": float(t.max())}


def bench_drive_distance() -> dict:
    """Solving the forward drive distance for every goal of every shipped map (once per map
    and goal in a drive), against one Hybrid A* search from each start to those goals."""
    import math

    from sumo_scenarios import load_scenario, map_sets

    from .driving.drive_distance import drive_distance_field
    from .driving.hybrid_astar import plan_path
    from .driving.params import ModelParams
    from .physics.vehicle import VehicleParams

    veh, p = VehicleParams(), ModelParams()
    box = (p.front, p.rear, p.half_width)
    solve, astar = [], []
    for i, name in enumerate(m for names in map_sets().values() for m in names):
        sc = load_scenario(name)
        for g, goal in enumerate(sc.ego_goals):
            if i == 0 and g == 0:  # warm-up: compiled code
                drive_distance_field(sc.grid, goal, 0.0, p.goal_tolerance, veh.wheelbase, veh.max_steer, box)
            t0 = time.perf_counter()
            drive_distance_field(sc.grid, goal, math.atan2(goal[1], goal[0]), p.goal_tolerance, veh.wheelbase,
                                 veh.max_steer, box)
            solve.append(time.perf_counter() - t0)
            start = sc.ego_starts[(g + 1) % len(sc.ego_starts)]
            t0 = time.perf_counter()
            plan_path(sc, start, goal, veh)
            astar.append(time.perf_counter() - t0)
    s, a = np.asarray(solve) * 1e3, np.asarray(astar) * 1e3
    return {"fields": len(s), "ms_median": float(np.median(s)), "ms_max": float(s.max()),
            "hybrid_astar_ms_median": float(np.median(a)), "ratio_to_hybrid_astar": float(np.median(s) / np.median(a))}


def _despot_episode(job: tuple) -> dict:
    problem, budget, seed, trials = job
    from .despot import DespotConfig
    from .despot.episode import run_episode
    from .despot.problems import PRUNING

    config = DespotConfig(time=budget, trials=trials, pruning=PRUNING[problem])
    r = run_episode(_model(problem), config, seed)
    return {"problem": problem, "time": budget, "trials_budget": trials, "seed": seed,
            "return": r.discounted_return, "undiscounted_return": r.undiscounted_return, "steps": r.steps,
            "trials_per_step": r.trials_per_step, "decision_wall_s": r.decision_wall_s}


_MODELS: dict = {}


def _model(problem: str):
    from .despot.problems import PROBLEMS

    if problem not in _MODELS:  # the MDP bounds are computed once per process
        _MODELS[problem] = PROBLEMS[problem]()
    return _MODELS[problem]


def bench_despot(problem: str, budget: float, episodes: int, workers: int = 1, out: str | None = None,
                 trials: int | None = None, progress: bool = False) -> dict:
    import multiprocessing as mp

    from tqdm import tqdm

    from .runs.records import EpisodeStore

    def key(row):
        return (row["problem"], row["time"], row.get("trials_budget"), row["seed"])

    store = EpisodeStore(out, key=key) if out else None
    done = store.load() if store else {}
    rows = [done[(problem, budget, trials, s)] for s in range(episodes) if (problem, budget, trials, s) in done]
    todo = [(problem, budget, s, trials) for s in range(episodes) if (problem, budget, trials, s) not in done]
    pool = mp.get_context("spawn").Pool(workers) if workers > 1 else None
    results = pool.imap_unordered(_despot_episode, todo) if pool else map(_despot_episode, todo)
    try:
        for row in tqdm(results, total=len(todo), disable=not progress, file=sys.stderr):
            rows.append(row)
            if store:
                store.append(row)
    finally:
        if pool:
            pool.terminate()
    ret = np.array([r["return"] for r in rows])
    return {"problem": problem, "time": budget, "trials_budget": trials, "episodes": len(rows),
            "return_mean": float(ret.mean()), "return_se": float(ret.std() / np.sqrt(len(ret))),
            "trials_per_step": float(np.mean([r["trials_per_step"] for r in rows])),
            "decision_wall_s": float(np.mean([r["decision_wall_s"] for r in rows])),
            "steps_mean": float(np.mean([r["steps"] for r in rows]))}


def bench_raster(repeats: int = 5, batch: int = 64, map_name: str = "cross-10", anchor: str = "world") -> dict:
    """Microseconds per image of a drive's histories; world-anchored images are also checked
    against the paper's construction (the reference draws no other anchor)."""
    from sumo_scenarios import load_scenario

    from .driving.intended_path import IntendedPath
    from .features.raster import HistoryLayout, HistoryRaster, history_window
    from .sim.drive import DriveConfig, run_drive

    sc = load_scenario(map_name)
    drive = run_drive(DriveConfig(map=map_name, seed=0, mirror="none", max_time=30.0, record=True))
    frames = drive.frames[2::3]  # one per decision
    cars, peds = np.stack([f.car for f in frames]), np.stack([f.ped_pos for f in frames])
    raster = HistoryRaster(sc, HistoryLayout() if anchor == "world" else HistoryLayout.ego())
    intended = IntendedPath(sc, raster.vehicle, sc.ego_goals[drive.goal_arm])
    inputs, along = [], []  # along: (path, index) of each decision, for the batch
    for k in range(len(frames)):
        intended.update(cars[k])
        inputs.append((*history_window(cars, peds, k, raster.layout.frames), intended.remaining().copy()))
        along.append((intended.path, intended.index))
    out = raster.image(*inputs[0])  # compile
    single = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        for c, p, path in inputs:
            raster.image(c, p, path, out=out)
        single.append((time.perf_counter() - t0) / len(inputs))
    same = [k for k in range(len(inputs)) if along[k][0] is intended.path]  # decisions on the final path
    pick = [same[k % len(same)] for k in range(batch)]
    c_b, p_b = np.stack([inputs[k][0] for k in pick]), np.stack([inputs[k][1] for k in pick])
    path, starts = intended.path[:, :2], np.array([along[k][1] for k in pick], np.int64)
    raster.images(c_b, p_b, path, starts)
    batched = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        raster.images(c_b, p_b, path, starts)
        batched.append((time.perf_counter() - t0) / batch)
    ref_us = err = None
    if anchor == "world":
        t0 = time.perf_counter()
        refs = [raster.reference(*x) for x in inputs[::10]]
        ref_us = (time.perf_counter() - t0) / len(refs) * 1e6
        err = max(float(np.abs(raster.image(*x) - ref).max()) for x, ref in zip(inputs[::10], refs))
    return {"anchor": anchor, "us_per_image": float(np.median(single) * 1e6),
            "us_per_image_batched": float(np.median(batched) * 1e6), "us_per_reference_image": ref_us,
            "images": len(inputs), "batch": batch, "max_abs_error_vs_reference": err,
            "shape": list(out.shape), "map": map_name, "peds": int(peds.shape[1])}


def bench_env(mirror: str, steps: int = 600, map_name: str = "cross-10") -> dict:
    import gymnasium as gym

    env = gym.make("letsdrive/Map-v0", map=map_name, config={"mirror": mirror})
    env.action_space.seed(0)
    env.reset(seed=0)
    env.step(env.action_space.sample())  # compile
    done, episodes = 0, 1
    t0 = time.perf_counter()
    env.reset(seed=1)
    while done < steps:
        _, _, term, trunc, _ = env.step(env.action_space.sample())
        done += 1
        if term or trunc:
            env.reset()
            episodes += 1
    wall = time.perf_counter() - t0
    env.close()
    return {"mirror": mirror, "steps": done, "episodes": episodes, "steps_per_s": done / wall,
            "sim_seconds_per_s": done * 0.3 / wall, "observation": "HistoryImage", "map": map_name}


def bench_nets(arch: str, batch: int = 20, repeats: int = 30) -> dict:
    import torch

    from .nets.architectures import IN_CHANNELS, count_macs, make_net
    from .nets.checkpoint import export_onnx
    from .nets.heads import SPEED_SCALE
    from .nets.runtime import NetRunner

    torch.set_num_threads(1)  # a planner process serves its nets on its own core
    net = make_net(arch).eval()
    images, speed = torch.rand(batch, IN_CHANNELS, 32, 32), torch.rand(batch) * SPEED_SCALE
    runner = NetRunner(export_onnx(net))  # what the planners run: ONNX Runtime on one thread

    def median_ms(call) -> float:
        times = []
        for k in range(repeats + 3):  # three warm-up calls
            t0 = time.perf_counter()
            call()
            if k >= 3:
                times.append(time.perf_counter() - t0)
        return float(np.median(times) * 1e3) * 20 / batch

    with torch.inference_mode():
        torch_ms = median_ms(lambda: net(images, speed))
    return {"arch": arch, "macs": count_macs(net), "ms_per_batch20": median_ms(lambda: runner(images.numpy(), speed.numpy())),
            "torch_ms_per_batch20": torch_ms, "batch": batch, "threads": 1, "runtime": "onnxruntime",
            "parameters": sum(p.numel() for p in net.parameters())}


def main(argv: list[str]) -> int:
    p = ArgumentParser(prog="letsdrive bench", description="Speed benchmarks (results go to BENCHMARKS.md).")
    sub = p.add_subparsers(dest="what", required=True)
    a = sub.add_parser("porca", help="PORCA crowd step, microseconds per step")
    a.add_argument("--agents", type=int, default=20, help="pedestrians in the crowd")
    a.add_argument("--steps", type=int, default=200, help="steps per timed block (7 blocks)")
    a.add_argument("--vs-rvo2", action="store_true",
                   help="time RVO2's own C++ step (pip install pyrvo) on the same crowd in the same run")
    a.add_argument("--json", action="store_true", help="print the result as one JSON line")
    d = sub.add_parser("drive", help="simulated seconds per wall second of NH-PORCA drives")
    d.add_argument("--peds", type=int, default=40, help="pedestrians on the map")
    d.add_argument("--mirror", default="sumo", choices=("sumo", "none"), help="mirror the drive into SUMO, or not")
    d.add_argument("--drives", type=int, default=3, help="60 s drives to time")
    d.add_argument("--json", action="store_true", help="print the result as one JSON line")
    pl = sub.add_parser("planner", help="POMDP planner decision speed")
    pl.add_argument("--planner", default="decoupled-pomdp", choices=("decoupled-pomdp", "joint-pomdp", "lets-drive"),
                    help="the search planner")
    pl.add_argument("--checkpoint", default=None, metavar="DIR", help="lets-drive: the networks (default: the shipped ones)")
    pl.add_argument("--scenarios", type=int, default=20, help="K, the scenarios of each search")
    pl.add_argument("--motion", default="porca", choices=("goal", "porca"), help="how pedestrians move in the tree")
    pl.add_argument("--seconds", type=float, default=15.0, help="simulated seconds of the timed drive")
    pl.add_argument("--search", default=None, choices=("lazy", "eager"),
                    help="bound new nodes lazily or all at expansion (default: the planner's own)")
    pl.add_argument("--set", default=None, metavar="NAME=VALUE,...", dest="settings",
                    help="more planner options, as for letsdrive drive")
    pl.add_argument("--json", action="store_true", help="print the result as one JSON line")
    ha = sub.add_parser("hybrid-astar", help="Hybrid A* planning time over all shipped maps")
    ha.add_argument("--json", action="store_true", help="print the result as one JSON line")
    dd = sub.add_parser("drive-distance", help="solving the forward drive distance per map and goal")
    dd.add_argument("--json", action="store_true", help="print the result as one JSON line")
    x = sub.add_parser("despot", help="DESPOT on the classic benchmarks (return, trials per step)")
    x.add_argument("--problem", required=True, choices=("rocksample-7-8", "rocksample-11-11", "tag", "tiger"), help="the benchmark problem")
    x.add_argument("--time", type=float, default=1.0, help="CPU seconds of search per step")
    x.add_argument("--trials", type=int, default=None, help="a trial budget instead of --time")
    x.add_argument("--episodes", type=int, default=20, help="episodes, seeds 0 .. N-1")
    x.add_argument("--workers", type=int, default=1, help="worker processes")
    x.add_argument("--out", default=None, help="JSON-lines log of episodes; a rerun resumes from it")
    x.add_argument("--json", action="store_true", help="print the result as one JSON line")
    r = sub.add_parser("raster", help="history images, microseconds per image")
    r.add_argument("--anchor", default="world", choices=("world", "ego"),
                   help="the window held by the map (the RSS paper's) or by the car")
    r.add_argument("--json", action="store_true", help="print the result as one JSON line")
    e = sub.add_parser("env", help="gymnasium env steps per second")
    e.add_argument("--mirror", default="sumo", choices=("sumo", "none"), help="mirror the env into SUMO, or not")
    e.add_argument("--steps", type=int, default=600, help="env steps to time")
    e.add_argument("--json", action="store_true", help="print the result as one JSON line")
    mm = sub.add_parser("memory", help="resident memory over many drives in one process (SUMO mirror on)")
    mm.add_argument("--drives", type=int, default=1000, help="NH-PORCA drives of up to 30 s, one after the other")
    mm.add_argument("--every", type=int, default=100, help="drives between memory samples")
    mm.add_argument("--json", action="store_true", help="print the result as one JSON line")
    nt = sub.add_parser("nets", help="network cost: multiply-adds and ms per batch of 20 images, one thread")
    nt.add_argument("--arch", default="tiny", help="architecture name (letsdrive_plugin.nets.architectures.ARCHS)")
    nt.add_argument("--json", action="store_true", help="print the result as one JSON line")
    args = p.parse_args(argv)
    if args.what == "memory":
        if args.drives < 1 or args.every < 1:
            p.error("--drives and --every must be >= 1")
        out = bench_memory(args.drives, args.every)
        text = (f"{args.drives} drives: RSS {out['rss_mb'][1][1]:.0f} MB after the first {args.every}, "
                f"{out['rss_mb'][-1][1]:.0f} MB at the end")
    elif args.what == "nets":
        from .nets.architectures import ARCHS

        if args.arch not in ARCHS:
            p.error(f"--arch {args.arch!r}: choose from {', '.join(ARCHS)}")
        out = bench_nets(args.arch)
        text = f"{args.arch}: {out['macs'] / 1e6:.1f} M multiply-adds per image, {out['ms_per_batch20']:.1f} ms per 20"
    elif args.what == "raster":
        out = bench_raster(anchor=args.anchor)
        text = (f"{args.anchor}-anchored history image {out['shape']}: {out['us_per_image']:.1f} us each, "
                f"{out['us_per_image_batched']:.1f} us batched")
        if out["max_abs_error_vs_reference"] is not None:
            text += f"; max difference from the pyramid reference {out['max_abs_error_vs_reference']:.1e}"
    elif args.what == "env":
        if args.steps < 1:
            p.error("--steps must be >= 1")
        out = bench_env(args.mirror, args.steps)
        text = f"env, mirror={args.mirror}: {out['steps_per_s']:.0f} steps/s ({out['sim_seconds_per_s']:.0f}x real time)"
    elif args.what == "planner":
        if args.scenarios < 1 or args.seconds <= 0:
            p.error("--scenarios must be >= 1 and --seconds > 0")
        out = bench_planner(args.planner, args.scenarios, args.motion, args.seconds, checkpoint=args.checkpoint,
                            search=args.search, settings=args.settings)
        text = (f"{args.planner} K={args.scenarios} {args.motion}: {out['decisions_per_s']:.1f} decisions/s, "
                f"{out['trials_per_decision']:.0f} trials/decision, p95 {out['decision_wall_p95_s']:.3f} s")
    elif args.what == "hybrid-astar":
        out = bench_hybrid_astar()
        text = f"Hybrid A*: {out['paths']} paths, median {out['ms_median']:.1f} ms, max {out['ms_max']:.1f} ms"
    elif args.what == "drive-distance":
        out = bench_drive_distance()
        text = (f"drive distance: {out['fields']} map goals, median {out['ms_median']:.0f} ms, max {out['ms_max']:.0f} ms "
                f"({out['ratio_to_hybrid_astar']:.1f}x a Hybrid A* search, {out['hybrid_astar_ms_median']:.0f} ms)")
    elif args.what == "despot":
        if args.time <= 0 or args.episodes < 1 or args.workers < 1 or (args.trials is not None and args.trials < 1):
            p.error("--time must be > 0, --episodes, --workers and --trials >= 1")
        out = bench_despot(args.problem, args.time, args.episodes, args.workers, args.out, args.trials,
                           progress=not args.json)
        text = (f"{args.problem} at {args.time} s/step: return {out['return_mean']:.2f} ± {out['return_se']:.2f} "
                f"over {out['episodes']} episodes, {out['trials_per_step']:.0f} trials/step")
    elif args.what == "porca":
        if not 1 <= args.agents <= 2000 or args.steps < 1:
            p.error("--agents must be in [1, 2000] and --steps >= 1")
        out = bench_porca(args.agents, args.steps, vs_rvo2=args.vs_rvo2)
        text = f"PORCA step, {args.agents} agents: {out['us_per_step']:.1f} us"
        if args.vs_rvo2:
            text += f"; RVO2's C++ {out['rvo2_us_per_step']:.1f} us ({out['ratio_to_rvo2']:.2f}x)"
    else:
        if not 0 <= args.peds <= 2000 or args.drives < 1:
            p.error("--peds must be in [0, 2000] and --drives >= 1")
        out = bench_drive(args.peds, args.mirror, args.drives)
        text = f"drive, {args.peds} pedestrians, mirror={args.mirror}: {out['realtime_factor']:.0f}x real time"
    print(json.dumps(out) if args.json else text)
    return 0
