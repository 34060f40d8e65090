"""``letsdrive collect`` (the expert on the training maps, sparse samples to disk, resumable)
and ``letsdrive train`` (the networks on such a dataset, resumable)."""
from __future__ import annotations

import json
import sys
from pathlib import Path

from sumo_scenarios import UserError
from sumo_scenarios.errors import ArgumentParser


def main(argv: list[str]) -> int:
    from letsdrive_plugin.runs.options import add_batch_arguments, batch_jobs

    p = ArgumentParser(prog="letsdrive collect", description="Collect expert demonstrations (H, I, steer, accel, value).")
    add_batch_arguments(p)
    p.add_argument("--planner", default="decoupled-pomdp",
                   help="whose drives to record: the expert (default) or any planner, e.g. lets-drive's own drives")
    p.add_argument("--samples", type=int, default=20, help="samples kept per drive (the authors' 20)")
    p.add_argument("--gamma", type=float, default=0.95, help="discount of the value_discounted label")
    p.add_argument("--out", required=True, help="dataset folder (manifest.json, episodes.jsonl, shards/)")
    args = p.parse_args(argv)
    if args.samples < 1 or not 0 < args.gamma <= 1:
        raise UserError("--samples must be >= 1 and --gamma in (0, 1]")
    jobs = batch_jobs(args, [args.planner], str(Path(args.out)))
    if any(dict(job.planner_config).get("reverse") for job in jobs):
        # A sample's labels are one forward steering and acceleration; a manoeuvre's commands are not.
        raise UserError("letsdrive collect records the planners' forward actions: drop reverse=true from --set")
    from letsdrive_plugin.runs.options import make_executor

    from .collect import collection_rate, run_collection

    rows = run_collection(jobs, Path(args.out), args.samples, args.gamma, args.workers, make_executor(args),
                          progress=not args.no_progress)
    if rows:
        print(json.dumps(collection_rate(rows)))
    print(f"{len(rows)}/{len(jobs)} drives in {args.out}/episodes.jsonl", file=sys.stderr)
    return 0 if len(rows) == len(jobs) else 1


def train_main(argv: list[str]) -> int:
    from .train import main_args, run

    p = ArgumentParser(prog="letsdrive train", description="Train the policy and value networks on an expert dataset.")
    main_args(p)
    return run(p.parse_args(argv))
