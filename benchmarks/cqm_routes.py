"""Benchmark: the CQM/QUBO routers on the routes of best-known Solomon solutions.

Protocol
--------
* Instances C102, C207, R101, RC101 (``../shared/instances/solomon``, DIMACS rounding), and
  every route of their best-known ``.sol`` with 5–15 stops.
* Models: ``cqm`` with ``tsptw-arrival``, ``tsptw-paper`` and ``tsptw-corrected``, all solved
  by ``highs``; ``qubo`` with ``anneal`` (100 reads x 1000 sweeps).
* The router receives the stops in a random order (seeded), so that the best-known order
  cannot leak in as a warm start; Fix-Route (paper Algorithm 1) then repairs the router's route,
  with the best-known order as "the route before routing".
* Per route and model: did the router's route break a time window (before repair)? Is the
  repaired route feasible? Its cost against the best-known route's; the router's time.
* Claim checked: ``tsptw-arrival``/``highs`` returns a time-window-feasible route of cost at most
  the best-known route's, within 1 s, on every route.

Run ``python benchmarks/cqm_routes.py`` (``--help`` for options). Prints a table per model and
writes ``cqm_routes.csv`` (one row per route and model) and ``cqm_routes_summary.csv``.
"""

from __future__ import annotations

import argparse
import csv
import io
import sys
import time
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from hqts.base.atomic import atomic_write_text
from hqts.check.evaluation import evaluate_route
from hqts.io import read_instance, read_solution
from hqts.routing.registry import make_router
from hqts.routing.repair import fix_route

SOLOMON = Path(__file__).resolve().parents[2] / "shared" / "instances" / "solomon"
INSTANCES = ("C102", "C207", "R101", "RC101")
MODELS: tuple[tuple[str, str | None, str], ...] = (
    ("cqm", "tsptw-arrival", "highs"),
    ("cqm", "tsptw-paper", "highs"),
    ("cqm", "tsptw-corrected", "highs"),
    ("qubo", None, "anneal"),
)
EPS = 1e-6


@dataclass
class Row:
    instance: str
    route_no: int
    stops: int
    model: str
    status: str
    feasible_sample: bool
    broke_tw_before_repair: bool
    repair_step: str
    feasible_after_repair: bool
    cost: float
    bks_cost: float
    cost_le_bks: bool
    router_time_s: float


def model_name(router: str, formulation: str | None, sampler: str) -> str:
    return f"{router}/{formulation}/{sampler}" if formulation else f"{router}/{sampler}"


def run(args: argparse.Namespace) -> list[Row]:
    rows: list[Row] = []
    rng = np.random.default_rng(args.seed)
    routers = {
        model_name(r, f, s): make_router(
            r, f, s, time_limit_s=args.time_limit if r == "cqm" else None
        )
        for r, f, s in MODELS
    }
    for name in args.instances:
        inst = read_instance(args.solomon / f"{name}.vrp")
        sol = read_solution(args.solomon / f"{name}.sol", inst)
        for k, bks_route in enumerate(sol.routes, start=1):
            if not args.min_stops <= len(bks_route) <= args.max_stops:
                continue
            bks = evaluate_route(inst, bks_route)
            shuffled = [int(c) for c in rng.permutation(np.asarray(bks_route))]
            for label, router in routers.items():
                res = router.route(inst, shuffled, rng, args.time_limit)
                before = evaluate_route(inst, res.route)
                out = fix_route(inst, res.route, bks_route)
                after = evaluate_route(inst, out.route)
                rows.append(Row(
                    instance=name, route_no=k, stops=len(bks_route), model=label,
                    status=str(res.info.get("status")),
                    feasible_sample=bool(res.info.get("feasible_sample")),
                    broke_tw_before_repair=not before.time_feasible,
                    repair_step=out.step,
                    feasible_after_repair=after.time_feasible,
                    cost=round(after.distance, 4), bks_cost=round(bks.distance, 4),
                    cost_le_bks=after.distance <= bks.distance + EPS,
                    router_time_s=round(res.solve_time_s, 4),
                ))  # fmt: skip
                r = rows[-1]
                print(
                    f"{name} #{k:<2} {len(bks_route):>2} stops  {label:<25} "
                    f"before={'late' if r.broke_tw_before_repair else 'ok  '} "
                    f"after={'ok' if r.feasible_after_repair else 'LATE'} "
                    f"cost {r.cost:8.1f} / bks {r.bks_cost:8.1f}  {r.router_time_s:6.3f}s",
                    file=sys.stderr,
                    flush=True,
                )
    return rows


