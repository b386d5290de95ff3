"""Compile (or load from numba's on-disk cache) every kernel before a timed run.

The first run after installation compiles the numba kernels, which takes several seconds;
later runs load them from the cache in a fraction of a second. The CLI calls
:func:`warmup` before it starts a time limit's clock so that a one-time compilation is not
charged to the user's limit (and it says so when it happens).
"""

from __future__ import annotations

import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

from hqts.model.generator import tiny_instance
from hqts.model.instance import Instance


def _tiny_fleet() -> Instance:
    """Two depots, two vehicle types (one on open routes, allowed only some clients)."""
    from hqts.model.fleet import VehicleType

    rng = np.random.default_rng(0)
    n, d = 12, 2
    xy = rng.integers(0, 10, size=(n + d, 2)).astype(float)
    dist = np.hypot(*(xy[:, None, :] - xy[None, :, :]).transpose(2, 0, 1))
    types = [
        VehicleType(2, (6.0,), 0, 0, fixed_cost=5.0, tw_late=900.0),
        VehicleType(2, (6.0,), 1, None, max_duration=400.0, allowed_clients=frozenset(range(2, 9))),
    ]
    return Instance.from_arrays(
        distance=dist, duration=None, demand=np.r_[0.0, 0.0, np.ones(n)],
        ready=np.zeros(n + d), due=np.r_[np.full(d, 1000.0), np.full(n, 500.0)],
        service=np.r_[np.zeros(d), np.ones(n)], capacity=0,
        num_vehicles=0, num_depots=d, vehicle_types=types, coords=xy,
    )  # fmt: skip


def _warm_fleet() -> None:
    """The fleet search's kernels: a few iterations, a restart, the routing phase."""
    from hqts.pipeline.solver import solve
    from hqts.pipeline.stop import MaxIterations
    from hqts.search.fleet_engine import FleetEngine
    from hqts.search.tabu import TabuParams

    inst = _tiny_fleet()
    if solve(inst, MaxIterations(3), seed=0).interrupted:
        raise KeyboardInterrupt
    engine = FleetEngine(inst, TabuParams(), np.random.default_rng(0))
    engine.run(5)
    engine.restart()


def _tabu_engine(swap_star: bool):  # type: ignore[no-untyped-def]
    from hqts.search.tabu import TabuEngine, TabuParams

    # The fixed schedule, not the adaptive draw, so that both perturbations surely run.
    params = TabuParams(adaptive_dissolve=False, swap_star=swap_star)
    return TabuEngine(tiny_instance(), [tuple(range(1, 13))], params, np.random.default_rng(0), 4)


def warm_tabu_half(fleet: bool = False) -> None:
    """The helper process's half of a cold compile: the tabu kernel.

    About half of the compile (the tabu iterations with their inlined move evaluation; with
    ``fleet``, the fleet search's tabu iterations too), and little of the other half, so
    that two processes compile at once.
    """
    engine = _tabu_engine(swap_star=False)
    engine.run(5)  # well under restart_after: no restart, no perturbation
    if fleet:
        from hqts.search.fleet_engine import FleetEngine
        from hqts.search.tabu import TabuParams

        FleetEngine(_tiny_fleet(), TabuParams(), np.random.default_rng(0)).run(5)


def _warm_other_half(fleet: bool) -> None:
    """The main process's half: construction, routers, restarts' perturbations, SWAP*.

    SWAP* was the helper's until the helper's half, measured alone, took twice as long as
    this one (about 42 s against 19 s of a 43 s cold warm-up; ``benchmarks/results/first-run/``).
    """
    from hqts.routing.classical import ClassicalRouter
    from hqts.search.construction import clarke_wright
    from hqts.search.swapstar import swap_star_descent

    inst = tiny_instance()
    clarke_wright(inst)
    clarke_wright(inst, neighbours=3)
    engine = _tabu_engine(swap_star=False)
    engine.restart()  # ruin and recreate
    engine.restart()  # route dissolution
    rng = np.random.default_rng(0)
    ClassicalRouter().route(inst, list(range(1, 6)), rng)
    ClassicalRouter().route(inst, list(range(1, 13)), rng)
    swap_star_descent(engine.problem, engine.nbrs, engine.state.arrays(), 2)
    if fleet:
        from hqts.search.fleet_engine import FleetEngine
        from hqts.search.tabu import TabuParams

        finst = _tiny_fleet()
        FleetEngine(finst, TabuParams(), np.random.default_rng(0)).restart()
        ClassicalRouter().route(finst, [2, 3, 4], rng, vehicle=0)
        ClassicalRouter().route(finst, list(range(2, 14)), rng, vehicle=0)


