"""What benchmarks/fleet_check.py and benchmarks/visits_check.py share: where the shared
instances are, and one in-process ``hqts check --summary --json`` of an instance's BKS."""

from __future__ import annotations

import contextlib
import io
import json
import time
from pathlib import Path


def shared_instances() -> Path:
    """``../shared/instances`` beside the checkout (or one level up, from a worktree)."""
    here = Path(__file__).resolve()
    for up in here.parents[1:3]:
        if (up.parent / "shared" / "instances").is_dir():
            return up.parent / "shared" / "instances"
    return here.parents[1].parent / "shared" / "instances"


def check_one(vrp: Path, tmp: Path) -> dict[str, object]:
    """One ``hqts check --summary --json`` run; its exit code, verdict and timing."""
    from hqts.cli import main

    out = tmp / f"{vrp.stem}.json"
    t0 = time.perf_counter()
    with contextlib.redirect_stdout(io.StringIO()):
        rc = main(["check", str(vrp), str(vrp.with_suffix(".sol")), "--summary", "--json",
                   str(out)])  # fmt: skip
    seconds = time.perf_counter() - t0
    doc = json.loads(out.read_text()) if out.exists() else {}
    return {"rc": rc, "doc": doc, "seconds": seconds}
