"""Scaling of HQTS on generated instances of 200, 400 and 1000 customers (issue #5).

For each size: generate a mixed, tight-window instance with the project's own generator
(seeded, feasible by construction), run HQTS (classical router) and PyVRP side by side on
it with the same time limit, and report

* when HQTS had its first feasible solution (seconds and share of the time limit),
* whether the time limit held (HQTS wall-clock return time, limit + 1 s allowed),
* tabu iterations per second,
* each solver's distance and its gap to the best distance found by either solver.

Usage::

    python benchmarks/scaling.py --sizes 200,400,1000 --time-limit 60 --out benchmarks/results

Writes ``scaling.csv`` and ``scaling.md`` into ``--out`` and prints the table.
"""

from __future__ import annotations

import argparse
import csv
import io
import sys
import time
from pathlib import Path

import numpy as np

from hqts.atomic import atomic_write_text
from hqts.baselines import get_baseline
from hqts.experiments.runinfo import write_run_info
from hqts.generator import generate_instance
from hqts.solver import solve
from hqts.stop import MaxRuntime


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--sizes", default="200,400,1000")
    ap.add_argument("--time-limit", type=float, default=60.0)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--peer", default="pyvrp", help="baseline run beside HQTS ('' for none)")
    ap.add_argument("--out", default="benchmarks/results")
    args = ap.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    rows = []
    for n in (int(s) for s in args.sizes.split(",")):
        gen = generate_instance(
            n, "mixed", "tight", rng=np.random.default_rng(args.seed), name=f"G{n}-s{args.seed}"
        )
        inst = gen.instance
        t0 = time.perf_counter()
        res = solve(inst, MaxRuntime(args.time_limit), seed=args.seed)
        wall = time.perf_counter() - t0
        first = res.history[0][0] if res.history else float("nan")
        peer_dist = float("nan")
        if args.peer:
            peer = get_baseline(args.peer)(inst, args.time_limit, seed=args.seed)
            peer_dist = peer.distance if peer.feasible else float("nan")
        best = np.nanmin([res.distance if res.feasible else np.nan, peer_dist])
        rows.append(
            {
                "customers": n,
                "vehicles": inst.num_vehicles,
                "time_limit_s": args.time_limit,
                "hqts_first_feasible_s": round(first, 3),
                "first_feasible_share_pct": round(100 * first / args.time_limit, 2),
                "hqts_return_s": round(wall, 2),
                "limit_held": wall <= args.time_limit + 1.0,
                "iterations": res.iterations,
                "iterations_per_s": round(res.iterations / max(res.stats.tabu_s, 1e-9), 1),
                "hqts_distance": round(res.distance, 1),
                "hqts_routes": res.num_routes,
                "hqts_feasible": res.feasible,
                f"{args.peer or 'peer'}_distance": round(peer_dist, 1),
                "hqts_gap_to_best_pct": round(100 * (res.distance - best) / best, 2),
                f"{args.peer or 'peer'}_gap_to_best_pct": round(100 * (peer_dist - best) / best, 2),
            }
        )
        print(rows[-1], flush=True)
    keys = list(rows[0])
    # Written beside the target and moved onto it: an interrupted run keeps the old file.
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=keys)
    w.writeheader()
    w.writerows(rows)
    atomic_write_text(out / "scaling.csv", buf.getvalue())
    md = ["| " + " | ".join(keys) + " |", "|" + "---|" * len(keys)]
    md += ["| " + " | ".join(str(r[k]) for k in keys) + " |" for r in rows]
    atomic_write_text(
        out / "scaling.md",
        f"# Scaling (generated mixed/tight instances, seed {args.seed})\n\n" + "\n".join(md) + "\n",
    )
    write_run_info(out, extra={"experiment": "scaling", **vars(args)}, name="run_scaling.json")
    print("\n".join(md))
    return 0


if __name__ == "__main__":
    sys.exit(main())
