"""``letsdrive stop-check``: how well ``safe_stop``'s walkers foresee the world's.

A search planner drives without the check, its own commands executed, so that the car meets
the moments the check is for.  At each decision while the car moves (or sets off), the world
itself is copied and rolled on under each of Accelerate / Maintain / Decelerate with the
command's steering, held one decision and followed by a full brake: whether the car touches
a pedestrian before it stands is the truth.  Each variant of the check (the share of her
approach each walker keeps, ``closing``, and the footprint's ``margin``) predicts the same
from the observation alone.  Per variant the table counts the commands that did touch somebody
but passed (missed), those that stopped clear but failed (false alarms), and the decisions at
which the variant's :func:`~letsdrive_plugin.driving.safe_stop.safe_acceleration` brakes
harder, or less hard, than the truth's would.  Rows append per drive (resumable).
"""
from __future__ import annotations

import copy
import sys
from dataclasses import dataclass
from pathlib import Path

from sumo_scenarios import UserError
from sumo_scenarios.errors import ArgumentParser

DEFAULT_VARIANTS = "1:0.1,0.5:0.07,0.5:0.1,1:0.07,1:0"
COUNTS = ("unsafe", "missed", "safe", "false_alarms", "decisions", "brakes_more", "brakes_less")


def parse_variants(spec: str) -> list[tuple[float, float]]:
    """``CLOSING:MARGIN,...`` as [(closing share in [0, 1], margin m >= 0)]."""
    try:
        variants = [tuple(float(x) for x in v.split(":")) for v in spec.split(",") if v.strip()]
    except ValueError:
        variants = []
    if not variants or any(len(v) != 2 or not 0 <= v[0] <= 1 or v[1] < 0 for v in variants):
        raise UserError(f"--variants takes CLOSING:MARGIN,... (a share in [0, 1] and metres >= 0), got {spec!r}")
    return variants


def variant_name(closing: float, margin: float) -> str:
    return f"closing={closing:g},margin={margin:g}"


@dataclass(frozen=True)
class StopCheckJob:
    """One drive of ``job`` (an :class:`~letsdrive_plugin.runs.jobs.EpisodeJob`) with the check's
    ``variants`` scored at its decisions."""

    job: object
    variants: tuple[tuple[float, float], ...]

    @property
    def settings(self) -> str:
        return f"{self.job.settings},variants={';'.join(variant_name(*v) for v in self.variants)}"

    def key(self) -> tuple:
        return (self.job.spec.name, self.job.planner, self.job.seed, self.settings)

    def describe(self) -> str:
        return self.job.describe()


def world_stops_clear(world, steer: float, accel: float, hold_steps: int) -> bool:
    """Whether a copy of ``world``, its car under (steer, accel) for ``hold_steps`` steps and
    then braking to a stop, touches no pedestrian (the SUMO mirror stays behind)."""
    from letsdrive_plugin.physics.collision import MIN_COLLISION_SPEED
    from letsdrive_plugin.planners import Command

    rolled = copy.deepcopy(world, memo={id(world.scenario): world.scenario, id(world.mirror): None})
    brake, k = -rolled.vehicle.max_accel, 0
    while k < hold_steps or rolled.car.v > MIN_COLLISION_SPEED:
        if rolled.advance(Command(steer, accel if k < hold_steps else brake)).contact.pedestrian:
            return False
        k += 1
    return True


class _Scored:
    """The drive's planner, with each decision's command scored against the world it acts in
    (known from the first world step on, so the first decision, at a standing car, goes unscored)."""

    def __init__(self, planner, variants):
        self.planner, self.variants, self.world = planner, variants, None
        self.counts = {variant_name(*v): dict.fromkeys(COUNTS, 0) for v in variants}

    def __getattr__(self, name):
        return getattr(self.planner, name)

    def act(self, obs):
        command = self.planner.act(obs)
        if self.world is not None and (obs.car[3] > 0.05 or command.accel > 0):
            self._score(obs, command)
        return command

    def _score(self, obs, command) -> None:
        from letsdrive_plugin.driving.safe_stop import ladder, stops_clear, yielding

        world, veh = self.world, self.world.vehicle
        hold = max(1, int(round(self.planner.decision_period / world.sim_dt)))
        tried = ladder(command.accel, veh)
        truth = [world_stops_clear(world, command.steer, a, hold) for a in tried]
        for closing, margin in self.variants:
            c = self.counts[variant_name(closing, margin)]
            walkers = yielding(obs.car, obs.pedestrians(), veh, closing)
            said = [stops_clear(obs.car, command.steer, a, self.planner.decision_period, walkers, world.porca.radius,
                                veh, margin) for a in tried]
            for t, s in zip(truth, said):
                c["unsafe" if not t else "safe"] += 1
                c["missed"] += int(s and not t)
                c["false_alarms"] += int(t and not s)
            first = [next((i for i, ok in enumerate(x) if ok), len(tried) - 1) for x in (truth, said)]
            c["decisions"] += 1
            c["brakes_more"] += int(first[1] > first[0])
            c["brakes_less"] += int(first[1] < first[0])


