"""``hqts solve --workers 2`` against ``--workers 1`` and PyVRP on the same two cores.

The measurement of issue 31, "Every core": on a 2-core machine with nothing else running,
for each instance, one after the other,

1. ``hqts solve --workers 1`` (one core; the second is idle),
2. ``hqts solve --workers 2`` (both cores),
3. PyVRP given the same two cores: seeds 1 and 2 side by side (``hqts bench --solvers pyvrp
   --seeds 1,2 --jobs 2``), the better of the two per instance,

all with the same time limit and, for hqts, the same seed; every answer re-checked by the
independent checker (``hqts solve`` checks its own; ``hqts bench`` re-checks PyVRP's). Each
row records the 1-minute load average (``/proc/loadavg``) before it ran: a load above the
solver's own processes means the machine was shared and the row is not a clean measurement.

Full measurement (about 12 x (180 + 180 + 180) s = 1.8 h; do not run on a shared machine)::

    python benchmarks/workers.py --out benchmarks/results/workers-gh1000-180s

The small check of the branch (one pair, no PyVRP)::

    python benchmarks/workers.py --names R2_10_1 --time-limit 60 --no-pyvrp \\
        --out benchmarks/results/workers

Writes ``OUT/runs.csv`` (one row per run) and ``OUT/table.md`` (gap per instance, means per
family and overall). Runs already in ``runs.csv`` are not run again.
"""

from __future__ import annotations

import argparse
import csv
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
#: ``../shared/instances/gh1000`` beside the checkout (or beside the ``wt/`` folder of a worktree).
GH1000 = next(
    (up / "shared" / "instances" / "gh1000" for up in (ROOT.parent, ROOT.parent.parent)
     if (up / "shared" / "instances").is_dir()),
    ROOT.parent / "shared" / "instances" / "gh1000",
)  # fmt: skip
#: The issue's 12: ``_10_1`` and ``_10_2`` of each family.
NAMES = [f"{fam}_10_{k}" for fam in ("C1", "C2", "R1", "R2", "RC1", "RC2") for k in (1, 2)]
FIELDS = ["instance", "arm", "seed", "time_limit", "distance", "routes", "feasible", "bks",
          "gap_pct", "iterations", "runtime_s", "load_before", "note"]  # fmt: skip


def _env() -> dict[str, str]:
    """This checkout first on the path, so that the runs measure this tree."""
    return {
        **os.environ,
        "PYTHONPATH": os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")]),
    }


def load() -> float:
    """The 1-minute load average."""
    return float(Path("/proc/loadavg").read_text().split()[0])


def run_hqts(path: Path, workers: int, limit: float, seed: int) -> dict[str, object]:
    """One ``hqts solve`` run; its row."""
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "r.json"
        cmd = [sys.executable, "-m", "hqts", "solve", str(path), "--time-limit", f"{limit:g}",
               "--seed", str(seed), "--workers", str(workers), "--quiet",
               "--json", str(out)]  # fmt: skip
        before = load()
        proc = subprocess.run(cmd, capture_output=True, text=True, timeout=limit + 300, env=_env())
        if not out.exists():
            return {"note": f"exit {proc.returncode}: {proc.stderr.strip()[-200:]}",
                    "load_before": before}  # fmt: skip
        doc = json.loads(out.read_text())
    par = doc.get("parallel") or {}
    note = (
        f"per worker {par.get('iterations')}, exchanges {par.get('exchanges')}, "
        f"elites taken {par.get('received')}, lost {par.get('lost')}"
        if par
        else ""
    )
    return {
        "distance": doc["distance"], "routes": doc["num_routes"], "feasible": doc["feasible"],
        "bks": doc["bks"], "gap_pct": doc["gap_pct"], "iterations": doc["iterations"],
        "runtime_s": doc["runtime_s"], "load_before": before, "note": note,
    }  # fmt: skip