def tabu_kernel_cached() -> bool:
    """Whether numba's on-disk cache holds a compiled tabu kernel for this source.

    Reads the kernel's cache index (numba's private ``_cache`` API); when it cannot be
    read, says ``True``, so that the warm-up simply compiles in one process.
    """
    from hqts.search.kernels import tabu_iterations

    try:
        return bool(tabu_iterations._cache._cache_file._load_index())  # type: ignore[attr-defined]
    except Exception:  # noqa: BLE001  (any numba version without that attribute)
        return True


def _cores() -> int:
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        return os.cpu_count() or 1


def _start_helper(fleet: bool = False) -> subprocess.Popen[bytes] | None:
    """On a cold cache with a free core: compile :func:`warm_tabu_half` in a second process.

    numba compiles under a process-wide lock, so only a second process uses a second core.
    The helper imports this very package (its folder first on ``sys.path``: a checkout in
    the working directory must not shadow the installed one) and writes to the same cache.
    """
    if _cores() < 2 or os.environ.get("HQTS_WARMUP_HELPER") == "0" or tabu_kernel_cached():
        return None
    root = str(Path(__file__).resolve().parents[2])
    code = (
        f"import sys; sys.path.insert(0, {root!r}); "
        f"from hqts.pipeline.warmup import warm_tabu_half; warm_tabu_half({fleet!r})"
    )
    try:
        return subprocess.Popen(
            [sys.executable, "-c", code],
            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
        )  # fmt: skip
    except OSError:
        return None


def _wait(helper: subprocess.Popen[bytes] | None, interrupted: bool) -> None:
    if helper is None:
        return
    if interrupted:
        helper.kill()
    helper.wait()


def warmup(fleet: bool = False) -> float:
    """Run every compiled kernel once on a tiny instance; return the seconds it took.

    With ``fleet``, the fleet search's too (:mod:`hqts.search.fleet_engine`), which a
    homogeneous run never calls.

    On a cold numba cache (the first run after installation or an upgrade) a helper
    process compiles about half of the kernels (:func:`warm_tabu_half`) while this one
    compiles the other half; then the whole warm-up below runs as on a warm cache, loading
    what the helper compiled. Whatever the helper did not compile (it failed, or was
    killed) is compiled here, before the caller's clock starts. ``HQTS_WARMUP_HELPER=0``
    turns the helper off.
    """
    t0 = time.perf_counter()
    helper = _start_helper(fleet)
    done = False
    try:
        if helper is not None:
            _warm_other_half(fleet)
        done = True
    finally:
        _wait(helper, interrupted=not done)
    _warm_all(fleet)
    return time.perf_counter() - t0


def _warm_all(fleet: bool) -> None:
    """Every kernel of a run, each once (loaded from the cache where it is there)."""
    from hqts.pipeline.solver import solve
    from hqts.pipeline.stop import MaxIterations
    from hqts.routing.classical import ClassicalRouter
    from hqts.search.construction import clarke_wright

    inst = tiny_instance()
    if solve(inst, MaxIterations(3), seed=0).interrupted:
        # solve() turns Ctrl-C into an early return; here it must reach the caller, or a
        # Ctrl-C during the one-time compile would be lost and the real run go on.
        raise KeyboardInterrupt
    clarke_wright(inst, neighbours=3)  # the sparse savings of large instances
    engine = _tabu_engine(swap_star=True)
    engine.restart()  # ruin and recreate
    engine.restart()  # route dissolution
    router = ClassicalRouter()
    rng = np.random.default_rng(0)
    router.route(inst, list(range(1, 6)), rng)  # dynamic programming
    router.route(inst, list(range(1, 13)), rng)  # local search
    if fleet:
        _warm_fleet()
