"""A worker process of the latency double: solves CQMs with HiGHS, one at a time (issue #33).

Run as ``python -m hqts.cqm.samplers.sim_worker NICENESS`` by
:mod:`hqts.cqm.samplers.sim_pool`. It lowers its own priority by ``NICENESS``, then reads
requests from stdin and writes answers to stdout, each a pickle behind its length (8 bytes,
little-endian): a request is ``(cqm_bytes, due_wall, seed)``, an answer
``("ok", (serialized_sampleset, pid))`` or ``("error", message)``. It ends at end of input
(its parent closed the pipe, or died). Its priority is lowered once HiGHS is imported; it
then writes ``("ready", pid)``.
"""

from __future__ import annotations

import os
import sys
import time
from typing import Any

from hqts.cqm.samplers.sim_pool import read_frame, write_frame

__all__ = ["main", "solve"]


def solve(payload: bytes, due_wall: float, seed: int | None) -> tuple[dict[str, Any], int]:
    """Read the model, solve it with HiGHS within the time left before the answer is due
    (:func:`time.time` ``due_wall``), and return the sample set serialized, with this pid."""
    import dimod

    from hqts.cqm.samplers.highs import HighsSampler

    cqm = dimod.ConstrainedQuadraticModel.from_file(payload)
    limit = max(0.05, due_wall - time.time())
    ss = HighsSampler().sample(cqm, time_limit_s=limit, seed=seed)
    return ss.to_serializable(), os.getpid()


def main(argv: list[str]) -> int:
    inp, out = sys.stdin.buffer, sys.stdout.buffer
    sys.stdout = sys.stderr  # the answers' pipe carries frames only
    # HiGHS and dimod are imported (above, with the package) before the priority is lowered:
    # on a loaded machine a niced start would take the first problems' time.
    import hqts.cqm.samplers.highs  # noqa: F401

    niceness = int(argv[0]) if argv else 0
    if niceness and hasattr(os, "nice"):
        os.nice(niceness)
    # Ready: the pool does not count this start in the first problem's latency.
    write_frame(out, ("ready", os.getpid()))
    while (request := read_frame(inp)) is not None:
        try:
            answer: tuple[str, object] = ("ok", solve(*request))
        except Exception as exc:  # noqa: BLE001 - handed back to the caller, who raises it
            answer = ("error", f"{type(exc).__name__}: {exc}")
        write_frame(out, answer)
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
