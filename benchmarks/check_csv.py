"""Re-check every solution of a ``hqts bench`` CSV with ``hqts check``.

Each row's routes (the ``solution`` column) are written as a VRPLIB ``.sol`` file and passed
to ``hqts check`` with the row's instance; the script prints one line per row and a total.

Usage::

    python benchmarks/check_csv.py benchmarks/results/solomon-10s/results.csv \
        --instances ../shared/instances/solomon [--solver hqts]
"""

from __future__ import annotations

import argparse
import contextlib
import csv
import io
import sys
import tempfile
from pathlib import Path

from hqts.cli import main as hqts_main
from hqts.io import write_solution


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("csv")
    ap.add_argument("--instances", default="../shared/instances/solomon")
    ap.add_argument("--solver", default=None, help="only rows of this solver")
    args = ap.parse_args(argv)
    ok = bad = 0
    with tempfile.TemporaryDirectory() as tmp:
        for row in csv.DictReader(open(args.csv, newline="")):
            if args.solver and row["solver"] != args.solver:
                continue
            routes = [[int(c) for c in r.split()] for r in row["solution"].split("|") if r.strip()]
            sol = Path(tmp) / f"{row['instance']}-{row['solver']}-{row['seed']}.sol"
            write_solution(sol, routes, float(row["distance"]))
            inst = Path(args.instances) / f"{row['instance']}.vrp"
            with contextlib.redirect_stdout(io.StringIO()) as out:
                rc = hqts_main(["check", str(inst), str(sol), "--summary"])
            total = [ln for ln in out.getvalue().splitlines() if ln.startswith("Total")]
            verdict = "FEASIBLE" if rc == 0 else f"exit {rc}"
            print(f"{row['instance']:6s} {row['solver']:8s} seed {row['seed']}: {verdict}  "
                  f"{total[0] if total else ''}")  # fmt: skip
            ok += rc == 0
            bad += rc != 0
    print(f"{ok} feasible, {bad} not, per hqts check")
    return 0 if bad == 0 else 1


if __name__ == "__main__":
    sys.exit(main())
