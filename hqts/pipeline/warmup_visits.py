"""Compile (or load) the optional-visits kernels before a timed run (issue 29).

Beside :mod:`hqts.pipeline.warmup` (the coordinator's), so that the fleet search's optional
moves (:mod:`hqts.search.optional_moves`) are not compiled inside a user's time limit.
"""

from __future__ import annotations

import time

from hqts.pipeline.solver import solve
from hqts.pipeline.solver_visits import tiny_visits_instance
from hqts.pipeline.stop import MaxIterations


def warmup_visits() -> float:
    """Compile (or load) the optional moves with a short solve; return the seconds."""
    t0 = time.perf_counter()
    if solve(tiny_visits_instance(), MaxIterations(3), seed=0).interrupted:
        raise KeyboardInterrupt
    return time.perf_counter() - t0
