"""Timeline of one cold warm-up: how long the main process's half takes, how long it then
waits for the helper's, and how long the whole warm-up (loading both) takes after that.

Run it with an empty cache folder, from the tree to time (``fleet`` adds the fleet
kernels)::

    rm -rf /tmp/nbc
    NUMBA_CACHE_DIR=/tmp/nbc PYTHONPATH=$PWD python benchmarks/first_run_timeline.py [fleet]
"""

from __future__ import annotations

import sys
import time
from collections.abc import Callable
from typing import Any


def _timed(marks: dict[str, float], name: str, fn: Callable[..., Any]) -> Callable[..., Any]:
    def run(*args: Any, **kwargs: Any) -> Any:
        t = time.perf_counter()
        out = fn(*args, **kwargs)
        marks[name] = time.perf_counter() - t
        return out

    return run


def main() -> None:
    t0 = time.perf_counter()
    import hqts.pipeline.warmup as w

    imported = time.perf_counter() - t0
    marks: dict[str, float] = {}
    w._warm_other_half = _timed(marks, "main_half", w._warm_other_half)  # type: ignore[method-assign]
    w._wait = _timed(marks, "helper_extra_wait", w._wait)  # type: ignore[method-assign]
    w._warm_all = _timed(marks, "warm_all", w._warm_all)  # type: ignore[method-assign]
    total = w.warmup(fleet=len(sys.argv) > 1)
    parts = "  ".join(f"{k} {v:.1f}" for k, v in marks.items())
    print(f"import {imported:.1f}  total {total:.1f}  {parts}")


if __name__ == "__main__":
    main()
