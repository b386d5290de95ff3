"""``hqts check`` of every shared optional-visits BKS: pcvrptw (30), gvrp (14).

``python benchmarks/visits_check.py [--shared DIR] [--out FILE.md]`` runs ``hqts check X.vrp
X.sol --summary --json`` in-process on every instance of the two folders with its best-known
solution, and prints a Markdown table: routes, clients served, groups served, the verdict, the
cost parts in the instance's units (distance + uncollected prizes), the cost in PyVRP's units
(``round_func="dimacs"`` for PCVRPTW: x 10; ``round`` for GVRP: as is), the ``.sol`` file's
``Cost`` line, and whether they agree. The exit code is 0 when every BKS is feasible and
agrees with its Cost line.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path

from bks_check import check_one, shared_instances

FOLDERS = ("pcvrptw", "gvrp")
EXPECTED = 44


def _n(value: object) -> str:
    v = float(value)  # type: ignore[arg-type]
    return str(int(round(v))) if abs(v - round(v)) < 1e-9 else f"{v:.1f}"


def _row(folder: str, vrp: Path, r: dict[str, object]) -> tuple[str, bool]:
    doc = r["doc"]
    assert isinstance(doc, dict)
    line = doc.get("cost_line")
    if line is None:
        return f"| {folder} | {vrp.stem} | no Cost line (rc {r['rc']}) |", False
    ok = r["rc"] == 0 and doc.get("cost_line_agrees") == "pyvrp"
    groups = doc.get("groups", [])
    served_groups = sum(1 for g in groups if g["served"])
    clients = len(doc.get("unserved", []))
    total = clients + sum(len(x["clients"]) for x in doc.get("routes", []))
    return (
        f"| {folder} | {vrp.stem} | {doc.get('type', '')} | {len(doc.get('routes', []))} | "
        f"{total - clients}/{total} | {served_groups}/{len(groups)} | "
        f"{'FEASIBLE' if doc.get('feasible') else 'INFEASIBLE'} | {_n(doc['distance'])} | "
        f"{_n(doc['uncollected_prizes'])} | {_n(doc['cost_pyvrp_units'])} | {_n(line)} | "
        f"{doc.get('cost_line_agrees') or 'NO'} | {r['seconds']:.2f} |",
        ok,
    )


def main() -> int:
    ap = argparse.ArgumentParser(description=(__doc__ or "").split("\n")[0])
    ap.add_argument("--shared", type=Path, default=shared_instances(), help="../shared/instances")
    ap.add_argument("--out", type=Path, help="also write the table to this file")
    args = ap.parse_args()
    rows = [
        "| folder | instance | type | routes | clients served | groups served | verdict | "
        "distance | uncollected prizes | cost (PyVRP units) | .sol Cost line | agrees | "
        "check s |",
        "|---|---|---|---:|---:|---:|---|---:|---:|---:|---:|---|---:|",
    ]
    good = total = 0
    with tempfile.TemporaryDirectory() as tmp:
        for folder in FOLDERS:
            for vrp in sorted((args.shared / folder).glob("*.vrp")):
                text, ok = _row(folder, vrp, check_one(vrp, Path(tmp)))
                rows.append(text)
                total += 1
                good += ok
    rows.append("")
    rows.append(f"{good} of {total} best-known solutions feasible with the cost of their "
                "Cost line (in PyVRP's units).")  # fmt: skip
    text = "\n".join(rows) + "\n"
    sys.stdout.write(text)
    if args.out:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text(text)
    return 0 if good == total == EXPECTED else 1


if __name__ == "__main__":
    sys.exit(main())
