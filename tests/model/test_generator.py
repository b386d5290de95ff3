"""Tests of hqts.model.generator and the ``hqts generate`` command."""

from __future__ import annotations

import itertools
from pathlib import Path

import numpy as np
import pytest

from hqts.check.evaluation import check_solution, round_cost
from hqts.cli import main
from hqts.io import read_instance, read_solution, write_instance
from hqts.model.generator import (
    KINDS,
    MAX_DEMAND,
    SERVICE_CLUSTERED,
    SERVICE_RANDOM,
    WINDOWS,
    GeneratedInstance,
    demo_instance_path,
    generate_instance,
)
from hqts.model.validation import find_problem


def make(
    n: int = 30, kind: str = "mixed", windows: str = "tight", seed: int = 1
) -> GeneratedInstance:
    return generate_instance(n, kind, windows, rng=np.random.default_rng(seed))  # type: ignore[arg-type]


def test_same_seed_gives_identical_file(tmp_path: Path) -> None:
    a, b = tmp_path / "a.vrp", tmp_path / "b.vrp"
    write_instance(a, make(seed=7).instance)
    write_instance(b, make(seed=7).instance)
    assert a.read_bytes() == b.read_bytes()
    assert make(seed=7).plan == make(seed=7).plan


def test_different_seeds_differ() -> None:
    assert not np.array_equal(make(seed=1).instance.coords, make(seed=2).instance.coords)


def test_rng_is_required() -> None:
    with pytest.raises(TypeError):
        generate_instance(10)  # type: ignore[call-arg]


@pytest.mark.parametrize(("kind", "windows"), list(itertools.product(KINDS, WINDOWS)))
@pytest.mark.parametrize("rounding", ["dimacs", "exact"])
def test_plan_is_feasible(kind: str, windows: str, rounding: str) -> None:
    gen = make(50, kind, windows, seed=3)
    report = check_solution(gen.instance.with_rounding(rounding), gen.plan)  # type: ignore[arg-type]
    assert report.feasible, report.violations
    assert sorted(c for r in gen.plan for c in r) == list(range(1, 51))


@pytest.mark.parametrize(("kind", "windows"), list(itertools.product(KINDS, WINDOWS)))
def test_round_trip_passes_the_reader_validation(tmp_path: Path, kind: str, windows: str) -> None:
    gen = make(40, kind, windows, seed=11)
    path = tmp_path / "gen.vrp"
    write_instance(path, gen.instance)
    for rounding in ("dimacs", "exact"):
        back = read_instance(path, rounding=rounding)  # type: ignore[arg-type]
        assert find_problem(back) is None
        for name in ("coords", "demand", "ready", "due", "service"):
            np.testing.assert_array_equal(getattr(back, name), getattr(gen.instance, name))
        assert check_solution(back, gen.plan).feasible


@pytest.mark.parametrize("n", [1, 25, 100, 400, 1000])
def test_sizes(tmp_path: Path, n: int) -> None:
    gen = make(n, "mixed", "tight", seed=n)
    inst = gen.instance
    assert inst.num_customers == n
    assert check_solution(inst, gen.plan).feasible
    path = tmp_path / f"n{n}.vrp"
    write_instance(path, inst)
    assert read_instance(path).num_customers == n


@pytest.mark.parametrize("kind", KINDS)
def test_solomon_style_data(kind: str) -> None:
    inst = make(60, kind, "tight", seed=5).instance
    assert tuple(inst.coords[0]) == (50, 50)
    customers = inst.coords[1:]
    assert np.all(customers == np.rint(customers))
    assert customers.min() >= 0 and customers.max() <= 100
    assert inst.demand[0] == 0
    assert inst.demand[1:].min() >= 1 and inst.demand[1:].max() <= MAX_DEMAND
    assert inst.service[0] == 0
    expected = SERVICE_CLUSTERED if kind == "clustered" else SERVICE_RANDOM
    assert set(inst.service[1:]) == {expected}
    for arr in (inst.ready, inst.due):
        assert np.all(arr == np.rint(arr))
    assert inst.ready[0] == 0
    assert np.all(inst.due[1:] <= inst.due[0])
    assert inst.num_vehicles > 0


