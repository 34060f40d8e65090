"""Planners by name.  Each module is imported only when its planner is asked for."""
from __future__ import annotations

from importlib import import_module

from sumo_scenarios import UserError

from ..settings import parse_settings
from .base import Command, Observation, Planner, Task

PLANNERS = {
    "nh-porca": ("letsdrive_plugin.planners.nh_porca", "NHPorca"),
    "decoupled-pomdp": ("letsdrive_plugin.planners.pomdp", "decoupled"),
    "joint-pomdp": ("letsdrive_plugin.planners.pomdp", "joint"),
    "lets-drive": ("letsdrive_plugin.planners.lets_drive", "lets_drive"),
    "lets-drive-prior": ("letsdrive_plugin.planners.lets_drive", "prior_only"),
    "lets-drive-value": ("letsdrive_plugin.planners.lets_drive", "value_only"),
    "lets-drive-imitation": ("letsdrive_plugin.planners.lets_drive", "imitation"),
}


# Planners that search and so take a budget: ``trials`` (reproducible) or ``time`` (CPU s).
SEARCH_PLANNERS = ("decoupled-pomdp", "joint-pomdp", "lets-drive", "lets-drive-prior", "lets-drive-value")
# Planners that run the networks and so take a ``checkpoint`` (a folder from ``letsdrive train``).
NET_PLANNERS = ("lets-drive", "lets-drive-prior", "lets-drive-value", "lets-drive-imitation")
# Planners whose search takes the value net's bounds, and so a ``value_depth``.
VALUE_PLANNERS = ("lets-drive", "lets-drive-value")


def make_planner(name: str, **config) -> Planner:
    """A fresh planner; ``config`` overrides fields of its configuration dataclass."""
    if name not in PLANNERS:
        raise UserError(f"unknown planner {name!r}; known planners: {', '.join(PLANNERS)}")
    module, factory = PLANNERS[name]
    try:
        return getattr(import_module(module), factory)(**config)
    except UserError:
        raise
    except (TypeError, ValueError) as exc:
        raise UserError(f"bad configuration for planner {name}: {exc}") from None


def planner_options(name: str, trials: int | None = None, time: float | None = None,
                    checkpoint: str | None = None, value_depth: int | None = None, motion: str | None = None) -> dict:
    """The options of planner ``name`` for a trial budget, a CPU-time budget (s per decision),
    the pedestrians' motion inside the tree, a networks' checkpoint and the value net's
    shallowest depth, refusing those the planner does not take."""
    options = {k: v for k, v in (("trials", trials), ("time", time), ("motion_model", motion)) if v is not None}
    if options and name not in SEARCH_PLANNERS:
        raise UserError(f"--trials/--budget/--motion apply to the search planners ({', '.join(SEARCH_PLANNERS)}), "
                        f"not {name}")
    if checkpoint is not None:
        if name not in NET_PLANNERS:
            raise UserError(f"--checkpoint applies to the planners with networks ({', '.join(NET_PLANNERS)}), not {name}")
        options["checkpoint"] = checkpoint
    if value_depth is not None:
        if name not in VALUE_PLANNERS:
            raise UserError(f"--value-depth applies to {', '.join(VALUE_PLANNERS)}, not {name}")
        if value_depth < 0:
            raise UserError("--value-depth must be >= 0")
        options["value_depth"] = value_depth
    return options


def with_settings(options: dict, spec: str | None) -> dict:
    """``options`` with ``--set NAME=VALUE,...`` added (numbers, true/false, or text); a name
    that ``options`` already sets (another flag's) is refused."""
    if spec is None:
        return options
    settings = parse_settings(spec, "--set")
    if options.keys() & settings.keys():
        raise UserError(f"--set {', '.join(sorted(options.keys() & settings.keys()))}: another option sets it")
    return {**options, **settings}


__all__ = ["Command", "NET_PLANNERS", "Observation", "PLANNERS", "Planner", "SEARCH_PLANNERS", "Task", "VALUE_PLANNERS",
           "make_planner", "planner_options", "with_settings"]