def run_pyvrp(paths: list[Path], limit: float, out: Path) -> list[dict[str, object]]:
    """PyVRP, seeds 1 and 2 side by side on the two cores, for every instance; the better
    seed's row per instance."""
    csv_path = out / "pyvrp.csv"
    before = load()
    cmd = [sys.executable, "-m", "hqts", "bench", *map(str, paths), "--solvers", "pyvrp",
           "--seeds", "1,2", "--jobs", "2", "--time-limit", f"{limit:g}", "--quiet",
           "--out", str(csv_path)]  # fmt: skip
    subprocess.run(cmd, check=False, timeout=len(paths) * (limit + 120) + 600, env=_env())
    best: dict[str, dict[str, object]] = {}
    with csv_path.open() as fh:
        for row in csv.DictReader(fh):
            if row["feasible"] != "True" or not row["distance"]:
                continue
            have = best.get(row["instance"])
            if have is None or float(row["distance"]) < float(str(have["distance"])):
                best[row["instance"]] = {
                    "instance": row["instance"], "arm": "pyvrp best of 2", "seed": row["seed"],
                    "time_limit": limit, "distance": row["distance"], "routes": row["routes"],
                    "feasible": True, "bks": row["bks"], "gap_pct": row["gap_pct"],
                    "iterations": "", "runtime_s": row["runtime_s"], "load_before": before,
                    "note": "seeds 1,2 side by side (--jobs 2)",
                }  # fmt: skip
    return list(best.values())


def table(rows: list[dict[str, str]]) -> str:
    """Markdown: gap per instance and arm, and the means."""
    arms = sorted({r["arm"] for r in rows}, key=lambda a: (a.startswith("pyvrp"), a))
    names = sorted({r["instance"] for r in rows})
    gap = {(r["instance"], r["arm"]): r["gap_pct"] for r in rows}
    its = {(r["instance"], r["arm"]): r["iterations"] for r in rows}
    lines = ["| instance | " + " | ".join(arms) + " |", "|---|" + "---:|" * len(arms)]
    for n in names:
        cells = [f"{gap.get((n, a), '')} % ({its.get((n, a), '') or '-'} it.)" for a in arms]
        lines.append(f"| {n} | " + " | ".join(cells) + " |")
    means = []
    for a in arms:
        vals = [float(gap[(n, a)]) for n in names if gap.get((n, a)) not in (None, "")]
        means.append(f"**{sum(vals) / len(vals):.2f} %** ({len(vals)})" if vals else "-")
    lines.append("| mean | " + " | ".join(means) + " |")
    return "\n".join(lines) + "\n"


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--dir", type=Path, default=GH1000)
    p.add_argument("--names", default=",".join(NAMES), help="comma-separated instance names")
    p.add_argument("--time-limit", type=float, default=180.0)
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--no-pyvrp", action="store_true")
    p.add_argument("--out", type=Path, required=True)
    args = p.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    runs = args.out / "runs.csv"
    rows: list[dict[str, str]] = []
    if runs.exists():
        with runs.open() as fh:
            rows = list(csv.DictReader(fh))
    done = {(r["instance"], r["arm"]) for r in rows}
    paths = [args.dir / f"{n}.vrp" for n in args.names.split(",")]
    for path in paths:
        for workers in (1, 2):
            arm = f"hqts --workers {workers}"
            if (path.stem, arm) in done:
                continue
            t0 = time.time()
            row = {"instance": path.stem, "arm": arm, "seed": args.seed,
                   "time_limit": args.time_limit, **run_hqts(path, workers, args.time_limit,
                                                            args.seed)}  # fmt: skip
            rows.append({k: str(row.get(k, "")) for k in FIELDS})
            _write(runs, rows)
            took = time.time() - t0
            print(f"{path.stem} {arm}: gap {row.get('gap_pct')} % ({took:.0f} s, "
                  f"load before {row['load_before']})", flush=True)  # fmt: skip
    if not args.no_pyvrp and not any(r["arm"].startswith("pyvrp") for r in rows):
        for row in run_pyvrp(paths, args.time_limit, args.out):
            rows.append({k: str(row.get(k, "")) for k in FIELDS})
        _write(runs, rows)
    (args.out / "table.md").write_text(table(rows))
    print(table(rows))
    return 0


def _write(path: Path, rows: list[dict[str, str]]) -> None:
    with path.open("w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=FIELDS)
        w.writeheader()
        w.writerows(rows)


if __name__ == "__main__":
    sys.exit(main())
