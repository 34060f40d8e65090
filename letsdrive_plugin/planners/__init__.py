"""Planners by name.  Each module is imported only when its planner is asked for."""
from __future__ import annotations

from importlib import import_module

from sumo_scenarios import UserError

from .base import Command, Observation, Planner, Task

PLANNERS = {
    "nh-porca": ("letsdrive_plugin.planners.nh_porca", "NHPorca"),
}


def make_planner(name: str) -> Planner:
    """A fresh planner with its default configuration."""
    if name not in PLANNERS:
        raise UserError(f"unknown planner {name!r}; known planners: {', '.join(PLANNERS)}")
    module, cls = PLANNERS[name]
    return getattr(import_module(module), cls)()


__all__ = ["Command", "Observation", "PLANNERS", "Planner", "Task", "make_planner"]
