"""Scaling of HQTS on generated instances (issues #5 and #14), each run in its own process.

For each size: write the instance that ``hqts generate --customers N --seed S`` writes
(mixed layout, tight windows, feasible by construction), then run, each in a fresh Python
process,

* ``hqts solve FILE --time-limit T --seed S --json ...`` exactly as a user would (the time
  limit covers the whole command: start-up, reading, construction, search), and
* PyVRP on the same instance with the same limit and seed (``--peer ''``: none),

and report

* when HQTS had its first feasible solution: on the solver's clock (``history[0]`` of the
  JSON, from the start of ``solve``) and since the process started (reading included),
* when the command returned (wall clock of the whole process; the limit holds when this is
  at most the limit + 1 s),
* the process's peak memory (``ru_maxrss``),
* tabu iterations and iterations per second of search time (``stats.tabu_s``),
* each solver's distance and its gap to the better of the two.

Usage::

    python benchmarks/scaling.py --sizes 1000,5000 --time-limit 30 --out benchmarks/results/scaling
    python benchmarks/scaling.py ... --source OTHER_TREE   # the same runs on another checkout

Writes ``scaling.csv``, ``scaling.md`` and ``run.json`` into ``--out`` and prints the table.
"""

from __future__ import annotations

import argparse
import csv
import io
import json
import math
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from hqts.base.atomic import atomic_write_text
from hqts.experiments.runinfo import write_run_info

ROOT = Path(__file__).resolve().parents[1]

# Runs argv[1:] as `hqts ...` in this process and prints, as JSON, when the last solve()
# started (seconds since this process started) and the peak resident memory.
_HQTS_CHILD = """
import time
t0 = time.perf_counter()
# hqts.cli first, as the `hqts` console script does: its import starts the clock of
# --time-limit. Imported after hqts.pipeline.solver (numpy, numba: about 0.5 s), the clock would
# start late, and the return time measured here would hold 0.5 s that a user's run spends
# inside its limit.
from hqts.cli import main
import json, resource, sys
import hqts
import hqts.pipeline.solver
started = []
_solve = hqts.pipeline.solver.solve
def solve(*args, **kwargs):
    started.append(time.perf_counter() - t0)
    return _solve(*args, **kwargs)
hqts.pipeline.solver.solve = solve
sys.argv = ["hqts", *sys.argv[1:]]
try:
    code = main()
except SystemExit as exc:
    code = exc.code
rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
print(json.dumps({"code": code, "solve_started_s": started[-1] if started else None,
                  "peak_mb": rss, "hqts": hqts.__file__}))
"""

_PEER_CHILD = """
import json, resource, sys
from hqts.baselines import get_baseline
from hqts.io import read_instance
inst = read_instance(sys.argv[2])
res = get_baseline(sys.argv[1])(inst, float(sys.argv[3]), seed=int(sys.argv[4]))
rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
print(json.dumps({"distance": res.distance if res.feasible else None, "peak_mb": rss}))
"""


def _run(code: str, args: list[str], source: Path, timeout: float) -> tuple[dict, float]:
    """Run ``code`` with ``args`` in a fresh interpreter; its last JSON line and wall time."""
    env = {**os.environ, "PYTHONPATH": str(source)}
    t0 = time.perf_counter()
    proc = subprocess.run(
        [sys.executable, "-c", code, *args],
        env=env,
        cwd=tempfile.gettempdir(),  # `python -c` puts the working folder first on sys.path
        capture_output=True,
        text=True,
        timeout=timeout,
        check=False,
    )
    wall = time.perf_counter() - t0
    lines = [ln for ln in proc.stdout.splitlines() if ln.startswith("{")]
    if not lines:
        raise RuntimeError(f"child failed ({proc.returncode}):\n{proc.stderr[-2000:]}")
    return json.loads(lines[-1]), wall


def _generate(n: int, seed: int, folder: Path) -> Path:
    path = folder / f"G{n}-s{seed}.vrp"
    subprocess.run(
        [sys.executable, "-m", "hqts", "generate", "--customers", str(n), "--seed", str(seed),
         "-o", str(path)],
        env={**os.environ, "PYTHONPATH": str(ROOT)},
        cwd=tempfile.gettempdir(),
        check=True,
        capture_output=True,
    )  # fmt: skip
    return path


