"""summary.md and summary.csv: Table-I-style tables per map set, per map and per turn, with their
plots beside them (summary.png per map set, summary-maps.png per map), and claims.md, the
paper's claims checked per map set, where LeTS-Drive drove."""
from __future__ import annotations

import csv
import json
import math
import os
from collections import defaultdict
from functools import lru_cache
from pathlib import Path

from sumo_scenarios import TURN_DEG, UserError, load_scenario, map_sets, turn_class

from .claims import LETS_DRIVE, claims_markdown
from .metrics import summarize
from .plots import plot_groups

COLUMNS = ("collision_rate", "success_rate", "time_to_goal", "decelerations", "decision_ms", "decision_ms_p95",
           "trials_per_decision")
HEADERS = ("collision rate", "success rate", "time-to-goal (s)", "# decelerations", "decision ms", "decision ms p95",
           "trials / decision")
# A SUMO study's drives also count collisions with its vehicles, red lights run and arrivals.
STUDY_COLUMNS = (*COLUMNS, "vehicle_collision_rate", "red_light_violations", "arrived_rate")
STUDY_HEADERS = (*HEADERS, "vehicle collision rate", "red lights run", "arrived")
ONE_DECIMAL = ("time_to_goal", "decelerations", "trials_per_decision", "red_light_violations")


def map_set_of(name: str) -> str:
    for set_name, names in map_sets().items():
        if name in names:
            return set_name
    return "custom"


@lru_cache(maxsize=None)
def _arm_turns(map_name: str) -> dict[tuple[int, int], float] | None:
    try:
        sc = load_scenario(map_name)
    except UserError:  # a user's map that is no longer where the rows say
        return None
    n = len(sc.ego_starts)
    return {(a, b): math.degrees(sc.arm_turn(a, b)) for a in range(n) for b in range(n)}


def turn_of(row: dict) -> str | None:
    """"right", "ahead" or "left": how the drive's goal arm leaves its start (``turn_deg``, or
    for rows from before it was recorded their map's arms; None where neither is known)."""
    turn = row.get("turn_deg")
    if turn is None and "start_arm" in row:
        turns = _arm_turns(row["map"])
        turn = None if turns is None else turns.get((row["start_arm"], row["goal_arm"]))
    return None if turn is None else turn_class(turn)


def _where(row: dict, level: str) -> str | None:
    if level == "map":
        return row["map"]
    if level == "turn":
        turn = turn_of(row)
        return None if turn is None else f"{map_set_of(row['map'])}, {turn}"
    return map_set_of(row["map"])


def _groups(rows: list[dict], level: str) -> dict[tuple, list[dict]]:
    """Rows by (where, planner, settings), where is the map set, the map, or the map set and
    the turn (``level`` "map_set", "map", "turn")."""
    groups: dict[tuple, list[dict]] = defaultdict(list)
    for r in rows:
        where = _where(r, level)
        if where is not None:
            groups[(where, r["planner"], r.get("settings", ""))].append(r)
    return dict(sorted(groups.items()))


