"""How the per-agent routines of the crowd step are compiled.

:data:`kernel` compiles a routine that takes arrays but never allocates without numba's
reference counting.  Numba otherwise counts a reference to every array argument of every call
(two atomic operations each, an array inside a tuple included); in the crowd step that was
about half of the time.  A kernel may call kernels and ``inline="always"`` functions only.

Compiled callers pass constants as ``int(0)``, ``bool(True)``: numba types a bare constant
argument as a literal and compiles the callee once more for each such value (a cold compile
of the four planners took 1.25x as long with them).
"""
from __future__ import annotations

from numba import njit

kernel = njit(cache=True, _nrt=False)
