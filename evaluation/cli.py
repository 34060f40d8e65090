"""``letsdrive evaluate``: planners x map sets, resumable, with the paper's table."""
from __future__ import annotations

import sys
from pathlib import Path

from sumo_scenarios.errors import ArgumentParser


def main(argv: list[str]) -> int:
    from letsdrive_plugin.runs.options import add_batch_arguments, batch_jobs

    p = ArgumentParser(prog="letsdrive evaluate", description="Batch-evaluate planners over map sets.")
    add_batch_arguments(p)
    p.add_argument("--planners", default="nh-porca", help="comma-separated planner names")
    p.add_argument("--out", required=True, help="output folder (episodes.jsonl, summary.md, summary.csv)")
    p.add_argument("--trajectories", action="store_true", help="also save every drive's frames to DIR/trajectories/*.npz")
    args = p.parse_args(argv)
    planners = [s.strip() for s in args.planners.split(",") if s.strip()]
    jobs = batch_jobs(args, planners, str(Path(args.out) / "trajectories") if args.trajectories else None)
    from .runner import run_evaluation

    rows = run_evaluation(jobs, args.out, workers=args.workers, progress=not args.no_progress)
    print(f"{len(rows)}/{len(jobs)} drives in {args.out}/episodes.jsonl; table in {args.out}/summary.md", file=sys.stderr)
    return 0 if len(rows) == len(jobs) else 1
