"""hqts beside PyVRP on the shared optional-visits instances, in one run (issue 29).

``python benchmarks/visits_bench.py --out DIR [--pcvrptw-limit 120] [--gvrp-limit 60]
[--seed 0]`` runs, per instance, ``hqts solve X.vrp --time-limit S --sol --json`` and PyVRP
(``pyvrp.read`` of the file with its ``round_func``, ``pyvrp.solve`` with ``MaxRuntime(S)``,
:func:`hqts.baselines.pyvrp_visits.solve_pyvrp_visits`) at the same time, one child process
each (two solver processes at once, no more), and judges both answers with hqts's checker.
Instances: ``pcvrptw/`` ``_10_1`` and ``_10_2`` of each family (12), ``gvrp/`` all (14).

Costs are in the BKS's units (PyVRP's: distance + uncollected prizes, x10 under DIMACS for
PCVRPTW; as is for GVRP). Writes ``DIR/table.md`` (a row per instance, the mean gap per
folder) and ``DIR/rows.json``; prints the rows as they come.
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

PCVRPTW = [f"{fam}_10_{k}" for fam in ("C1", "C2", "R1", "R2", "RC1", "RC2") for k in (1, 2)]


def _bks(vrp: Path) -> float:
    for line in vrp.with_suffix(".sol").read_text().splitlines():
        if line.lower().startswith("cost"):
            return float(line.split()[-1])
    raise ValueError(f"{vrp}: no Cost line")


def pyvrp_one(vrp: Path, limit: float, seed: int, out: Path) -> None:
    """The child process of PyVRP's run: its answer, judged, as JSON."""
    from hqts.baselines.pyvrp_visits import solve_pyvrp_visits
    from hqts.check.visits import pyvrp_units
    from hqts.io.instance import read_instance

    inst = read_instance(vrp, fleet=True, visits=True)
    ans = solve_pyvrp_visits(inst, limit, seed, vrp)
    rep = ans.report
    out.write_text(json.dumps({
        "feasible": ans.feasible, "cost": None if rep is None else pyvrp_units(inst, rep.cost),
        "runtime_s": ans.runtime_s, **ans.info,
    }))  # fmt: skip


def _judge_hqts(vrp: Path, sol: Path) -> tuple[bool, float | None]:
    from hqts.check.visits import check_visits_solution, pyvrp_units
    from hqts.io import read_solution
    from hqts.io.instance import read_instance

    if not sol.exists():
        return False, None
    inst = read_instance(vrp, fleet=True, visits=True)
    rep = check_visits_solution(inst, read_solution(sol, inst).routes)
    return rep.feasible, pyvrp_units(inst, rep.cost)


def run_pair(vrp: Path, limit: float, seed: int, tmp: Path) -> dict[str, object]:
    """hqts and PyVRP on one instance, side by side."""
    sol, doc, pv = tmp / f"{vrp.stem}.sol", tmp / f"{vrp.stem}.json", tmp / f"{vrp.stem}.pyvrp"
    hq = [sys.executable, "-m", "hqts", "solve", str(vrp), "--time-limit", f"{limit:g}",
          "--seed", str(seed), "--sol", str(sol), "--json", str(doc), "--quiet"]  # fmt: skip
    py = [sys.executable, __file__, "--pyvrp-one", str(vrp), f"{limit:g}", str(seed), str(pv)]
    t0 = time.perf_counter()
    procs = [
        subprocess.Popen(c, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE) for c in (hq, py)
    ]
    errs = []
    for p in procs:
        try:
            errs.append(p.communicate(timeout=limit + 180)[1].decode()[-300:])
        except subprocess.TimeoutExpired:
            p.kill()
            errs.append("timeout")
    wall = time.perf_counter() - t0
    ok, cost = _judge_hqts(vrp, sol)
    pdoc = json.loads(pv.read_text()) if pv.exists() else {}
    bks = _bks(vrp)
    return {
        "folder": vrp.parent.name, "instance": vrp.stem, "bks": bks,
        "hqts_cost": cost, "hqts_feasible": ok,
        "hqts_iterations": json.loads(doc.read_text()).get("iterations") if doc.exists() else None,
        "pyvrp_cost": pdoc.get("cost"), "pyvrp_feasible": pdoc.get("feasible", False),
        "pyvrp_iterations": pdoc.get("iterations"), "wall_s": round(wall, 1),
        "errors": [e for e in errs if e.strip()],
    }  # fmt: skip


def _gap(cost: object, bks: float) -> float | None:
    return None if cost is None else 100.0 * (float(cost) - bks) / bks  # type: ignore[arg-type]


