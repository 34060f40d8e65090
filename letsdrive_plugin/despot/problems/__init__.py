"""Classic POMDP benchmarks for the solver, by name."""
from __future__ import annotations

from .rocksample import RockSample
from .tag import Tag
from .tiger import Tiger

PROBLEMS = {
    "rocksample-7-8": lambda: RockSample(7, 8),
    "rocksample-11-11": lambda: RockSample(11, 11),
    "tag": Tag,
    "tiger": Tiger,
}
# lambda per problem, as in the authors' mains: 0 for RockSample, 0.01 for Tag.
PRUNING = {"rocksample-7-8": 0.0, "rocksample-11-11": 0.0, "tag": 0.01, "tiger": 0.0}

__all__ = ["PROBLEMS", "PRUNING", "RockSample", "Tag", "Tiger"]
