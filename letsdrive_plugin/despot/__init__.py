"""DESPOT belief-tree search behind a small, batched POMDP interface (no driving here)."""
from .belief import ParticleBelief
from .model import POMDP, RolloutTrace, StateTable
from .solver import Despot, DespotConfig, Guidance, SearchResult, SearchStats

__all__ = ["Despot", "DespotConfig", "Guidance", "POMDP", "ParticleBelief", "RolloutTrace", "SearchResult", "SearchStats", "StateTable"]
