"""``letsdrive evaluate`` (planners x map sets, resumable, with the paper's table) and
``letsdrive render`` (an evaluated drive's animation from its saved trajectory, no re-driving)."""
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
    p.add_argument("--study", default=None, metavar="SUMOCFG",
                   help="evaluate in your own SUMO study (a .sumocfg, or an example: fokr, rilsa, grid) instead of our maps")
    p.add_argument("--vehicles", default=None, help="with --study: comma-separated vehicle ids to drive, one drive each")
    p.add_argument("--max-speed", type=float, default=1.5, help="with --study: the car's speed limit (m/s)")
    p.add_argument("--max-accel", type=float, default=1.5, help="with --study: the car's acceleration and braking (m/s^2)")
    p.add_argument("--size", type=float, default=40.0, help="with --study: side of the window the planner drives (m)")
    args = p.parse_args(argv)
    planners = [s.strip() for s in args.planners.split(",") if s.strip()]
    if args.study is not None or args.vehicles is not None:
        return _study_main(args, planners)
    jobs = batch_jobs(args, planners, str(Path(args.out) / "trajectories") if args.trajectories else None)
    from letsdrive_plugin.runs.options import make_executor

    from .runner import run_evaluation

    rows = run_evaluation(jobs, args.out, workers=args.workers, executor=make_executor(args),
                          progress=not args.no_progress)
    print(f"{len(rows)}/{len(jobs)} drives in {args.out}/episodes.jsonl; table in {args.out}/summary.md", file=sys.stderr)
    return 0 if len(rows) == len(jobs) else 1


def _study_main(args, planners: list[str]) -> int:
    from letsdrive_plugin.runs.options import make_executor, planner_configs
    from letsdrive_plugin.studies.attach import resolve_study
    from sumo_scenarios import UserError

    from .study import StudyJob, run_study_evaluation

    if args.study is None or not args.vehicles:
        raise UserError("--study and --vehicles go together: the study's .sumocfg and the vehicle ids to drive")
    if args.workers < 1 or args.seed < 0:
        raise UserError("--workers must be >= 1 and --seed >= 0")
    study = str(resolve_study(args.study).resolve())
    configs = planner_configs(args, planners)
    vehicles = [v.strip() for v in args.vehicles.split(",") if v.strip()]
    jobs = [StudyJob(study, v, p, args.seed, args.max_speed, args.max_accel, args.size,
                     tuple(sorted(configs.get(p, {}).items())))
            for p in planners for v in vehicles]
    rows = run_study_evaluation(jobs, Path(args.out), args.workers, not args.no_progress, make_executor(args))
    print(f"{len(rows)}/{len(jobs)} drives in {args.out}/episodes.jsonl; table in {args.out}/summary.md", file=sys.stderr)
    return 0 if len(rows) == len(jobs) else 1


def render_main(argv: list[str]) -> int:

    from sumo_scenarios import UserError, load_scenario

    p = ArgumentParser(prog="letsdrive render", description="Animate a drive of an evaluation from its saved trajectory.")
    p.add_argument("run", help="an evaluation folder run with --trajectories")
    p.add_argument("--seed", type=int, required=True, help="the drive's seed")
    p.add_argument("--planner", default=None, help="the planner, if the folder holds several")
    p.add_argument("-o", "--out", required=True, help="animation file (.gif or .mp4)")
    p.add_argument("--fps", type=float, default=10.0, help="frames per second")
    args = p.parse_args(argv)
    from letsdrive_plugin.sim.render import (
        animation_fps,
        animation_frames,
        check_animation_path,
        every_for,
        write_animation,
    )

    from .report import read_rows
    from .runner import load_trajectory

    check_animation_path(args.out)
    rows = [r for r in read_rows(Path(args.run)) if r["seed"] == args.seed and args.planner in (None, r["planner"])]
    if len({r["planner"] for r in rows}) > 1:
        raise UserError(f"seed {args.seed} was driven by {', '.join(sorted({r['planner'] for r in rows}))}: "
                        "choose one with --planner")
    if not rows:
        raise UserError(f"{args.run} has no drive with seed {args.seed}" + (f" by {args.planner}" if args.planner else ""))
    row = rows[0]
    if "trajectory" not in row:
        raise UserError("the drive was not saved; rerun the evaluation into a new folder with --trajectories")
    frames = load_trajectory(Path(row["trajectory"]))
    fps = animation_fps(args.out, frames, args.fps)
    images = animation_frames(load_scenario(row["map"]), frames, row["goal_arm"],
                              f"{row['map']} {row['planner']} seed {row['seed']}", every=every_for(frames, fps))
    print(f"animation: {write_animation(images, args.out, fps=fps)}", file=sys.stderr)
    return 0


def report_main(argv: list[str]) -> int:
    p = ArgumentParser(prog="letsdrive report", description="One markdown report comparing evaluation folders, "
                                                           "beside the paper's Tables I and II.")
    p.add_argument("runs", nargs="+", help="evaluation folders")
    p.add_argument("-o", "--out", default="report.md", help="the report (markdown; plots linked relative to it)")
    args = p.parse_args(argv)
    from .report import write_report

    print(write_report([Path(r) for r in args.runs], Path(args.out)))
    return 0
