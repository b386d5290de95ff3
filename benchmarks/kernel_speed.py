"""Tabu iterations per second of two source trees, side by side on the same machine.

``python benchmarks/kernel_speed.py OLD_TREE NEW_TREE`` runs each tree's ``hqts.solve`` in
its own process, alternating old and new so that machine load falls on both alike, on
RC206 (100 customers, from ``../shared``) and on a generated 1000-customer instance
(``hqts generate --customers 1000 --kind mixed --windows tight --seed 1000``), with a
fixed number of iterations, and prints the median over ``--repeats`` runs of iterations
per CPU second of the whole solve (``time.process_time``: construction, tabu search and
routing; the same work in both trees, since the runs repeat exactly). CPU time, unlike
wall-clock time, does not count the time a run waits for a core while other processes run.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
from pathlib import Path

SOLOMON = Path(__file__).resolve().parents[1].parent / "shared" / "instances" / "solomon"

_CHILD = """
import json, sys
import numpy as np
import hqts
from hqts import generate_instance  # the public API: the same in every tree
name, iterations = sys.argv[1], int(sys.argv[2])
if name == "G1000":
    inst = generate_instance(1000, "mixed", "tight", rng=np.random.default_rng(1000),
                             name="G1000").instance
else:
    inst = hqts.read_instance(name)
import time
# The same run once untimed: every compiled function it reaches (restarts, perturbation,
# routing) is loaded from numba's cache before the timed run, not during it.
hqts.solve(inst, hqts.MaxIterations(iterations), seed=1)
t0 = time.process_time()
res = hqts.solve(inst, hqts.MaxIterations(iterations), seed=1)
cpu = time.process_time() - t0
print(json.dumps({"iterations": res.iterations, "cpu_s": cpu, "distance": res.distance}))
"""


def _run(tree: Path, instance: str, iterations: int) -> dict[str, float]:
    env = dict(os.environ, PYTHONPATH=str(tree), NUMBA_NUM_THREADS="1")
    out = subprocess.run(
        [sys.executable, "-c", _CHILD, instance, str(iterations)],
        env=env, capture_output=True, text=True, check=True, cwd=tree,
    )  # fmt: skip
    return json.loads(out.stdout.strip().splitlines()[-1])


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("old", type=Path)
    p.add_argument("new", type=Path)
    p.add_argument("--repeats", type=int, default=5)
    args = p.parse_args()
    # Instances whose Clarke-Wright start fits the fleet, so that both trees run the very same
    # trajectory (R101's does not: its fleet fitting changed in 9ebf31b).
    cases = [(str(SOLOMON / "RC206.vrp"), "RC206 (100)", 6000), ("G1000", "G1000 (1000)", 1500)]
    print("| instance | iterations | old it/CPU-s (median) | new it/CPU-s (median) | new / old |")
    print("|---|---:|---:|---:|---:|")
    for instance, label, iterations in cases:
        rates: dict[str, list[float]] = {"old": [], "new": []}
        for _ in range(args.repeats):
            for key, tree in (("old", args.old), ("new", args.new)):
                r = _run(tree, instance, iterations)
                rates[key].append(r["iterations"] / r["cpu_s"])
        old, new = statistics.median(rates["old"]), statistics.median(rates["new"])
        print(f"| {label} | {iterations} | {old:.0f} | {new:.0f} | {new / old:.3f} |", flush=True)
        for key in ("old", "new"):
            print(f"<!-- {label} {key}: {', '.join(f'{x:.0f}' for x in rates[key])} -->")
    return 0


if __name__ == "__main__":
    sys.exit(main())