def summarize(rows: list[Row]) -> list[dict[str, object]]:
    out = []
    for r, f, s in MODELS:
        label = model_name(r, f, s)
        sel = [x for x in rows if x.model == label]
        if not sel:
            continue
        times = np.array([x.router_time_s for x in sel])
        out.append({
            "model": label,
            "routes": len(sel),
            "broke_tw_before_repair": sum(x.broke_tw_before_repair for x in sel),
            "broke_pct": round(100.0 * np.mean([x.broke_tw_before_repair for x in sel]), 1),
            "feasible_after_repair": sum(x.feasible_after_repair for x in sel),
            "cost_le_bks_and_feasible": sum(x.cost_le_bks and x.feasible_after_repair for x in sel),
            "mean_time_s": round(float(times.mean()), 3),
            "max_time_s": round(float(times.max()), 3),
            "within_1s": int((times <= 1.0).sum()),
        })  # fmt: skip
    return out


def print_table(summary: list[dict[str, object]]) -> None:
    cols = list(summary[0])
    widths = [max(len(c), *(len(str(s[c])) for s in summary)) for c in cols]
    print("  ".join(c.ljust(w) for c, w in zip(cols, widths, strict=True)))
    for s in summary:
        print("  ".join(str(s[c]).ljust(w) for c, w in zip(cols, widths, strict=True)))


def csv_text(records: list[dict[str, object]]) -> str:
    """Records (same keys) as CSV text, header first."""
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=list(records[0]))
    w.writeheader()
    w.writerows(records)
    return buf.getvalue()


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0] if __doc__ else None)
    p.add_argument("--solomon", type=Path, default=SOLOMON, help="Solomon .vrp/.sol directory")
    p.add_argument("--instances", type=lambda s: s.split(","), default=list(INSTANCES))
    p.add_argument("--min-stops", type=int, default=5)
    p.add_argument("--max-stops", type=int, default=15)
    p.add_argument("--time-limit", type=float, default=10.0, help="cqm time limit per route (s)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--out", type=Path, default=Path(__file__).resolve().parent / "results")
    args = p.parse_args(argv)
    if not args.solomon.is_dir():
        print(f"Solomon instances not found in {args.solomon}; nothing to do", file=sys.stderr)
        return 0
    started = time.perf_counter()
    rows = run(args)
    if not rows:
        print("no route in the stop range", file=sys.stderr)
        return 0
    args.out.mkdir(parents=True, exist_ok=True)
    # Written beside the target and moved onto it: an interrupted run keeps the old file.
    atomic_write_text(args.out / "cqm_routes.csv", csv_text([asdict(r) for r in rows]))
    summary = summarize(rows)
    atomic_write_text(args.out / "cqm_routes_summary.csv", csv_text(summary))
    print_table(summary)
    arrival = [r for r in rows if r.model == "cqm/tsptw-arrival/highs"]
    ok = all(r.feasible_after_repair and not r.broke_tw_before_repair and r.cost_le_bks
             and r.router_time_s <= 1.0 for r in arrival)  # fmt: skip
    print(
        f"\ntsptw-arrival/highs: feasible, <= best-known and within 1 s on every route: "
        f"{'yes' if ok else 'NO'} ({len(arrival)} routes); "
        f"total {time.perf_counter() - started:.0f}s"
    )
    print(f"CSV: {args.out / 'cqm_routes.csv'}, {args.out / 'cqm_routes_summary.csv'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
