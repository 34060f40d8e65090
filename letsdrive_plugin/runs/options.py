"""The options every batch command shares (``letsdrive evaluate``, ``letsdrive collect``) and
the jobs they make."""
from __future__ import annotations

import argparse
import math

from sumo_scenarios import (
    TURN_DEG,
    TURNS,
    UserError,
    load_scenario,
    resolve_maps,
    turn_class,
)

from ..driving.params import MOTION_MODELS
from ..planners import (
    NET_PLANNERS,
    PLANNERS,
    SEARCH_PLANNERS,
    VALUE_PLANNERS,
    make_planner,
    with_settings,
)
from ..sim.crowd import crowd_settings
from ..sim.world import drive_arms
from .jobs import EpisodeJob, make_jobs


def add_batch_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--maps", default="train", help="train, test, all, or comma-separated map names / JSON paths")
    p.add_argument("--episodes", type=int, default=12, help="drives per planner, cycling over the maps")
    p.add_argument("--seed", type=int, default=0, help="seed of the first drive; drive i uses seed + i")
    p.add_argument("--workers", type=int, default=1, help="worker processes (one SUMO each)")
    p.add_argument("--peds", type=int, default=30, help="pedestrians per map")
    p.add_argument("--crowd", default=None, metavar="NAME=VALUE,...",
                   help="any other field of the crowd's configuration, e.g. walk_round_car=true")
    p.add_argument("--max-time", type=float, default=120.0, help="seconds before a timeout")
    p.add_argument("--mirror", default="sumo", choices=("sumo", "none"),
                   help="mirror every drive into SUMO through libsumo, or not (the drives are the same)")
    p.add_argument("--trials", default=None,
                   help="search planners' trials per decision: N for all, or NAME=N,NAME=N (reproducible rows)")
    p.add_argument("--search", default=None, choices=("lazy", "eager"),
                   help="search planners' bounds: lazy (a node bounded when a trial first takes its action) "
                        "or eager (every new node at expansion); default: each planner's own")
    p.add_argument("--motion", default=None, choices=MOTION_MODELS,
                   help="search planners: how pedestrians move inside the tree, PORCA or goal-directed walkers "
                        "(default: porca)")
    p.add_argument("--set", default=None, metavar="NAME=VALUE,...", dest="settings",
                   help="any field of the planners' configurations, e.g. puct=1 or scenarios=30,depth=12 "
                        "(every planner of the run must take it)")
    p.add_argument("--checkpoint", default=None, metavar="DIR",
                   help="the networks' checkpoint for the LeTS-Drive planners (default: the shipped one)")
    p.add_argument("--value-depth", type=int, default=None, metavar="D",
                   help="lets-drive / lets-drive-value: the value net bounds new nodes at depth >= D only, rollouts "
                        "above (default 2; 0: every node, as the paper)")
    p.add_argument("--turns", default=None, metavar="TURN,...",
                   help=f"only drives that turn so (right, ahead, left: the goal arm more than {TURN_DEG:.0f} degrees right "
                        "or left of the start's heading, or ahead); --episodes counts the drives kept (default: all)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar on stderr")
    p.add_argument("--executor", default="local",
                   help="local (worker processes here), ray (a local Ray started on demand), or an existing "
                        "Ray cluster: auto or ray://HOST:PORT (pip install 'letsdrive[ray]')")


def make_executor(args: argparse.Namespace):
    """The executor ``--executor`` names (None: the runner's local pool of ``--workers``)."""
    if args.executor == "local":
        return None
    if args.executor != "ray" and args.executor != "auto" and not args.executor.startswith("ray://"):
        raise UserError(f"--executor must be local, ray, auto or ray://HOST:PORT, got {args.executor!r}")
    from .ray_executor import RayExecutor

    return RayExecutor(None if args.executor == "ray" else args.executor, workers=args.workers)


def _taking(flag: str, kind: str, eligible: tuple[str, ...], planners: list[str]) -> list[str]:
    """The planners among ``planners`` that take ``flag``; one error line if none does."""
    chosen = [p for p in planners if p in eligible]
    if not chosen:
        raise UserError(f"{flag} applies to {kind} ({', '.join(eligible)}), none of which runs here")
    return chosen


def checkpoint_configs(checkpoint: str | None, planners: list[str]) -> dict[str, dict]:
    """``--checkpoint`` as {planner: {"checkpoint": path}} for the planners that run the
    networks, checked once here (one clear error before any drive)."""
    if checkpoint is None:
        return {}
    nets = _taking("--checkpoint", "the planners with networks", NET_PLANNERS, planners)
    from ..nets.runtime import load_runner

    load_runner(checkpoint)
    return {p: {"checkpoint": str(checkpoint)} for p in nets}