def test_tight_windows_are_narrower_than_loose() -> None:
    tight, loose = make(80, windows="tight").instance, make(80, windows="loose").instance
    assert np.mean(tight.due[1:] - tight.ready[1:]) < 0.5 * np.mean(loose.due[1:] - loose.ready[1:])


def test_small_capacity_caps_demand() -> None:
    gen = generate_instance(20, "random", "loose", capacity=15, rng=np.random.default_rng(0))
    assert gen.instance.demand.max() <= 15
    assert check_solution(gen.instance, gen.plan).feasible


def test_bad_arguments() -> None:
    rng = np.random.default_rng(0)
    with pytest.raises(ValueError, match="kind"):
        generate_instance(5, "grid", rng=rng)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="windows"):
        generate_instance(5, windows="none", rng=rng)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="num_customers"):
        generate_instance(0, rng=rng)
    with pytest.raises(ValueError, match="capacity"):
        generate_instance(5, capacity=0, rng=rng)


def test_default_name() -> None:
    assert make(12, "clustered").instance.name == "HQTS-C12"


def test_cli_generate_writes_instance_and_plan(tmp_path: Path) -> None:
    out, plan = tmp_path / "g.vrp", tmp_path / "g.sol"
    argv = ["generate", "--customers", "35", "--kind", "random", "--windows", "loose"]
    rc = main([*argv, "--seed", "4", "-o", str(out), "--plan", str(plan)])
    assert rc == 0
    inst = read_instance(out)
    assert inst.name == "HQTS-R35-s4"
    sol = read_solution(plan, inst)
    report = check_solution(inst, sol.routes)
    assert report.feasible
    assert round_cost(inst, report.distance) == sol.cost


def test_cli_rejects_bad_customer_count(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit):
        main(["generate", "--customers", "0", "-o", "x.vrp"])
    assert "at least 1" in capsys.readouterr().err


def test_demo_instance_is_bundled_and_reproducible(tmp_path: Path) -> None:
    path = demo_instance_path()
    inst = read_instance(path)
    assert inst.name == "HQTS-M40-demo"
    assert inst.num_customers == 40
    # The exact command documented in hqts/model/generator.py must regenerate it byte for byte.
    out = tmp_path / "demo.vrp"
    argv = ["generate", "--customers", "40", "--kind", "mixed", "--windows", "tight"]
    assert main([*argv, "--seed", "2024", "--name", "HQTS-M40-demo", "-o", str(out)]) == 0
    assert out.read_bytes() == path.read_bytes()


def test_cli_unwritable_output_exits_2(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["generate", "--customers", "5", "-o", str(tmp_path / "no" / "x.vrp")]) == 2
    assert "cannot write" in capsys.readouterr().err