def check_drive(job: StopCheckJob) -> dict:
    """Worker entry point: one drive without the check, its decisions scored; its row."""
    from letsdrive_plugin import package_version
    from letsdrive_plugin.planners import make_planner
    from letsdrive_plugin.sim.crowd import CrowdConfig
    from letsdrive_plugin.sim.drive import DriveConfig, run_drive

    ep = job.job
    scored = _Scored(make_planner(ep.planner, **{**dict(ep.planner_config), "safe_stop": False}), job.variants)
    config = DriveConfig(map=ep.spec, planner=ep.planner, seed=ep.seed, mirror="none", max_time=ep.max_time,
                         crowd=CrowdConfig(n_peds=ep.n_peds, **dict(ep.crowd)))
    result = run_drive(config, scored, on_step=lambda world, outcome: setattr(scored, "world", world))
    return {"map": result.map, "planner": ep.planner, "seed": ep.seed, "settings": job.settings,
            "outcome": result.outcome, "ped_collisions": result.ped_collisions, "version": package_version(),
            "variants": scored.counts}


def summary_table(rows: list[dict]) -> str:
    """The variants' counts summed over ``rows``, as a markdown table."""
    totals: dict[str, dict[str, int]] = {}
    for name in rows[0]["settings"].split("variants=")[1].split(";") if rows else ():
        totals[name] = dict.fromkeys(COUNTS, 0)  # in the order the run named them
    for row in rows:
        for name, counts in row["variants"].items():
            t = totals.setdefault(name, dict.fromkeys(COUNTS, 0))
            for k in COUNTS:
                t[k] += counts[k]
    contacts = sum(r["ped_collisions"] > 0 for r in rows)
    lines = [f"{len(rows)} drives without the check ({contacts} with a pedestrian contact); each decision's "
             "Accelerate / Maintain / Decelerate from its command's down, against the world rolled on.", "",
             "| check | commands that touched: let through | commands that stopped clear: failed | "
             "decisions braked harder than needed | braked less |", "|---|---|---|---|---|"]
    for name, t in totals.items():
        lines.append(f"| {name} | {t['missed']} / {t['unsafe']} | {t['false_alarms']} / {t['safe']} | "
                     f"{t['brakes_more']} / {t['decisions']} | {t['brakes_less']} / {t['decisions']} |")
    return "\n".join(lines) + "\n"


def main(argv: list[str]) -> int:
    from letsdrive_plugin.planners import SEARCH_PLANNERS
    from letsdrive_plugin.runs.jobs import run_jobs
    from letsdrive_plugin.runs.options import (
        add_batch_arguments,
        batch_jobs,
        make_executor,
    )
    from letsdrive_plugin.runs.records import EpisodeStore, RunLock

    p = ArgumentParser(prog="letsdrive stop-check",
                       description="Score safe_stop's variants against the world rolled on, at the decisions of "
                                   "drives without it.")
    add_batch_arguments(p)
    p.add_argument("--planner", default="lets-drive", help=f"a search planner ({', '.join(SEARCH_PLANNERS)})")
    p.add_argument("--variants", default=DEFAULT_VARIANTS, metavar="CLOSING:MARGIN,...",
                   help=f"the check's variants: walkers' kept share of their approach, footprint margin (m); "
                        f"default {DEFAULT_VARIANTS} (the first is 0.3.0's check, the second 0.4.0's)")
    p.add_argument("--out", required=True, help="output folder (episodes.jsonl, summary.md)")
    args = p.parse_args(argv)
    if args.planner not in SEARCH_PLANNERS:
        raise UserError(f"--planner must be a search planner ({', '.join(SEARCH_PLANNERS)}), got {args.planner!r}")
    variants = tuple(parse_variants(args.variants))
    jobs = [StopCheckJob(j, variants) for j in batch_jobs(args, [args.planner], None)]
    out = Path(args.out)
    with RunLock(out, "letsdrive stop-check"):
        store = EpisodeStore(out / "episodes.jsonl", key=lambda r: (r["map"], r["planner"], int(r["seed"]), r["settings"]))
        rows = run_jobs(jobs, check_drive, store, args.workers, make_executor(args), not args.no_progress)
        table = summary_table(rows)
        (out / "summary.md").write_text(f"# safe_stop against the world\n\n{table}")
    print(table, end="")
    print(f"{len(rows)}/{len(jobs)} drives in {out}/episodes.jsonl", file=sys.stderr)
    return 0 if len(rows) == len(jobs) else 1
