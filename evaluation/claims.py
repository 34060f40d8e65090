"""The paper's claims about LeTS-Drive (Cai et al., RSS 2019, §VI, Tables I-II) and the
targets our issue set for it, checked on one evaluation folder's drives.

Planners are compared on the drives they share (same map and seed), so two planners' rates
come from the same crowds; only drives of the planners' defaults (no ``--trials`` or other
overrides: the real-time budgets the paper ran) count.  A claim *holds* when our point
estimates satisfy it; the standard errors are printed beside them, since at a few hundred
drives a rate of 0.01 is within one error of 0.00.
"""
from __future__ import annotations

from dataclasses import dataclass

from .metrics import Stat, mean, rate
from .paper import TABLE_I, TABLE_II

LETS_DRIVE, EXPERT, IMITATION, JOINT = "lets-drive", "decoupled-pomdp", "lets-drive-imitation", "joint-pomdp"
# The planners LeTS-Drive should beat on the same drives, as the claims name them: the paper's
# two baselines, then the ablations (each net alone guiding the same search).
RIVALS = ((IMITATION, "LeTS-Drive-Imitation"), (JOINT, "the unguided Joint-Action-POMDP"),
          ("lets-drive-prior", "its prior-only ablation (no value net)"),
          ("lets-drive-value", "its value-only ablation (no prior)"))
MAX_COLLISION, MIN_SUCCESS, MAX_TIME_RATIO = 0.01, 0.98, 0.8


@dataclass(frozen=True)
class Claim:
    """One check: the claim, our numbers, the paper's (``-`` where it has none) and the
    verdict: ``holds``, ``fails``, or ``not run`` (a planner it needs has no drives here)."""

    text: str
    ours: str
    paper: str
    verdict: str


def _by_drive(rows: list[dict], planner: str) -> dict[tuple, dict]:
    return {(r["map"], int(r["seed"])): r for r in rows if r["planner"] == planner and not r.get("planner_config")}


def _paper(map_set: str, planner: str) -> tuple | None:
    """The paper's (collision, success, time, time se, decelerations, se): Table I on the
    training maps, each column's mean over Table II's three maps on the test maps."""
    if map_set == "train":
        return TABLE_I.get(planner)
    rows = [maps[planner] for maps in TABLE_II.values() if planner in maps]
    return tuple(sum(col) / len(rows) for col in zip(*rows)) if rows and map_set == "test" else None


def _versus(ld: Stat, other: Stat, digits: int = 3) -> str:
    return f"{ld.fmt(digits)} vs {other.fmt(digits)} (n = {ld.n})"


def _paper_versus(map_set: str, planner: str, column: int, digits: int = 3) -> str:
    ours, theirs = _paper(map_set, LETS_DRIVE), _paper(map_set, planner)
    return "-" if ours is None or theirs is None else f"{ours[column]:.{digits}f} vs {theirs[column]:.{digits}f}"


def _verdict(ok: bool) -> str:
    return "holds" if ok else "fails"


def check_claims(rows: list[dict], map_set: str) -> list[Claim]:
    """The claims on ``rows`` (one map set's drives, ``map_set`` naming it for the paper's
    numbers)."""
    ld = _by_drive(rows, LETS_DRIVE)
    claims = []
    if ld:
        collision, success = rate(r["collision"] for r in ld.values()), rate(r["success"] for r in ld.values())
        paper = _paper(map_set, LETS_DRIVE)
        claims += [
            Claim(f"LeTS-Drive collision rate <= {MAX_COLLISION}", f"{collision.fmt()} (n = {collision.n})",
                  "-" if paper is None else f"{paper[0]:.3f}", _verdict(collision.mean <= MAX_COLLISION)),
            Claim(f"LeTS-Drive success rate >= {MIN_SUCCESS}", f"{success.fmt()} (n = {success.n})",
                  "-" if paper is None else f"{paper[1]:.3f}", _verdict(success.mean >= MIN_SUCCESS)),
        ]
    else:
        claims += [Claim(f"LeTS-Drive collision rate <= {MAX_COLLISION}", "-", "-", "not run"),
                   Claim(f"LeTS-Drive success rate >= {MIN_SUCCESS}", "-", "-", "not run")]
    expert = _by_drive(rows, EXPERT)
    shared = sorted(ld.keys() & expert.keys())
    texts = ("LeTS-Drive is as safe as the Decoupled expert (collision rate)",
             f"LeTS-Drive reaches the goal in <= {MAX_TIME_RATIO} x the Decoupled expert's time (same drives)",
             "LeTS-Drive brakes less often than the Decoupled expert (decelerations per drive)")
    if shared:
        a, b = rate(ld[k]["collision"] for k in shared), rate(expert[k]["collision"] for k in shared)
        claims.append(Claim(texts[0], _versus(a, b), _paper_versus(map_set, EXPERT, 0), _verdict(a.mean <= b.mean)))
        both = [k for k in shared if ld[k]["success"] and expert[k]["success"]]
        ta, tb = mean(ld[k]["time_to_goal"] for k in both), mean(expert[k]["time_to_goal"] for k in both)
        ratio = ta.mean / tb.mean if both else float("nan")
        theirs, expert_theirs = _paper(map_set, LETS_DRIVE), _paper(map_set, EXPERT)
        paper_ratio = f"{theirs[2] / expert_theirs[2]:.2f}" if theirs and expert_theirs else "-"
        claims.append(Claim(texts[1], f"{ratio:.2f} ({ta.fmt(1)} s vs {tb.fmt(1)} s, n = {len(both)})", paper_ratio,
                            _verdict(bool(both) and ratio <= MAX_TIME_RATIO)))
        da, db = mean(ld[k]["decelerations"] for k in shared), mean(expert[k]["decelerations"] for k in shared)
        claims.append(Claim(texts[2], _versus(da, db, 1), _paper_versus(map_set, EXPERT, 4, 1),
                            _verdict(da.mean < db.mean)))
    else:
        claims += [Claim(t, "-", "-", "not run") for t in texts]
    for other, name in RIVALS:
        base = _by_drive(rows, other)
        shared = sorted(ld.keys() & base.keys())
        text = f"LeTS-Drive is safer and arrives as often as {name} (collision; success)"
        if not shared:
            claims.append(Claim(text, "-", "-", "not run"))
            continue
        ca, cb = rate(ld[k]["collision"] for k in shared), rate(base[k]["collision"] for k in shared)
        sa, sb = rate(ld[k]["success"] for k in shared), rate(base[k]["success"] for k in shared)
        paper = (f"{_paper_versus(map_set, other, 0)}; {_paper_versus(map_set, other, 1)}"
                 if _paper(map_set, other) else "-")
        claims.append(Claim(text, f"{_versus(ca, cb)}; {sa.fmt()} vs {sb.fmt()}", paper,
                            _verdict(ca.mean <= cb.mean and sa.mean >= sb.mean)))
    return claims


def claims_markdown(rows: list[dict], map_set: str) -> list[str]:
    """A markdown table of :func:`check_claims`."""
    md = ["| claim | ours | paper | verdict |", "|---|---|---|---|"]
    md += [f"| {c.text} | {c.ours} | {c.paper} | {c.verdict} |" for c in check_claims(rows, map_set)]
    return md
