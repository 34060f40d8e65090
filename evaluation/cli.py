"""``letsdrive evaluate``: planners x map sets, resumable, with the paper's table."""
from __future__ import annotations

import sys
from pathlib import Path

from sumo_scenarios import UserError, resolve_maps
from sumo_scenarios.errors import ArgumentParser


def _trial_budgets(spec: str | None, planners: list[str]) -> dict[str, dict]:
    """``--trials`` as {planner: {"trials": n}} for the search planners among ``planners``."""
    from letsdrive_plugin.planners import SEARCH_PLANNERS

    if spec is None:
        return {}
    try:
        if "=" not in spec:
            n = int(spec)
            out = {p: {"trials": n} for p in planners if p in SEARCH_PLANNERS}
        else:
            out = {}
            for part in spec.split(","):
                name, value = part.split("=")
                if name.strip() not in SEARCH_PLANNERS:
                    raise UserError(f"--trials: {name.strip()} is not a search planner ({', '.join(SEARCH_PLANNERS)})")
                out[name.strip()] = {"trials": int(value)}
    except ValueError:
        raise UserError(f"--trials {spec!r}: use a number or NAME=N,NAME=N") from None
    if any(c["trials"] < 1 for c in out.values()):
        raise UserError("--trials must be >= 1")
    return out


def main(argv: list[str]) -> int:
    p = ArgumentParser(prog="letsdrive evaluate", description="Batch-evaluate planners over map sets.")
    p.add_argument("--maps", default="train", help="train, test, all, or comma-separated map names / JSON paths")
    p.add_argument("--planners", default="nh-porca", help="comma-separated planner names")
    p.add_argument("--episodes", type=int, default=12, help="drives per planner, cycling over the maps")
    p.add_argument("--seed", type=int, default=0, help="seed of the first drive; drive i uses seed + i")
    p.add_argument("--workers", type=int, default=1, help="worker processes (one SUMO each)")
    p.add_argument("--peds", type=int, default=30, help="pedestrians per map")
    p.add_argument("--max-time", type=float, default=120.0, help="seconds before a timeout")
    p.add_argument("--mirror", default="sumo", choices=("sumo", "none"))
    p.add_argument("--trials", default=None,
                   help="search planners' trials per decision: N for all, or NAME=N,NAME=N (reproducible rows)")
    p.add_argument("--out", required=True, help="output folder (episodes.jsonl, summary.md, summary.csv)")
    p.add_argument("--trajectories", action="store_true", help="also save every drive's frames to DIR/trajectories/*.npz")
    p.add_argument("--no-progress", action="store_true")
    args = p.parse_args(argv)
    if args.episodes < 1 or args.workers < 1 or args.seed < 0 or not 0 <= args.peds <= 2000 or args.max_time <= 0:
        raise UserError("--episodes and --workers must be >= 1, --seed >= 0, --peds in [0, 2000], --max-time > 0")
    from letsdrive_plugin.planners import PLANNERS

    planners = [s.strip() for s in args.planners.split(",") if s.strip()]
    for name in planners:
        if name not in PLANNERS:
            raise UserError(f"unknown planner {name!r}; known planners: {', '.join(PLANNERS)}")
    planner_configs = _trial_budgets(args.trials, planners)
    maps = resolve_maps(args.maps)
    from sumo_scenarios import load_scenario

    for spec in maps:  # build every network up front: a bad map fails before any drive
        load_scenario(spec)
    from letsdrive_plugin.batch import make_jobs

    from .runner import run_evaluation

    jobs = make_jobs(maps, planners, args.episodes, args.seed, planner_configs, mirror=args.mirror, n_peds=args.peds,
                     max_time=args.max_time,
                     output_dir=str(Path(args.out) / "trajectories") if args.trajectories else None)
    rows = run_evaluation(jobs, args.out, workers=args.workers, progress=not args.no_progress)
    print(f"{len(rows)}/{len(jobs)} drives in {args.out}/episodes.jsonl; table in {args.out}/summary.md", file=sys.stderr)
    return 0 if len(rows) == len(jobs) else 1