def _vehicles(path: Path) -> int:
    for line in path.read_text().splitlines():
        if line.upper().startswith("VEHICLES"):
            return int(line.split(":")[1])
    return -1


def _gap(x: float, best: float) -> float:
    return round(100 * (x - best) / best, 2) if math.isfinite(x) and best > 0 else math.nan


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--sizes", default="1000,5000")
    ap.add_argument("--time-limit", type=float, default=30.0)
    ap.add_argument("--seed", type=int, default=3, help="generator and solver seed")
    ap.add_argument("--peer", default="pyvrp", help="baseline run beside HQTS ('' for none)")
    ap.add_argument("--source", type=Path, default=ROOT, help="the hqts tree to run")
    ap.add_argument("--out", default="benchmarks/results/scaling")
    args = ap.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    limit = args.time_limit
    timeout = 3 * limit + 120
    peer = args.peer or "peer"
    rows = []
    # Load (or compile, once) the source's numba kernels before anything is timed.
    subprocess.run(
        [sys.executable, "-m", "hqts", "solve", "--iterations", "1", "--quiet"],
        env={**os.environ, "PYTHONPATH": str(args.source.resolve())},
        cwd=tempfile.gettempdir(),
        check=True,
        capture_output=True,
    )
    with tempfile.TemporaryDirectory() as tmp:
        for n in (int(s) for s in args.sizes.split(",")):
            path = _generate(n, args.seed, Path(tmp))
            js = Path(tmp) / f"G{n}.json"
            child, wall = _run(
                _HQTS_CHILD,
                ["solve", str(path), "--time-limit", str(limit), "--seed", str(args.seed),
                 "--quiet", "--json", str(js)],
                args.source.resolve(), timeout,
            )  # fmt: skip
            if not Path(child["hqts"]).resolve().is_relative_to(args.source.resolve()):
                raise RuntimeError(f"the child ran {child['hqts']}, not {args.source}")
            doc = json.loads(js.read_text())
            hist = doc.get("history") or []
            first = hist[0]["elapsed_s"] if hist else math.nan
            stats = doc["stats"]
            dist = doc["distance"] if doc["feasible"] else math.nan
            peer_dist, peer_wall, peer_mb = math.nan, math.nan, math.nan
            if args.peer:
                res, peer_wall = _run(
                    _PEER_CHILD, [args.peer, str(path), str(limit), str(args.seed)], ROOT, timeout
                )
                peer_dist = math.nan if res["distance"] is None else res["distance"]
                peer_mb = res["peak_mb"]
            best = min((x for x in (dist, peer_dist) if math.isfinite(x)), default=math.nan)
            start = child["solve_started_s"] or 0.0
            rows.append(
                {
                    "customers": n,
                    "vehicles": _vehicles(path),
                    "time_limit_s": limit,
                    "hqts_first_feasible_s": round(first, 2),
                    "hqts_first_feasible_since_start_s": round(start + first, 2),
                    "hqts_return_s": round(wall, 2),
                    "limit_held": wall <= limit + 1.0,
                    "hqts_peak_mb": round(child["peak_mb"]),
                    "construction_s": round(stats["construction_s"], 2),
                    "iterations": doc["iterations"],
                    "iterations_per_s": round(doc["iterations"] / max(stats["tabu_s"], 1e-9), 1),
                    "hqts_distance": round(dist, 1),
                    "hqts_routes": doc["num_routes"],
                    f"{peer}_distance": round(peer_dist, 1),
                    f"{peer}_return_s": round(peer_wall, 2),
                    f"{peer}_peak_mb": round(peer_mb) if math.isfinite(peer_mb) else math.nan,
                    "hqts_gap_to_best_pct": _gap(dist, best),
                    f"{peer}_gap_to_best_pct": _gap(peer_dist, best),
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
    title = (
        f"# Scaling (hqts generate --customers N --seed {args.seed}; "
        f"--time-limit {limit:g}; source {args.source})"
    )
    atomic_write_text(out / "scaling.md", title + "\n\n" + "\n".join(md) + "\n")
    write_run_info(
        out, extra={"experiment": "scaling", **{k: str(v) for k, v in vars(args).items()}}
    )
    print("\n".join(md))
    return 0


if __name__ == "__main__":
    sys.exit(main())
