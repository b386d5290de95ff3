"""Per-family mean gap of sweep runs: ``compare.py [-v] LABEL=FILE[:CONFIG_JSON] ...``.

Each FILE holds the JSON lines of ``../restart-interval/run_params.py``; CONFIG_JSON picks
the runs of one ``TabuParams`` override. Only instances in every column are compared;
``-v`` also prints each instance (gap/routes).
"""

import collections
import json
import sys


def family(name: str) -> str:
    """``R2_4_1`` -> ``R2``; Solomon ``RC101`` -> ``RC1``, ``R201`` -> ``R2``."""
    if "_" in name:
        return name.split("_")[0]
    return name[:3] if name.startswith("RC") else name[:2]


def load(spec: str) -> tuple[str, dict[str, dict]]:
    label, rest = spec.split("=", 1)
    path, _, config = rest.partition(":")
    want = json.dumps(json.loads(config), sort_keys=True) if config else None
    runs = {}
    with open(path) as fh:
        for line in fh:
            r = json.loads(line)
            if want is None or json.dumps(r["cfg"], sort_keys=True) == want:
                runs[r["inst"]] = r
    return label, runs


def main(argv: list[str]) -> None:
    verbose = "-v" in argv
    cols = [load(a) for a in argv if a != "-v"]
    common = set.intersection(*(set(runs) for _, runs in cols))
    gaps: dict[str, dict[str, list[float]]] = collections.defaultdict(
        lambda: collections.defaultdict(list)
    )
    for inst in sorted(common):
        if verbose:
            cells = " ".join(f"{r[inst]['gap']:6.2f}/{r[inst]['routes']:<3d}" for _, r in cols)
            print(f"{inst:10s} {cells}")
        for label, runs in cols:
            for key in (family(inst), "all"):
                gaps[key][label].append(runs[inst]["gap"])
    print(f"{'family':8s} n  " + " ".join(f"{label:>9s}" for label, _ in cols))
    for key in sorted(gaps, key=lambda k: (k == "all", k)):
        n = len(gaps[key][cols[0][0]])
        means = " ".join(f"{sum(gaps[key][label]) / n:9.3f}" for label, _ in cols)
        print(f"{key:8s}{n:3d}  {means}")


if __name__ == "__main__":
    main(sys.argv[1:])