def write_summary(rows: list[dict], out_dir: Path, columns: tuple[str, ...] = COLUMNS,
                  headers: tuple[str, ...] = HEADERS) -> tuple[Path, Path]:
    """Write ``summary.md`` (two markdown tables), ``summary.csv`` (one line per group) and
    the plots ``summary.png`` and ``summary-maps.png``."""
    out_dir = Path(out_dir)
    md = ["# Evaluation summary", "",
          f"{len(rows)} drives. Rates ± binomial standard error; time-to-goal over successful drives;",
          "decelerations are braking onsets per drive; decision times are per planner decision.", ""]
    csv_rows = []
    for title, level, column in (("Per map set", "map_set", "map set"), ("Per map", "map", "map"),
                                 ("Per turn", "turn", "map set, turn")):
        groups = _groups(rows, level)
        if not groups:
            continue
        md += [f"## {title}", ""]
        if level == "turn":
            md += [f"The goal arm more than {TURN_DEG:.0f}° right or left of the start arm's heading, or ahead.", ""]
        md += ["| " + " | ".join((column, "planner", "settings", "drives", *headers)) + " |",
               "|" + "---|" * (4 + len(headers))]
        for (where, planner, settings), group in groups.items():
            s = summarize(group)
            md.append("| " + " | ".join([where, planner, settings or "-", str(len(group))]
                                        + [s[c].fmt(1 if c in ONE_DECIMAL else 3) for c in columns]) + " |")
            csv_rows.append({"level": level, "where": where, "planner": planner,
                             "settings": settings, "drives": len(group),
                             **{f"{c}_{k}": getattr(s[c], k) for c in columns for k in ("mean", "se", "n")}})
        md.append("")
    if any(r["planner"] == LETS_DRIVE for r in rows):
        md += ["The paper's claims on these drives: [claims.md](claims.md).", ""]
        _write_claims(rows, out_dir / "claims.md")
    md += ["Every drive that collided or did not arrive, and how to replay it: [failures.md](failures.md).", ""]
    (out_dir / "failures.md").write_text("\n".join(failures_markdown(rows)) + "\n")
    md_path, csv_path = out_dir / "summary.md", out_dir / "summary.csv"
    md_path.write_text("\n".join(md + ["![per map set](summary.png)", "", "![per map](summary-maps.png)", ""]))
    if rows:
        plot_groups(_groups(rows, "map_set"), out_dir / "summary.png", f"{len(rows)} drives, per map set")
        plot_groups(_groups(rows, "map"), out_dir / "summary-maps.png", f"{len(rows)} drives, per map")
    with open(csv_path, "w", newline="") as f:
        if csv_rows:
            w = csv.DictWriter(f, fieldnames=list(csv_rows[0]))
            w.writeheader()
            w.writerows(csv_rows)
    return md_path, csv_path


def replay_command(row: dict) -> str:
    """The ``letsdrive drive`` line that drives ``row`` again: its crowd size and time limit
    where they are not the defaults, its crowd's other settings as ``--crowd``, its planner
    options as ``--set``."""
    crowd = dict(part.split("=", 1) for part in row.get("settings", "").split(",")[:2] if "=" in part)
    flags = [f"--{flag} {crowd[key]}" for key, flag, default in (("peds", "peds", "30"), ("max_time", "max-time", "120"))
             if crowd.get(key, default) != default]
    for flag, key in (("--crowd", "crowd_config"), ("--set", "planner_config")):
        options = ",".join(f"{k}={str(v).lower() if isinstance(v, bool) else v}"
                           for k, v in sorted(row.get(key, {}).items()))
        flags += [f"{flag} {options}"] if options else []
    return " ".join([f"letsdrive drive --map {row['map']} --planner {row['planner']} --seed {row['seed']}", *flags])


def failures_markdown(rows: list[dict]) -> list[str]:
    """One table line per drive that collided or did not arrive, with where it ended."""
    failed = sorted((r for r in rows if r["collision"] or not r["success"]),
                    key=lambda r: (r["planner"], r.get("settings", ""), r["map"], r["seed"]))

    def end(r, key):
        return "-" if r.get(key) is None else f"{r[key]:.1f}"

    def first_contact(r):
        c = (r.get("ped_contacts") or [None])[0]
        return "-" if c is None else (f"{c['side']}, car {c['car_speed']:.1f} m/s; closing: car "
                                      f"{c['car_closing']:.1f}, pedestrian {c['ped_closing']:.1f} m/s")

    md = ["# Failed drives", "",
          f"{len(failed)} of {len(rows)} drives collided or did not arrive. \"end\": where the drive ended — m from",
          "the goal, s the car had stood still by then, m to the nearest pedestrian (\"-\": not recorded).",
          "First pedestrian contact: the side of the car she touched, its speed, and how fast each closed on",
          "the other along the contact normal (a walker walking into a slow car shows a small car closing speed).",
          "A drive with a trial budget replays bit for bit; one with a CPU-time budget replays the same",
          "start, goal and crowd, its searches as fast as the machine allows.", "",
          "| planner | settings | map | seed | outcome | contacts (building / pedestrian) | time (s) "
          "| end: from goal (m) | end: standing (s) | end: nearest pedestrian (m) | first pedestrian contact "
          "| replay |",
          "|" + "---|" * 12]
    for r in failed:
        md.append(f"| {r['planner']} | {r.get('settings') or '-'} | {r['map']} | {r['seed']} | {r['outcome']} "
                  f"| {r['building_collisions']} / {r['ped_collisions']} | {r['time']:.1f} | {end(r, 'end_goal_m')} "
                  f"| {end(r, 'end_still_s')} | {end(r, 'end_ped_m')} | {first_contact(r)} | `{replay_command(r)}` |")
    return md