def trial_budgets(spec: str | None, planners: list[str]) -> dict[str, dict]:
    """``--trials`` as {planner: {"trials": n}} for the search planners among ``planners``."""
    if spec is None:
        return {}
    try:
        pairs = [(None, int(spec))] if "=" not in spec else \
            [(name.strip(), int(value)) for name, value in (part.split("=") for part in spec.split(","))]
    except ValueError:
        raise UserError(f"--trials {spec!r}: use a number or NAME=N,NAME=N") from None
    out = {}
    for name, n in pairs:
        if name is None:
            out.update({p: {"trials": n} for p in _taking("--trials", "the search planners", SEARCH_PLANNERS, planners)})
        elif name not in SEARCH_PLANNERS:
            raise UserError(f"--trials: {name} is not a search planner ({', '.join(SEARCH_PLANNERS)})")
        else:
            out[name] = {"trials": n}
    if any(c["trials"] < 1 for c in out.values()):
        raise UserError("--trials must be >= 1")
    return out


def search_modes(mode: str | None, planners: list[str]) -> dict[str, dict]:
    """``--search lazy|eager`` as {planner: {"lazy": bool}} for the search planners."""
    if mode is None:
        return {}
    return {p: {"lazy": mode == "lazy"} for p in _taking("--search", "the search planners", SEARCH_PLANNERS, planners)}


def in_tree_motions(motion: str | None, planners: list[str]) -> dict[str, dict]:
    """``--motion porca|goal`` as {planner: {"motion_model": motion}} for the search planners."""
    if motion is None:
        return {}
    return {p: {"motion_model": motion} for p in _taking("--motion", "the search planners", SEARCH_PLANNERS, planners)}


def value_depths(depth: int | None, planners: list[str]) -> dict[str, dict]:
    """``--value-depth D`` as {planner: {"value_depth": D}} for the planners with a value net."""
    if depth is None:
        return {}
    valued = _taking("--value-depth", "the planners with a value net", VALUE_PLANNERS, planners)
    if depth < 0:
        raise UserError("--value-depth must be >= 0")
    return {p: {"value_depth": depth} for p in valued}


def planner_configs(args: argparse.Namespace, planners: list[str]) -> dict[str, dict]:
    """Check the planner names and turn ``--trials``, ``--search``, ``--motion``, ``--value-depth``,
    ``--checkpoint`` and ``--set`` into each planner's configuration overrides."""
    for name in planners:
        if name not in PLANNERS:
            raise UserError(f"unknown planner {name!r}; known planners: {', '.join(PLANNERS)}")
    configs = trial_budgets(args.trials, planners)
    for name, extra in (*search_modes(args.search, planners).items(), *in_tree_motions(args.motion, planners).items(),
                        *value_depths(args.value_depth, planners).items(),
                        *checkpoint_configs(args.checkpoint, planners).items()):
        configs[name] = {**configs.get(name, {}), **extra}
    if args.settings is not None:
        for name in planners:
            configs[name] = with_settings(configs.get(name, {}), args.settings)
            make_planner(name, **configs[name])  # a field it does not take: one error line before any drive
    return configs


def batch_jobs(args: argparse.Namespace, planners: list[str], output_dir: str | None) -> list[EpisodeJob]:
    """Check the shared options and the planner names, build every map's network (a bad map
    fails before any drive), and make the jobs."""
    if args.episodes < 1 or args.workers < 1 or args.seed < 0 or not 0 <= args.peds <= 2000 or args.max_time <= 0:
        raise UserError("--episodes and --workers must be >= 1, --seed >= 0, --peds in [0, 2000], --max-time > 0")
    configs = planner_configs(args, planners)
    crowd = tuple(sorted(crowd_settings(args.crowd).items()))  # a bad crowd setting fails before any drive
    maps = resolve_maps(args.maps)
    for spec in maps:
        load_scenario(spec)
    return make_jobs(maps, planners, args.episodes, args.seed, configs, keep=turn_filter(args.turns),
                     mirror=args.mirror, n_peds=args.peds, crowd=crowd, max_time=args.max_time, output_dir=output_dir)


def turn_filter(turns: str | None):
    """``--turns``: which drives to keep, as ``keep(map, seed)`` for :func:`make_jobs` (None: all)."""
    if turns is None:
        return None
    wanted = {t.strip() for t in turns.split(",") if t.strip()}
    if not wanted or wanted - set(TURNS):
        raise UserError(f"--turns takes a comma-separated list of {', '.join(TURNS)}, got {turns!r}")

    def keep(spec, seed: int) -> bool:
        scenario = load_scenario(spec)
        return turn_class(math.degrees(scenario.arm_turn(*drive_arms(scenario, seed)))) in wanted
    return keep
