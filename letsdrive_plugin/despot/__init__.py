"""DESPOT belief-tree search behind a small, batched POMDP interface (no driving here)."""
from .belief import ParticleBelief
from .model import POMDP, StateTable
from .solver import Despot, DespotConfig, Guidance, SearchResult, SearchStats

__all__ = ["Despot", "DespotConfig", "Guidance", "POMDP", "ParticleBelief", "SearchResult", "SearchStats", "StateTable"]
