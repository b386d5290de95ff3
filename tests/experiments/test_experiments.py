"""The paper's experiments (TSPTW §V-B, CVRPTW §V-C) and run.json."""

from __future__ import annotations

import csv
import json
import re
from pathlib import Path

import numpy as np
import pytest

import hqts
from hqts.base.errors import InputError
from hqts.check.evaluation import evaluate_route
from hqts.experiments.cvrptw import PAPER_TABLE_VII, CVRPTWConfig, run_cvrptw, table_vii
from hqts.experiments.runinfo import collect_run_info, write_run_info
from hqts.experiments.runs import RunRow
from hqts.experiments.tsptw import (
    TSPTWConfig,
    run_tsptw,
    select_routes,
    starting_orders,
)
from hqts.io import read_instance, read_solution
from hqts.routing.registry import RouterSpec, all_specs


def _records(path: Path) -> list[dict[str, str]]:
    with path.open(newline="") as fh:
        return list(csv.DictReader(fh))


# ----------------------------------------------------------------------------- run.json


def test_run_info_fields(tmp_path: Path) -> None:
    info = collect_run_info(["hqts", "bench", "x.vrp"], extra={"seeds": [1]}).to_dict()
    for key in ("hqts", "python", "dimod", "ortools", "pyvrp", "cpu_model", "cpu_count", "date"):
        assert key in info
    assert info["command"] == "hqts bench x.vrp"
    assert info["cpu_count"] >= 1 and info["cpu_model"]
    assert info["python"].count(".") == 2
    assert info["extra"] == {"seeds": [1]}
    # Run from a git checkout (as here and in CI), the commit of the source is recorded.
    if (Path(hqts.__file__).resolve().parents[1] / ".git").exists():
        assert re.fullmatch(r"[0-9a-f]{40}(-dirty)?", info["commit"])
    else:
        assert info["commit"] is None

    path = write_run_info(tmp_path, ["hqts", "a"])
    write_run_info(tmp_path, ["hqts", "b"])
    data = json.loads(path.read_text())
    assert data["command"] == "hqts b"
    assert [p["command"] for p in data["previous"]] == ["hqts a"]


# ----------------------------------------------------------------------------- TSPTW


@pytest.mark.solomon
def test_select_routes_whole_and_prefix(solomon_dir: Path) -> None:
    inst = read_instance(solomon_dir / "C207.vrp")
    sol = read_solution(solomon_dir / "C207.sol", inst)
    tests = {t.stops: t for t in select_routes(inst, sol.routes, (2, 10, 35, 40), 35)}
    assert 40 not in tests  # above max_stops
    assert tests[35].source.startswith("BKS route") and tests[35].route in sol.routes
    # 10 stops: no route that short, so a prefix of the shortest longer route.
    shortest = min((r for r in sol.routes if len(r) > 10), key=len)
    assert tests[10].route == shortest[:10] and tests[10].source.startswith("first 10")
    # Every whole-route size up to max_stops is included.
    assert {len(r) for r in sol.routes} <= set(tests)
    assert all(t.feasible == evaluate_route(inst, t.route).feasible for t in tests.values())


@pytest.mark.solomon
def test_select_routes_skips_sizes_no_route_has(solomon_dir: Path) -> None:
    inst = read_instance(solomon_dir / "C102.vrp")
    sol = read_solution(solomon_dir / "C102.sol", inst)
    sizes = {t.stops for t in select_routes(inst, sol.routes, (2, 35), 35)}
    assert 2 in sizes and 35 not in sizes


def test_starting_orders_are_seeded_permutations() -> None:
    route = (5, 3, 9, 1, 7)
    a = starting_orders(route, 4, np.random.default_rng(7))
    b = starting_orders(route, 4, np.random.default_rng(7))
    assert a == b and a[0] == route and len(a) == 4
    assert all(sorted(o) == sorted(route) for o in a)


def test_all_specs_cover_the_issue() -> None:
    labels = {c.label for c in all_specs()}
    assert "classical" in labels
    assert {"cqm/tsptw-paper/highs", "cqm/tsptw-arrival/highs", "qubo/anneal"} <= labels
    assert not any("leap" in x or "qpu" in x or x == "nl/nl" for x in labels)  # cloud if asked
    assert {"cqm/tsptw-arrival/leap", "qubo/qpu", "nl/nl"} <= {c.label for c in all_specs(True)}


