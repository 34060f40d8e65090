"""``letsdrive drive``: one seeded drive, printed as a JSON row on stdout (and nothing else),
optionally animated; a progress line on stderr while it drives, when stderr is a terminal."""
from __future__ import annotations

import json
import sys
from dataclasses import replace

from sumo_scenarios import UserError
from sumo_scenarios.errors import ArgumentParser, check_writable

from ..driving.params import MOTION_MODELS
from ..planners import PLANNERS


def drive_parser() -> ArgumentParser:
    p = ArgumentParser(prog="letsdrive drive", description="Run one drive through a SUMO crowd scenario.")
    p.add_argument("--map", default="cross-10", help="map name (letsdrive maps) or a JSON map description")
    p.add_argument("--planner", default="nh-porca", help=f"one of: {', '.join(PLANNERS)}")
    p.add_argument("--seed", type=int, default=0, help="drive seed: start, goal and crowd")
    p.add_argument("--mirror", default="sumo", help="sumo (libsumo mirror), gui (sumo-gui, needs a display) or none")
    p.add_argument("--gui", action="store_true", help="watch the drive live in sumo-gui (--mirror gui)")
    p.add_argument("--peds", type=int, default=None, help="pedestrians on the map (default 30)")
    p.add_argument("--crowd", default=None, metavar="NAME=VALUE,...",
                   help="any other field of the crowd's configuration, e.g. walk_round_car=true")
    p.add_argument("--max-time", type=float, default=120.0, help="seconds before a timeout")
    p.add_argument("--stop-on-collision", action="store_true", help="end the drive at the first collision")
    p.add_argument("--trials", type=int, default=None, help="search planners: trials per decision (reproducible)")
    p.add_argument("--budget", type=float, default=None, help="search planners: CPU seconds per decision")
    p.add_argument("--motion", default=None, choices=MOTION_MODELS,
                   help="search planners: how pedestrians move inside the tree (default: porca)")
    p.add_argument("--set", default=None, metavar="NAME=VALUE,...", dest="settings",
                   help="any field of the planner's configuration, e.g. puct=1 or scenarios=30,depth=12")
    p.add_argument("--checkpoint", default=None, metavar="DIR",
                   help="LeTS-Drive planners: the networks' checkpoint (default: the shipped one)")
    p.add_argument("--value-depth", type=int, default=None, metavar="D",
                   help="lets-drive / lets-drive-value: the value net bounds new nodes at depth >= D only, rollouts "
                        "above (default 2; 0: every node, as the paper)")
    p.add_argument("--render", default=None, metavar="FILE", help="write an animation (.gif or .mp4)")
    p.add_argument("--fps", type=float, default=10.0, help="animation frames per second")
    p.add_argument("--fcd", default=None, metavar="FILE",
                   help="have SUMO write the drive's floating car data (car and persons) to FILE, for sumo-gui, "
                        "traceExporter.py, plotXMLAttributes.py")
    p.add_argument("--tripinfo", default=None, metavar="FILE", help="have SUMO write its trip information to FILE")
    p.add_argument("--no-progress", action="store_true", help="no progress line on stderr")
    return p


def _progress(max_time: float, enabled: bool):
    """A tqdm bar over simulated seconds with the car's speed and the collisions so far, and
    the step callback that moves it; (None, None) when disabled."""
    if not enabled:
        return None, None
    from tqdm import tqdm

    bar = tqdm(total=round(max_time, 1), unit="sim s", file=sys.stderr, dynamic_ncols=True, leave=False,
               bar_format="{l_bar}{bar}| {n:.1f}/{total:.0f} sim s [{elapsed}<{remaining}{postfix}]")

    def step(world, outcome):
        if world.steps % max(1, int(round(1.0 / world.sim_dt))) == 0 or outcome.done:
            bar.n = round(world.time, 1)
            bar.set_postfix_str(f"{world.car.v:.2f} m/s, {world.pedestrian_collisions + world.building_collisions} "
                                f"collisions", refresh=True)
    return bar, step


def main(argv: list[str]) -> int:
    args = drive_parser().parse_args(argv)
    from .crowd import crowd_config
    from .drive import DriveConfig, run_drive

    if args.gui:
        args.mirror = "gui"
    try:
        config = DriveConfig(map=args.map, planner=args.planner, seed=args.seed, mirror=args.mirror,
                             max_time=args.max_time, stop_on_collision=args.stop_on_collision,
                             record=args.render is not None, crowd=crowd_config(args.peds, args.crowd))
    except ValueError as exc:
        raise UserError(str(exc)) from None
    if args.render:
        from .render import check_animation_path

        check_animation_path(args.render)  # before the drive, not after it
    sumo_args = []
    for option, path in (("--fcd-output", args.fcd), ("--tripinfo-output", args.tripinfo)):
        if path is not None:
            if args.mirror == "none":
                raise UserError(f"--fcd and --tripinfo are written by SUMO: they need --mirror sumo, not {args.mirror}")
            sumo_args += [option, str(check_writable(path).resolve())]
    if args.tripinfo:
        sumo_args += ["--tripinfo-output.write-unfinished", "true"]
    config = replace(config, sumo_args=tuple(sumo_args))
    from ..planners import make_planner, planner_options, with_settings

    budget = with_settings(planner_options(args.planner, args.trials, args.budget, args.checkpoint, args.value_depth,
                                           args.motion), args.settings)
    planner = make_planner(args.planner, **budget)
    bar, on_step = _progress(config.max_time, not args.no_progress and sys.stderr.isatty())
    try:
        result = run_drive(config, planner, on_step)
    finally:
        if bar is not None:
            bar.close()
    print(json.dumps({**result.row(), "planner_config": budget}))
    if args.render:
        from .render import animation_fps, drive_frames, every_for, write_animation

        fps = animation_fps(args.render, result.frames, args.fps)
        frames = drive_frames(result, config.vehicle, every=every_for(result.frames, fps))
        print(f"animation: {write_animation(frames, args.render, fps=fps)}", file=sys.stderr)
    return 0