def _claims_sections(rows: list[dict], level: str = "##") -> list[str]:
    """The paper's claims checked on each map set of ``rows`` (markdown)."""
    by_set: dict[str, list[dict]] = defaultdict(list)
    for r in rows:
        by_set[map_set_of(r["map"])].append(r)
    md = ["Each planner against LeTS-Drive on the drives both ran (same map and seed), real-time budgets only;",
          "rates ± binomial standard error. A claim holds when the point estimates satisfy it.", ""]
    for set_name, group in sorted(by_set.items()):
        md += [f"{level} {set_name} maps", "", *claims_markdown(group, set_name), ""]
    return md


def _write_claims(rows: list[dict], path: Path) -> None:
    path.write_text("\n".join(["# The paper's claims", "", *_claims_sections(rows)]))


def read_rows(run: Path) -> list[dict]:
    """The finished drives of an evaluation folder, read only (a torn last line is skipped)."""
    log = Path(run) / "episodes.jsonl"
    if not log.exists():
        raise UserError(f"{run} is not an evaluation folder (no episodes.jsonl)")
    rows = []
    for line in log.read_text().splitlines():
        try:
            rows.append(json.loads(line))
        except json.JSONDecodeError:
            break
    return rows


def _paper_rows(table: dict) -> list[str]:
    return [f"| {name} | {c:.3f} | {s:.3f} | {t:.1f} ± {te:.2f} | {d:.1f} ± {de:.2f} |"
            for name, (c, s, t, te, d, de) in table.items()]


def write_report(runs: list[Path], out: Path) -> Path:
    """One markdown report comparing evaluation folders: each run's tables per map set and per
    turn, its plots (linked, relative to the report), then the paper's Tables I and II for
    reference."""
    from .paper import TABLE_I, TABLE_II

    out = Path(out)
    md = ["# Evaluation report", ""]
    metrics = "| planner | settings | drives | collision rate | success rate | time-to-goal (s) | # decelerations |"
    for run in runs:
        run = Path(run)
        rows = read_rows(run)
        md += [f"## {run}", "", f"{len(rows)} drives."]
        for level, column in (("map_set", "map set"), ("turn", "map set, turn")):
            groups = _groups(rows, level)
            if groups:
                md += ["", f"| {column} {metrics}", "|" + "---|" * 8]
            for (where, planner, settings), group in groups.items():
                st = summarize(group)
                md.append("| " + " | ".join([where, planner, settings or "-", str(len(group))] + [
                    st[c].fmt(1 if c in ("time_to_goal", "decelerations") else 3)
                    for c in ("collision_rate", "success_rate", "time_to_goal", "decelerations")]) + " |")
        if (run / "summary.png").exists():
            md += ["", f"![{run} per map set]({os.path.relpath(run / 'summary.png', out.parent)})"]
        md.append("")
        if any(r["planner"] == LETS_DRIVE for r in rows):
            md += ["### The paper's claims", "", *_claims_sections(rows, "####")]
    paper_header = "| algorithm | collision rate | success rate | time-to-goal (s) | # decelerations |"
    md += ["## The paper (Cai et al., RSS 2019)", "", "Table I, training maps:", "", paper_header, "|---|---|---|---|---|",
           *_paper_rows(TABLE_I), ""]
    for name, table in TABLE_II.items():
        md += [f"Table II, test {name}:", "", paper_header, "|---|---|---|---|---|", *_paper_rows(table), ""]
    try:
        out.write_text("\n".join(md))
    except OSError as exc:
        raise UserError(f"cannot write {out}: {exc.strerror or exc}") from None
    return out
