"""``letsdrive collect``: the expert on the training maps, sparse samples to disk, resumable."""
from __future__ import annotations

import json
import sys
from pathlib import Path

from sumo_scenarios import UserError, load_scenario, resolve_maps
from sumo_scenarios.errors import ArgumentParser


def main(argv: list[str]) -> int:
    p = ArgumentParser(prog="letsdrive collect", description="Collect expert demonstrations (H, I, steer, accel, value).")
    p.add_argument("--maps", default="train", help="train, test, all, or comma-separated map names / JSON paths")
    p.add_argument("--planner", default="decoupled-pomdp", help="the expert (a planner name)")
    p.add_argument("--episodes", type=int, default=12, help="drives, cycling over the maps")
    p.add_argument("--seed", type=int, default=0, help="seed of the first drive; drive i uses seed + i")
    p.add_argument("--workers", type=int, default=1, help="worker processes (one SUMO each)")
    p.add_argument("--samples", type=int, default=20, help="samples kept per drive (the authors' 20)")
    p.add_argument("--gamma", type=float, default=0.95, help="discount of the value_discounted label")
    p.add_argument("--trials", type=int, default=None, help="search planners: trials per decision (reproducible)")
    p.add_argument("--peds", type=int, default=30, help="pedestrians per map")
    p.add_argument("--max-time", type=float, default=120.0, help="seconds before a timeout")
    p.add_argument("--mirror", default="sumo", choices=("sumo", "none"))
    p.add_argument("--out", required=True, help="dataset folder (manifest.json, episodes.jsonl, shards/)")
    p.add_argument("--no-progress", action="store_true")
    args = p.parse_args(argv)
    if args.episodes < 1 or args.workers < 1 or args.seed < 0 or args.samples < 1 or not 0 < args.gamma <= 1:
        raise UserError("--episodes, --workers and --samples must be >= 1, --seed >= 0, --gamma in (0, 1]")
    if not 0 <= args.peds <= 2000 or args.max_time <= 0:
        raise UserError("--peds must be in [0, 2000] and --max-time > 0")
    from letsdrive_plugin.planners import PLANNERS, SEARCH_PLANNERS

    if args.planner not in PLANNERS:
        raise UserError(f"unknown planner {args.planner!r}; known planners: {', '.join(PLANNERS)}")
    config = {}
    if args.trials is not None:
        if args.planner not in SEARCH_PLANNERS or args.trials < 1:
            raise UserError(f"--trials must be >= 1 and applies to {', '.join(SEARCH_PLANNERS)}")
        config = {args.planner: {"trials": args.trials}}
    maps = resolve_maps(args.maps)
    for spec in maps:  # a bad map fails before any drive
        load_scenario(spec)
    from letsdrive_plugin.batch import make_jobs

    from .collect import collection_rate, run_collection

    jobs = make_jobs(maps, [args.planner], args.episodes, args.seed, config, mirror=args.mirror, n_peds=args.peds,
                     max_time=args.max_time, output_dir=str(Path(args.out)))
    rows = run_collection(jobs, Path(args.out), args.samples, args.gamma, args.workers, progress=not args.no_progress)
    if rows:
        print(json.dumps(collection_rate(rows)))
    print(f"{len(rows)}/{len(jobs)} drives in {args.out}/episodes.jsonl", file=sys.stderr)
    return 0 if len(rows) == len(jobs) else 1