def test_router_spec_parse_takes_both_separators() -> None:
    assert RouterSpec.parse("cqm:tsptw-arrival:highs").label == "cqm/tsptw-arrival/highs"
    slash, colon = RouterSpec.parse("cqm/tsptw-arrival/highs"), RouterSpec.parse("cqm::highs")
    assert slash.sampler == colon.sampler == "highs" and colon.formulation is None
    assert RouterSpec.parse("qubo::anneal") == RouterSpec("qubo", None, "anneal")
    assert RouterSpec.parse("classical") == RouterSpec("classical")
    with pytest.raises(InputError, match="not of the form"):
        RouterSpec.parse("a:b:c:d:e")
    # A fourth part is the routing mode; leap-sim@S the latency double (issue #33).
    sim = RouterSpec.parse("cqm:tsptw-arrival:leap-sim@5:async")
    assert (sim.sampler, sim.sim_latency_s, sim.mode, sim.simulated) == (
        "leap-sim",
        5.0,
        "async",
        True,
    )
    assert sim.label == "cqm/tsptw-arrival/leap-sim@5/async" and not sim.needs_cloud
    with pytest.raises(InputError, match="leap-sim@S"):
        RouterSpec.parse("cqm::leap-sim@soon")


@pytest.mark.solomon
def test_tsptw_experiment_small(solomon_dir: Path, tmp_path: Path) -> None:
    configs = (RouterSpec("classical"), RouterSpec("cqm", "tsptw-arrival", "highs"))
    cfg = TSPTWConfig(
        solomon_dir,
        instances=("C102",),
        sizes=(2, 4),
        max_stops=4,
        orders=2,
        time_limit_s=2.0,
        repeats=2,
        configs=configs,
    )
    out = run_tsptw(cfg, tmp_path)
    rows = _records(out.results_csv)
    # 2 sizes x 2 orders x routers, then the determinism repeats: 2 sizes x 2 x routers.
    assert len(rows) == 2 * 2 * len(configs) + 2 * 2 * len(configs)
    assert not any(r["error"] for r in rows)
    own = [r for r in rows if r["kind"] == "orders" and r["order"] == "0"]
    assert all(r["pre_violated"] == "False" for r in own)  # BKS orders keep their windows
    for r in own:
        if r["model"] == "classical":  # exact on short routes: never worse than a feasible start
            assert r["time_violated"] == "False"
            assert float(r["opt_cost"]) <= float(r["pre_cost"]) + 1e-9
    for path in (out.tables_md, out.tables_csv, out.determinism_csv, out.figure, out.routes_csv):
        assert path.exists() and path.stat().st_size > 0
    md = out.tables_md.read_text()
    assert "Pre-Optimized Cost" in md and "Table VI" in md
    props = _records(out.violations_csv)
    assert {p["model"] for p in props} == {c.label for c in configs}

    # Resume: nothing is solved again.
    run_tsptw(cfg, tmp_path)
    assert len(_records(out.results_csv)) == len(rows)


# ----------------------------------------------------------------------------- CVRPTW


def test_table_vii_has_the_paper_columns() -> None:
    rows = [
        RunRow("R101", "ortools", "", s, 1.0, distance=d, feasible=True, bks=1637.7, gap_pct=g)
        for s, d, g in ((1, 1650.0, 0.75), (2, 1660.0, 1.36))
    ]
    rows.append(RunRow("R101", "pyvrp", "", 1, 1.0, error="boom"))
    records, labels = table_vii(rows)
    assert labels == ["ortools", "pyvrp"]
    r101, avg = records
    assert r101["BKS"] == 1637.7
    assert r101["ortools distance"] == pytest.approx(1655.0)
    assert r101["ortools gap %"] == pytest.approx((0.75 + 1.36) / 2)
    assert r101["pyvrp gap %"] is None and r101["pyvrp feasible"] == "0/1"
    assert r101["paper OR-Tools distance"] == PAPER_TABLE_VII["R101"].ortools_distance == 1651.2
    assert r101["paper HQTS gap %"] == 2.33
    assert avg["Problem"] == "Average"


@pytest.mark.solomon
def test_cvrptw_experiment_small(solomon_dir: Path, tmp_path: Path) -> None:
    pytest.importorskip("pyvrp")
    cfg = CVRPTWConfig(solomon_dir, instances=("RC101",), seeds=(1,), time_limit_s=0.5,
                       solvers=("pyvrp",))  # fmt: skip
    out = run_cvrptw(cfg, tmp_path)
    assert len(_records(out.results_csv)) == 1
    for path in (out.table_csv, out.table_md, out.gaps_png, out.routes_png):
        assert path.exists() and path.stat().st_size > 0
    assert "paper HQTS gap %" in out.table_md.read_text()
    run_cvrptw(cfg, tmp_path)  # resumed
    assert len(_records(out.results_csv)) == 1


@pytest.mark.solomon
def test_cli_experiment_tsptw(solomon_dir: Path, tmp_path: Path) -> None:
    from hqts.cli import main

    argv = ["experiment", "tsptw", "--out", str(tmp_path), "--instance-dir", str(solomon_dir)]
    argv += ["--instances", "C104", "--sizes", "2", "--max-stops", "2", "--orders", "2"]
    argv += ["--repeats", "0", "--routers", "classical", "--quiet"]
    assert main(argv) == 0
    assert (tmp_path / "run.json").exists() and (tmp_path / "fig3_time_violations.png").exists()
    info = json.loads((tmp_path / "run.json").read_text())
    assert info["extra"]["experiment"] == "tsptw" and info["extra"]["max_stops"] == 2