def test_cli_checks_both_paths_before_writing_either(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "g.vrp"
    rc = main(["generate", "--customers", "5", "-o", str(out),
               "--plan", str(tmp_path / "bad" / "g.sol")])  # fmt: skip
    assert rc == 2 and not out.exists()
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--plan" in err[0] and "does not exist" in err[0]
    assert main(["generate", "--customers", "5", "-o", str(out), "--plan", str(out)]) == 2
    assert not out.exists()


def test_cli_negative_seed_exits_2(tmp_path: Path) -> None:
    with pytest.raises(SystemExit) as info:
        main(["generate", "--customers", "5", "--seed", "-5", "-o", str(tmp_path / "g.vrp")])
    assert info.value.code == 2


def test_cli_one_customer_instance_solves(tmp_path: Path) -> None:
    out, plan, sol = tmp_path / "g1.vrp", tmp_path / "g1.sol", tmp_path / "best.sol"
    assert main(["generate", "--customers", "1", "-o", str(out), "--plan", str(plan)]) == 0
    assert main(["solve", str(out), "--iterations", "500", "--quiet", "--sol", str(sol)]) == 0
    assert read_solution(sol).routes == ((1,),)
    assert main(["check", str(out), str(sol), "--summary"]) == 0


# --------------------------------------------------------------------------- --matrix


def _plain_check(problem: dict, routes: list[list[int]]) -> list[str]:
    """Re-simulate a plan on a VROOM JSON problem read as plain JSON (no hqts): job ``c`` is
    customer ``c``; waiting allowed, service starts by the due date, back by the vehicles'
    window end, within capacity, every job once."""
    dur = problem["matrices"]["car"]["durations"]
    jobs = {j["id"]: j for j in problem["jobs"]}
    vehicle = problem["vehicles"][0]
    depot, (start, end) = vehicle["start_index"], vehicle["time_window"]
    bad = []
    if sorted(c for r in routes for c in r) != sorted(jobs) or len(routes) > len(
        problem["vehicles"]
    ):
        bad.append("not every job once, or too many routes")
    for k, route in enumerate(routes):
        t, here, load = start, depot, 0
        for c in route:
            job = jobs[c]
            t += dur[here][job["location_index"]]
            a, b = job["time_windows"][0]
            t = max(t, a)
            if t > b:
                bad.append(f"route {k}: job {c} starts at {t} > {b}")
            t += job["service"]
            load += job["delivery"][0]
            here = job["location_index"]
        if t + dur[here][depot] > end:
            bad.append(f"route {k}: back at {t + dur[here][depot]} > {end}")
        if load > vehicle["capacity"][0]:
            bad.append(f"route {k}: load {load}")
    return bad


def test_road_matrices_are_asymmetric_and_not_proportional() -> None:
    from hqts.model.generator import generate_road_instance

    inst = generate_road_instance(60, rng=np.random.default_rng(5)).instance
    dist, dur = inst.distance, inst.duration
    assert not np.array_equal(dist, dist.T) and not np.array_equal(dur, dur.T)
    off = ~np.eye(len(dist), dtype=bool)
    speed = dist[off] / dur[off]
    assert speed.min() < 9 < 13 < speed.max()  # town streets and main roads
    assert np.array_equal(dist, np.rint(dist)) and np.array_equal(dur, np.rint(dur))
    assert inst.has_coordinates and inst.objective == "distance"
    assert find_problem(inst) is None


@pytest.mark.parametrize("n", [50, 200])
@pytest.mark.parametrize("kind", KINDS)
def test_road_plan_passes_a_plain_resimulation_of_the_written_json(
    tmp_path: Path, n: int, kind: str
) -> None:
    import json

    out, plan = tmp_path / "g.json", tmp_path / "g.sol"
    rc = main(["generate", "--matrix", "--customers", str(n), "--kind", kind, "--seed", "4",
               "-o", str(out), "--plan", str(plan)])  # fmt: skip
    assert rc == 0
    routes = [list(r) for r in read_solution(plan).routes]
    assert _plain_check(json.loads(out.read_text()), routes) == []


def test_cli_generate_matrix_vrp_holds_the_travel_times(tmp_path: Path) -> None:
    from hqts.io.vroom import read_vroom

    js, vrp, sol = tmp_path / "g.json", tmp_path / "g.vrp", tmp_path / "g.sol"
    args = ["generate", "--matrix", "--customers", "40", "--seed", "9"]
    assert main([*args, "-o", str(js)]) == 0
    assert main([*args, "-o", str(vrp), "--plan", str(sol)]) == 0
    full = read_vroom(js).instance
    written = read_instance(vrp)
    assert "EDGE_WEIGHT_TYPE: EXPLICIT" in vrp.read_text()
    np.testing.assert_array_equal(written.distance, full.duration)
    assert written.timed_by_distance and written.has_coordinates
    np.testing.assert_array_equal(written.due, full.due)
    # The plan passes the independent checker on the file that was written.
    assert main(["check", str(vrp), str(sol), "--summary"]) == 0
    assert read_solution(sol).cost == check_solution(written, read_solution(sol).routes).distance


def test_cli_generate_matrix_json_plan_passes_hqts_check(tmp_path: Path) -> None:
    js, sol = tmp_path / "g.json", tmp_path / "g.sol"
    rc = main(["generate", "--matrix", "--customers", "50", "--seed", "2", "-o", str(js),
               "--plan", str(sol)])  # fmt: skip
    assert rc == 0
    assert main(["check", str(js), str(sol), "--summary"]) == 0


def test_cli_generate_matrix_is_reproducible_and_json_needs_it(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    a, b = tmp_path / "a.json", tmp_path / "b.json"
    for out in (a, b):
        assert (
            main(["generate", "--matrix", "--customers", "20", "--seed", "1", "-o", str(out)]) == 0
        )
    assert a.read_bytes() == b.read_bytes()
    assert main(["generate", "--customers", "20", "-o", str(tmp_path / "c.json")]) == 2
    assert "add --matrix" in capsys.readouterr().err
