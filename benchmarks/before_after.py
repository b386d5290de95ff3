"""Side-by-side table of two ``hqts bench`` CSVs: hqts before and after a change, and its peers.

``python benchmarks/before_after.py BEFORE.csv AFTER.csv --instances DIR`` prints, in
Markdown, one row per (instance, seed) with the gap and the number of routes of hqts in
each CSV and of every other solver of the AFTER CSV (run beside the new hqts), the BKS's
number of routes (``Route`` lines of the ``.sol`` in DIR) and hqts's iterations, then the
mean gap per family (``R2`` of ``R2_6_1`` or of ``R201``). Infeasible or failed runs show as
``-`` and are left out of the means.
"""

from __future__ import annotations

import argparse
import csv
import json
from collections import defaultdict
from pathlib import Path

from hqts.experiments.runs import family


def bks_routes(instances: Path, name: str) -> str:
    sol = instances / f"{name}.sol"
    if not sol.is_file():
        return "-"
    return str(sum(1 for line in sol.open() if line.lower().startswith("route")))


def read(path: Path, label: str) -> dict[tuple[str, str], dict[str, tuple[float, int, int | None]]]:
    out: dict[tuple[str, str], dict[str, tuple[float, int, int | None]]] = defaultdict(dict)
    with path.open(newline="") as fh:
        for row in csv.DictReader(fh):
            if row["feasible"] != "true" or not row["gap_pct"]:
                continue
            key = f"hqts {label}" if row["solver"] == "hqts" else row["solver"]
            info = json.loads(row["info"]) if row["info"] else {}
            out[(row["instance"], row["seed"])][key] = (
                float(row["gap_pct"]),
                int(row["routes"]),
                info.get("iterations"),
            )
    return out


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("before")
    ap.add_argument("after")
    ap.add_argument("--instances", required=True, help="folder of the .sol files")
    args = ap.parse_args(argv)
    data: dict[tuple[str, str], dict[str, tuple[float, int, int | None]]] = defaultdict(dict)
    for label, path in (("before", args.before), ("after", args.after)):
        for key, cells in read(Path(path), label).items():
            data[key].update(cells)
    peers = sorted({c for d in data.values() for c in d if not c.startswith("hqts")})
    cols = ["hqts before", "hqts after", *peers]
    print("| instance | seed | BKS routes | " + " | ".join(f"{c}: gap % (routes)" for c in cols)
          + " | hqts iterations before / after |")  # fmt: skip
    print("|---|---|---|" + "---|" * len(cols) + "---|")
    gaps: dict[str, dict[str, list[float]]] = defaultdict(lambda: defaultdict(list))
    for (name, seed), d in sorted(data.items(), key=lambda kv: (family(kv[0][0]), kv[0])):
        cells = []
        for c in cols:
            if c in d:
                cells.append(f"{d[c][0]:.2f} ({d[c][1]})")
                gaps[family(name)][c].append(d[c][0])
                gaps["all"][c].append(d[c][0])
            else:
                cells.append("-")
        its = " / ".join(str(d[c][2]) if c in d else "-" for c in cols[:2])
        print(f"| {name} | {seed} | {bks_routes(Path(args.instances), name)} | "
              + " | ".join(cells) + f" | {its} |")  # fmt: skip
    print()
    print("| family | " + " | ".join(f"{c}: mean gap % (runs)" for c in cols) + " |")
    print("|---|" + "---|" * len(cols))
    for fam in sorted(gaps, key=lambda f: (f == "all", f)):
        g = gaps[fam]
        print(f"| {fam} | " + " | ".join(
            f"{sum(g[c]) / len(g[c]):.2f} ({len(g[c])})" if g[c] else "-" for c in cols
        ) + " |")  # fmt: skip


if __name__ == "__main__":
    main()
