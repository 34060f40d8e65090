"""``letsdrive attach``: run a user's SUMO study headless with one vehicle driven by a planner,
printing the drive's JSON row (the keys of ``letsdrive drive`` plus the study's own)."""
from __future__ import annotations

import json

from sumo_scenarios import UserError
from sumo_scenarios.errors import ArgumentParser, check_writable

from ..planners import PLANNERS, make_planner, planner_options


def attach_parser() -> ArgumentParser:
    p = ArgumentParser(prog="letsdrive attach",
                       description="Drive one vehicle of your own SUMO study with a planner, headless.")
    p.add_argument("--sumocfg", required=True,
                   help="the study's SUMO configuration (or an example study: fokr, rilsa, grid)")
    p.add_argument("--vehicle", required=True, help="id of the vehicle to drive (as in the route files)")
    p.add_argument("--planner", default="nh-porca", help=f"one of: {', '.join(PLANNERS)}")
    p.add_argument("--until", type=float, default=None, help="stop the study at this simulated time (s)")
    p.add_argument("--size", type=float, default=40.0, help="side of the square window the planner drives (m)")
    p.add_argument("--center", default=None, metavar="X,Y",
                   help="network coordinates of the window's centre (default: the first junction ahead of the vehicle)")
    p.add_argument("--max-speed", type=float, default=None, help="the car's speed limit (m/s; default the paper's 1.5)")
    p.add_argument("--max-accel", type=float, default=None,
                   help="the car's acceleration and braking (m/s^2; default the paper's 1.5)")
    p.add_argument("--max-time", type=float, default=120.0, help="seconds the planner may drive before handing back")
    p.add_argument("--seed", type=int, default=0, help="SUMO's and the planner's seed")
    p.add_argument("--trials", type=int, default=None, help="search planners: trials per decision (reproducible)")
    p.add_argument("--budget", type=float, default=None, help="search planners: CPU seconds per decision")
    p.add_argument("--checkpoint", default=None, metavar="DIR", help="LeTS-Drive planners: the networks' checkpoint")
    p.add_argument("--fcd", default=None, metavar="FILE", help="have SUMO write its floating car data to FILE")
    return p


def _center(text: str | None) -> tuple[float, float] | None:
    if text is None:
        return None
    try:
        x, y = (float(v) for v in text.split(","))
    except ValueError:
        raise UserError(f"--center takes X,Y in metres, got {text!r}") from None
    return x, y


def main(argv: list[str]) -> int:
    args = attach_parser().parse_args(argv)
    from .attach import attach
    from .controller import StudySettings

    try:
        settings = StudySettings(size=args.size, center=_center(args.center), max_time=args.max_time)
    except ValueError as exc:
        raise UserError(str(exc)) from None
    options = planner_options(args.planner, args.trials, args.budget, args.checkpoint)
    planner = make_planner(args.planner, **options)
    fcd = None if args.fcd is None else check_writable(args.fcd).resolve()
    row = attach(args.sumocfg, args.vehicle, planner, args.until, fcd, settings, args.max_speed, args.seed,
                 args.max_accel)
    print(json.dumps({**row, "planner_config": options}))
    return 0