def table(rows: list[dict[str, object]]) -> list[str]:
    """The Markdown rows and the per-folder means."""
    out = ["| folder | instance | BKS | hqts | gap % | PyVRP | gap % | hqts check (hqts / PyVRP) |",
           "|---|---|---:|---:|---:|---:|---:|---|"]  # fmt: skip
    for r in rows:
        bks = float(r["bks"])  # type: ignore[arg-type]
        gh, gp = _gap(r["hqts_cost"], bks), _gap(r["pyvrp_cost"], bks)
        out.append(
            f"| {r['folder']} | {r['instance']} | {bks:g} | {r['hqts_cost']} | "
            f"{'' if gh is None else f'{gh:.2f}'} | {r['pyvrp_cost']} | "
            f"{'' if gp is None else f'{gp:.2f}'} | "
            f"{'FEASIBLE' if r['hqts_feasible'] else 'INFEASIBLE'} / "
            f"{'FEASIBLE' if r['pyvrp_feasible'] else 'INFEASIBLE'} |"
        )
    head = "| folder | instances | mean gap hqts % | mean gap PyVRP % | hqts - PyVRP (points) |"
    out += ["", head, "|---|---:|---:|---:|---:|"]
    for folder in dict.fromkeys(str(r["folder"]) for r in rows):
        sub = [r for r in rows if r["folder"] == folder]
        gh = [_gap(r["hqts_cost"], float(r["bks"])) for r in sub if r["hqts_feasible"]]  # type: ignore[arg-type]
        gp = [_gap(r["pyvrp_cost"], float(r["bks"])) for r in sub if r["pyvrp_feasible"]]  # type: ignore[arg-type]
        mh = sum(g for g in gh if g is not None) / max(1, len(gh))
        mp = sum(g for g in gp if g is not None) / max(1, len(gp))
        out.append(f"| {folder} | {len(sub)} | {mh:.2f} ({len(gh)} feasible) | "
                   f"{mp:.2f} ({len(gp)} feasible) | {mh - mp:+.2f} |")  # fmt: skip
    return out


def warm_up(path: Path) -> None:
    """Compile the kernels once, untimed (``hqts solve --iterations 10``): a first compile
    on a busy machine can outlast a solve's time limit and its kill, and a killed compile
    leaves nothing in numba's cache."""
    target = next(path.glob("*.vrp")) if path.is_dir() else path
    cmd = [sys.executable, "-m", "hqts", "solve", str(target), "--iterations", "10", "--quiet"]
    subprocess.run(cmd, capture_output=True, timeout=1800, check=False)


def main() -> int:
    if len(sys.argv) > 1 and sys.argv[1] == "--pyvrp-one":
        pyvrp_one(Path(sys.argv[2]), float(sys.argv[3]), int(sys.argv[4]), Path(sys.argv[5]))
        return 0
    ap = argparse.ArgumentParser(description=(__doc__ or "").split("\n")[0])
    ap.add_argument("--shared", type=Path, default=shared_instances())
    ap.add_argument("--out", type=Path, required=True, help="folder for table.md and rows.json")
    ap.add_argument("--pcvrptw-limit", type=float, default=120.0)
    ap.add_argument("--gvrp-limit", type=float, default=60.0)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--folders", nargs="+", default=["gvrp", "pcvrptw"])
    ap.add_argument("--first", type=int, help="only the first N instances (a smoke test)")
    args = ap.parse_args()
    jobs: list[tuple[Path, float]] = []
    if "gvrp" in args.folders:
        jobs += [(p, args.gvrp_limit) for p in sorted((args.shared / "gvrp").glob("*.vrp"))]
    if "pcvrptw" in args.folders:
        jobs += [(args.shared / "pcvrptw" / f"{n}.vrp", args.pcvrptw_limit) for n in PCVRPTW]
    jobs = jobs[: args.first] if args.first else jobs
    args.out.mkdir(parents=True, exist_ok=True)
    rows: list[dict[str, object]] = []
    warm_up(next(iter(vrp for vrp, _ in jobs)))
    with tempfile.TemporaryDirectory(prefix="visits-bench-") as d:
        for vrp, limit in jobs:
            rows.append(run_pair(vrp, limit, args.seed, Path(d)))
            print(json.dumps(rows[-1]), flush=True)
            (args.out / "rows.json").write_text(json.dumps(rows, indent=1) + "\n")
            (args.out / "table.md").write_text("\n".join(table(rows)) + "\n")
    print("\n".join(table(rows)))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
