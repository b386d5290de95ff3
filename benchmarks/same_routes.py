"""Fingerprint the routes of fixed-seed, iteration-limited runs, to show a refactor changes nothing.

``python benchmarks/same_routes.py record OUT.json`` solves R101, RC206 and C204 (from
``../shared/instances/solomon``) and one generated 400-customer instance (``hqts generate
--customers 400 --kind mixed --windows tight``, generator seed 400) for seeds 1-3 with
``--iterations 20000``, and writes every run's distance and routes. ``compare A.json
B.json`` exits 1 unless the two files hold the same routes for every run. A run is a
function of its seed and iteration count only (README, "Reproducible"), so any difference
is a change of behaviour.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

import hqts
from hqts import generate_instance  # the public API, so the script runs against any tree

SOLOMON = Path(__file__).resolve().parents[1].parent / "shared" / "instances" / "solomon"
SEEDS = (1, 2, 3)
ITERATIONS = 20_000


def _instances() -> list[hqts.Instance]:
    out = [hqts.read_instance(SOLOMON / f"{name}.vrp") for name in ("R101", "RC206", "C204")]
    gen = generate_instance(400, "mixed", "tight", rng=np.random.default_rng(400), name="G400")
    out.append(gen.instance)
    return out


def record(path: Path, iterations: int) -> None:
    runs = []
    for inst in _instances():
        for seed in SEEDS:
            t0 = time.perf_counter()
            res = hqts.solve(inst, hqts.MaxIterations(iterations), seed=seed)
            runs.append(
                {
                    "instance": inst.name,
                    "seed": seed,
                    "iterations": res.iterations,
                    "distance": res.distance,
                    "routes": [list(r) for r in res.routes],
                }
            )
            print(
                f"{inst.name:8s} seed {seed}  {res.distance:10.1f}  {len(res.routes):3d} routes"
                f"  {time.perf_counter() - t0:6.1f} s",
                flush=True,
            )
    path.write_text(json.dumps({"iterations": iterations, "runs": runs}, indent=1) + "\n")


def compare(a: Path, b: Path) -> int:
    ra = {(r["instance"], r["seed"]): r for r in json.loads(a.read_text())["runs"]}
    rb = {(r["instance"], r["seed"]): r for r in json.loads(b.read_text())["runs"]}
    bad = 0
    for key in sorted(ra.keys() | rb.keys()):
        x, y = ra.get(key), rb.get(key)
        same = x is not None and y is not None and x["routes"] == y["routes"]
        bad += not same
        dx = "-" if x is None else f"{x['distance']:.1f}"
        dy = "-" if y is None else f"{y['distance']:.1f}"
        print(f"{key[0]:8s} seed {key[1]}  {dx:>10s}  {dy:>10s}  {'same' if same else 'DIFFERENT'}")
    print(f"{len(ra.keys() | rb.keys()) - bad} same, {bad} different")
    return 1 if bad else 0


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = p.add_subparsers(dest="cmd", required=True)
    r = sub.add_parser("record")
    r.add_argument("out", type=Path)
    r.add_argument("--iterations", type=int, default=ITERATIONS)
    c = sub.add_parser("compare")
    c.add_argument("a", type=Path)
    c.add_argument("b", type=Path)
    args = p.parse_args()
    if args.cmd == "record":
        record(args.out, args.iterations)
        return 0
    return compare(args.a, args.b)


if __name__ == "__main__":
    sys.exit(main())
