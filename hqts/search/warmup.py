"""Compile (or load from numba's on-disk cache) every kernel before a timed run.

The first run after installation compiles the numba kernels, which takes several seconds;
later runs load them from the cache in a fraction of a second. The CLI calls
:func:`warmup` before it starts a time limit's clock so that a one-time compilation is not
charged to the user's limit (and it says so when it happens).
"""

from __future__ import annotations

import time

import numpy as np

from hqts.instance import Instance


def _tiny() -> Instance:
    return Instance(
        name="warmup",
        coords=[
            (0, 0),
            (1, 0),
            (2, 0),
            (2, 1),
            (1, 1),
            (0, 1),
            (3, 3),
            (4, 1),
            (1, 4),
            (2, 2),
            (3, 0),
            (0, 3),
            (4, 4),
        ],  # fmt: skip
        demand=[0, *([1] * 12)],
        ready=[0, *([0] * 12)],
        due=[1000, *([500] * 12)],
        service=[0, *([1] * 12)],
        capacity=5,
        num_vehicles=4,
    )


def warmup() -> float:
    """Run every compiled kernel once on a tiny instance; return the seconds it took."""
    from hqts.routing.classical import ClassicalRouter
    from hqts.solver import solve
    from hqts.stop import MaxIterations

    t0 = time.perf_counter()
    inst = _tiny()
    solve(inst, MaxIterations(3), seed=0)
    router = ClassicalRouter()
    rng = np.random.default_rng(0)
    router.route(inst, list(range(1, 6)), rng)  # dynamic programming
    router.route(inst, list(range(1, 13)), rng)  # local search
    return time.perf_counter() - t0
