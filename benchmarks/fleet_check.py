"""``hqts check`` of every shared fleet BKS: mdvrptw (14), hfvrp (50), sdvrptw (24).

``python benchmarks/fleet_check.py [--shared DIR] [--out FILE.md]`` runs ``hqts check X.vrp
X.sol --summary --json`` in-process on every instance of the three folders with its
best-known solution, and prints a Markdown table: routes used / vehicles, the verdict, the
recomputed cost (PyVRP's ``round_func="exact"`` units: distances, times and fixed costs x 1000),
the ``.sol`` file's ``Cost`` line, and in which units they agree ("pyvrp", or "source": the
HFVRP paper's units, costs / 100 with unrounded distances; see hqts.check.fleet). The
exit code is 0 when every BKS is feasible and agrees with its Cost line.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path

from bks_check import check_one, shared_instances

FOLDERS = ("mdvrptw", "hfvrp", "sdvrptw")


def _plain(value: float) -> str:
    """The Cost line as the file writes it: an integer, or the source's two decimals."""
    return str(int(value)) if float(value).is_integer() else f"{value:.2f}"


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--shared", type=Path, default=shared_instances(), help="../shared/instances")
    ap.add_argument("--out", type=Path, help="also write the table to this file")
    args = ap.parse_args()
    rows = [
        "| folder | instance | type | routes / vehicles | verdict | cost (PyVRP units) | "
        ".sol Cost line | agrees | check s |",
        "|---|---|---|---:|---|---:|---:|---|---:|",
    ]
    bad = total = 0
    with tempfile.TemporaryDirectory() as tmp:
        for folder in FOLDERS:
            for vrp in sorted((args.shared / folder).glob("*.vrp")):
                r = check_one(vrp, Path(tmp))
                doc = r["doc"]
                assert isinstance(doc, dict)
                total += 1
                ok = r["rc"] == 0 and doc.get("cost_line_agrees") is not None
                bad += not ok
                used = len(doc.get("routes", []))
                vehicles = sum(v["available"] for v in doc.get("vehicles_used", []))
                line = doc.get("cost_line")
                rows.append(
                    f"| {folder} | {vrp.stem} | {doc.get('type', '')} | {used} / {vehicles} | "
                    f"{'FEASIBLE' if doc.get('feasible') else 'INFEASIBLE'} | "
                    f"{doc.get('cost', float('nan')):.0f} | {_plain(line)} | "
                    f"{doc.get('cost_line_agrees') or 'NO'} | {r['seconds']:.2f} |"
                    if line is not None
                    else f"| {folder} | {vrp.stem} | no Cost line |"
                )
    rows.append("")
    rows.append(f"{total - bad} of {total} best-known solutions feasible with the cost of their "
                "Cost line.")  # fmt: skip
    text = "\n".join(rows) + "\n"
    sys.stdout.write(text)
    if args.out:
        args.out.write_text(text)
    return 0 if bad == 0 and total == 88 else 1


if __name__ == "__main__":
    sys.exit(main())
