"""``hqts solve`` on every shared optional-visits instance, each answer judged by ``hqts check``.

``python benchmarks/visits_solve.py [--limit S] [--folders pcvrptw gvrp] [--out FILE.md]``
runs, per instance of ``../shared/instances/{pcvrptw,gvrp}``, ``hqts solve X.vrp --time-limit S
--sol A.sol --json A.json --quiet`` in a child process (killed after ``S + 120`` s), then ``hqts
check X.vrp A.sol --summary --json`` in-process on the answer, and prints a Markdown table:
routes, clients served, the cost (distance + uncollected prizes) in the instance's and in
PyVRP's units (the BKS's: x10 under DIMACS for PCVRPTW, as is for GVRP's ``round``), the BKS,
the gap, the checker's verdict and the wall time of the solve. Exit code 0 when every answer
is FEASIBLE by the checker.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from bks_check import shared_instances

FOLDERS = ("pcvrptw", "gvrp")


def _bks(vrp: Path) -> float | None:
    for line in vrp.with_suffix(".sol").read_text().splitlines():
        if line.lower().startswith("cost"):
            return float(line.split()[-1])
    return None


def _check(vrp: Path, sol: Path, tmp: Path) -> dict[str, object]:
    import contextlib
    import io

    from hqts.cli import main

    out = tmp / f"{vrp.stem}.check.json"
    with contextlib.redirect_stdout(io.StringIO()):
        rc = main(["check", str(vrp), str(sol), "--summary", "--json", str(out)])
    return {"rc": rc, **(json.loads(out.read_text()) if out.exists() else {})}


def solve_one(vrp: Path, limit: float, tmp: Path) -> tuple[str, bool]:
    """One solve and its check, as a table row and whether the checker found it feasible."""
    sol, doc = tmp / f"{vrp.stem}.sol", tmp / f"{vrp.stem}.json"
    cmd = [sys.executable, "-m", "hqts", "solve", str(vrp), "--time-limit", f"{limit:g}",
           "--sol", str(sol), "--json", str(doc), "--quiet"]  # fmt: skip
    t0 = time.perf_counter()
    try:
        run = subprocess.run(cmd, capture_output=True, text=True, timeout=limit + 120)
        rc: object = run.returncode
    except subprocess.TimeoutExpired:
        rc = "timeout"
    wall = time.perf_counter() - t0
    folder = vrp.parent.name
    if not sol.exists():
        return f"| {folder} | {vrp.stem} | no answer (rc {rc}) | | | | | | | {wall:.1f} |", False
    chk = _check(vrp, sol, tmp)
    solved = json.loads(doc.read_text())
    ok = chk.get("rc") == 0 and bool(chk.get("feasible"))
    bks = _bks(vrp)
    cost = float(chk.get("cost_pyvrp_units", float("nan")))  # type: ignore[arg-type]
    gap = "" if bks is None else f"{100 * (cost - bks) / bks:.2f}"
    served = sum(len(r) for r in solved.get("routes", []))
    return (
        f"| {folder} | {vrp.stem} | {solved.get('num_routes')} | {served} | "
        f"{solved.get('cost')} | {cost:g} | {bks:g} | {gap} | "
        f"{'FEASIBLE' if ok else 'INFEASIBLE'} | {wall:.1f} |",
        ok,
    )


def warm_up(path: Path) -> None:
    """Compile the kernels once, untimed (``hqts solve --iterations 10``): a first compile
    on a busy machine can outlast a solve's time limit and its kill, and a killed compile
    leaves nothing in numba's cache."""
    target = next(path.glob("*.vrp")) if path.is_dir() else path
    cmd = [sys.executable, "-m", "hqts", "solve", str(target), "--iterations", "10", "--quiet"]
    subprocess.run(cmd, capture_output=True, timeout=1800, check=False)


def main() -> int:
    ap = argparse.ArgumentParser(description=(__doc__ or "").split("\n")[0])
    ap.add_argument("--shared", type=Path, default=shared_instances(), help="../shared/instances")
    ap.add_argument("--limit", type=float, default=10.0, help="--time-limit per solve (s)")
    ap.add_argument("--folders", nargs="+", default=list(FOLDERS))
    ap.add_argument("--out", type=Path, help="also write the table to this file")
    args = ap.parse_args()
    rows = [
        f"hqts solve --time-limit {args.limit:g}, seed 0, then hqts check of the answer",
        "",
        "| folder | instance | routes | clients served | cost (instance units) | "
        "cost (PyVRP units) | BKS | gap % | hqts check | solve wall s |",
        "|---|---|---:|---:|---:|---:|---:|---:|---|---:|",
    ]
    feasible = total = 0
    warm_up(next(iter(args.shared / f for f in args.folders)))
    with tempfile.TemporaryDirectory(prefix="visits-solve-") as d:
        for folder in args.folders:
            for vrp in sorted((args.shared / folder).glob("*.vrp")):
                row, ok = solve_one(vrp, args.limit, Path(d))
                print(row, flush=True)
                rows.append(row)
                total += 1
                feasible += ok
    rows += ["", f"{feasible} of {total} answers FEASIBLE by hqts check."]
    print(rows[-1])
    if args.out:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text("\n".join(rows) + "\n")
    return 0 if feasible == total and total else 1


if __name__ == "__main__":
    raise SystemExit(main())
