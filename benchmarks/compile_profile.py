"""Where the first run's compilation goes: every numba compile of one cold ``hqts solve``.

``python benchmarks/compile_profile.py [--what warmup|demo|cli] [--top N]`` points numba's cache
at an empty temporary folder (``NUMBA_CACHE_DIR``, so nothing is loaded from a cache), runs
the warm-up (``--what warmup``), the demo's solve alone (``demo``: 5 s is replaced by 3000
iterations, enough to reach every kernel of the run), both as ``hqts solve`` does (``cli``) or
what the warm-up's helper process compiles (``helper``),
and prints one row per compiled specialisation: the function, its argument types, its own
CPU seconds (the time of functions compiled inside it subtracted) and its inclusive seconds,
then the functions compiled more than once and the totals. Caching's writes are timed apart
(and included in the compile). A helper process of the warm-up is not timed: see the wall
time.
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
from collections import Counter
from dataclasses import dataclass, field


@dataclass
class _Compile:
    name: str
    args: str
    inclusive_s: float = 0.0
    children_s: float = 0.0
    save_s: float = 0.0
    phase: str = ""


@dataclass
class _Recorder:
    rows: list[_Compile] = field(default_factory=list)
    stack: list[_Compile] = field(default_factory=list)
    phase: str = ""


def _install(rec: _Recorder) -> None:
    """Wrap ``Dispatcher.compile`` and the cache's ``save_overload`` with timers."""
    from numba.core import caching, dispatcher

    compile_ = dispatcher.Dispatcher.compile
    save = caching.Cache.save_overload

    def timed_compile(self, sig):  # type: ignore[no-untyped-def]
        if tuple(sig.args if hasattr(sig, "args") else sig) in self.overloads:
            return compile_(self, sig)
        row = _Compile(self.py_func.__qualname__, str(sig), phase=rec.phase)
        row.name = f"{self.py_func.__module__.rsplit('.', 1)[-1]}.{row.name}"
        rec.stack.append(row)
        t0 = time.process_time()
        try:
            return compile_(self, sig)
        finally:
            row.inclusive_s = time.process_time() - t0
            rec.stack.pop()
            if rec.stack:
                rec.stack[-1].children_s += row.inclusive_s
            rec.rows.append(row)

    def timed_save(self, sig, data):  # type: ignore[no-untyped-def]
        t0 = time.process_time()
        try:
            return save(self, sig, data)
        finally:
            if rec.stack:
                rec.stack[-1].save_s += time.process_time() - t0

    dispatcher.Dispatcher.compile = timed_compile  # type: ignore[method-assign]
    caching.Cache.save_overload = timed_save  # type: ignore[method-assign]


def _demo_solve(iterations: int) -> None:
    from hqts.io import read_instance
    from hqts.model.generator import demo_instance_path
    from hqts.pipeline.solver import solve
    from hqts.pipeline.stop import MaxIterations

    solve(read_instance(demo_instance_path()), MaxIterations(iterations), seed=0)


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--what", choices=("warmup", "demo", "cli", "helper"), default="cli")
    p.add_argument("--iterations", type=int, default=3000)
    p.add_argument("--top", type=int, default=40)
    args = p.parse_args()
    os.environ["NUMBA_CACHE_DIR"] = tempfile.mkdtemp(prefix="hqts-nbcache-")
    import numba  # noqa: F401  (after NUMBA_CACHE_DIR: numba reads it at import)

    rec = _Recorder()
    _install(rec)
    t0, c0 = time.perf_counter(), time.process_time()
    if args.what == "helper":
        # The two-process warm-up of the `compile` experiment did not land
        # (benchmarks/results/first-run/README.md); prof_helper.txt was made on that branch.
        sys.exit("--what helper: the warm-up's helper process is not in this tree")
    if args.what in ("warmup", "cli"):
        from hqts.pipeline.warmup import warmup

        rec.phase = "warmup"
        warmup()
    if args.what in ("demo", "cli"):
        rec.phase = "demo"
        _demo_solve(args.iterations)
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    for r in rec.rows:
        r.own = r.inclusive_s - r.children_s  # type: ignore[attr-defined]
    rows = sorted(rec.rows, key=lambda r: -r.own)  # type: ignore[attr-defined]
    print(f"{'own s':>7} {'incl s':>7} {'save s':>6}  phase   function(args)")
    for r in rows[: args.top]:
        print(
            f"{r.own:7.2f} {r.inclusive_s:7.2f} {r.save_s:6.2f}  {r.phase:7s} "  # type: ignore[attr-defined]
            f"{r.name}{r.args[:110]}"
        )
    counts = Counter(r.name for r in rec.rows)
    twice = {n: c for n, c in counts.items() if c > 1}
    print("\ncompiled more than once:", twice or "none")
    for n in twice:
        for r in rec.rows:
            if r.name == n:
                print(f"  {n}{r.args}")
    total_own = sum(r.own for r in rec.rows)  # type: ignore[attr-defined]
    save = sum(r.save_s for r in rec.rows)
    by_phase = Counter()
    for r in rec.rows:
        by_phase[r.phase] += r.own  # type: ignore[attr-defined]
    print(
        f"\n{len(rec.rows)} specialisations of {len(counts)} functions; compile {total_own:.1f} s "
        f"(of which cache writes {save:.1f} s); by phase "
        + ", ".join(f"{k} {v:.1f} s" for k, v in by_phase.items())
        + f"; this process: CPU {cpu:.1f} s, wall {wall:.1f} s"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
