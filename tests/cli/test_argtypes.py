"""The shared argparse types (hqts.cli.argtypes) and the options of issue 30, items 10 and 15.

Every bad value ends in argparse's ``error:`` line and exit 2 while the command line is
parsed, before anything runs: none of these may reach a traceback (OverflowError from
``--time-limit inf``) or a sweep of failing runs (``--seeds -5``).
"""

from __future__ import annotations

import argparse
from pathlib import Path

import pytest

from hqts.cli import main
from hqts.cli.common import demo_path


def test_seconds() -> None:
    from hqts.cli.argtypes import seconds

    assert seconds("2.5") == 2.5 and seconds("1e7") == 1e7
    for bad in ("0", "-1", "inf", "nan", "1e10", "1e400", "x", ""):
        with pytest.raises(argparse.ArgumentTypeError):
            seconds(bad)


def test_seeds_counts_and_numbers() -> None:
    from hqts.cli.argtypes import MAX_SEED, count, positive_number, seed

    assert seed("0") == 0 and seed(str(MAX_SEED)) == MAX_SEED
    for bad in ("-5", str(MAX_SEED + 1), "1.5", "２", "1_0", "x"):
        with pytest.raises(argparse.ArgumentTypeError):
            seed(bad)
    assert count("3") == 3
    with pytest.raises(argparse.ArgumentTypeError):
        count("0")
    assert positive_number("0.5") == 0.5
    for bad in ("inf", "nan", "0"):
        with pytest.raises(argparse.ArgumentTypeError):
            positive_number(bad)


def test_seed_list() -> None:
    from hqts.cli.argtypes import seed_list

    assert seed_list("1,2,3") == [1, 2, 3]
    assert seed_list("1-3, 7, 2") == [1, 2, 3, 7]
    for bad in ("-5", "1,-5", "5-1", "0-100000", "", "a", "1--5"):
        with pytest.raises(argparse.ArgumentTypeError):
            seed_list(bad)


def _refused(argv: list[str], option: str, capsys: pytest.CaptureFixture[str]) -> str:
    with pytest.raises(SystemExit) as info:
        main(argv)
    assert info.value.code == 2
    err = capsys.readouterr().err
    assert "Traceback" not in err
    last = err.strip().splitlines()[-1]
    assert f"error: argument {option}:" in last, err
    return last


DEMO = str(demo_path())

#: (argv, option): each once a traceback (OverflowError) or a recorded failing sweep.
BAD_OPTIONS = {
    "bench_time_inf": (["bench", DEMO, "--time-limit", "inf"], "--time-limit"),
    "bench_time_1e10": (["bench", DEMO, "--time-limit", "1e10"], "--time-limit"),
    "bench_timeout_inf": (["bench", DEMO, "--timeout", "inf"], "--timeout"),
    "bench_seeds_negative": (["bench", DEMO, "--seeds", "-5"], "--seeds"),
    "bench_seeds_range": (["bench", DEMO, "--seeds", "1,-5-3"], "--seeds"),
    "cvrptw_time_inf": (["experiment", "cvrptw", "--out", "x", "--time-limit", "inf"],
                        "--time-limit"),
    "cvrptw_seeds_negative": (["experiment", "cvrptw", "--out", "x", "--seeds", "-5"],
                              "--seeds"),
    "tsptw_seed_negative": (["experiment", "tsptw", "--out", "x", "--seed", "-5"], "--seed"),
    "tsptw_time_inf": (["experiment", "tsptw", "--out", "x", "--time-limit", "inf"],
                       "--time-limit"),
    "generate_capacity_inf": (["generate", "--customers", "5", "--capacity", "inf", "-o",
                               "x.vrp"], "--capacity"),
    "solve_time_1e10": (["solve", "--time-limit", "1e10"], "--time-limit"),
    "cqm_num_vehicles_0": (["cqm", "export", DEMO, "--num-vehicles", "0", "-o", "x.lp"],
                           "--num-vehicles"),
}  # fmt: skip


@pytest.mark.parametrize("case", sorted(BAD_OPTIONS))
def test_bad_option_values_exit_2_while_parsing(
    case: str, capsys: pytest.CaptureFixture[str], tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.chdir(tmp_path)
    argv, option = BAD_OPTIONS[case]
    _refused(argv, option, capsys)
    assert list(tmp_path.iterdir()) == []  # nothing was written


def _one_line(capsys: pytest.CaptureFixture[str]) -> str:
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1, err
    return err[0]


@pytest.mark.parametrize("experiment", ["tsptw", "cvrptw"])
@pytest.mark.parametrize("where", ["file", "proc", "under_file"])
def test_experiment_out_must_be_a_folder_it_can_create(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], experiment: str, where: str
) -> None:
    a_file = tmp_path / "results"
    a_file.write_text("keep me\n")
    out = {"file": a_file, "proc": Path("/proc/x"), "under_file": a_file / "sub"}[where]
    instances = tmp_path / "instances"
    instances.mkdir()
    (instances / "R101.vrp").write_text("not read\n")
    argv = ["experiment", experiment, "--out", str(out), "--instance-dir", str(instances),
            "--instances", "R101"]  # fmt: skip
    assert main(argv) == 2
    line = _one_line(capsys)
    assert line.startswith(f"hqts: {out}: --out: ")
    assert a_file.read_text() == "keep me\n"


def test_solve_fallback_without_a_model_router_is_refused(
    capsys: pytest.CaptureFixture[str],
) -> None:
    # --sampler is refused with the classical router; --fallback was silently ignored.
    assert main(["solve", "--iterations", "5", "--quiet", "--fallback", "highs"]) == 2
    assert "a fallback sampler is for the cqm and nl routers only" in _one_line(capsys)
    assert main(["solve", "--iterations", "5", "--quiet", "--sampler", "highs"]) == 2
    assert "takes no sampler" in _one_line(capsys)


def test_cqm_export_num_vehicles_past_the_fleet_is_refused(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    from hqts.io import read_instance

    fleet = read_instance(demo_path()).num_vehicles
    lp = tmp_path / "m.lp"
    base = ["cqm", "export", DEMO, "--formulation", "cvrptw", "--first", "3", "-o", str(lp)]
    assert main([*base, "--num-vehicles", str(fleet + 1)]) == 2
    line = _one_line(capsys)
    assert f"--num-vehicles: {fleet + 1} is more than the instance's fleet of {fleet}" in line
    assert not lp.exists()
    assert main([*base, "--num-vehicles", "2"]) == 0 and lp.exists()
    assert main(["cqm", "export", DEMO, "--first", "3", "--num-vehicles", "2", "-o",
                 str(lp)]) == 2  # fmt: skip
    assert "--num-vehicles: is for --formulation cvrptw only" in _one_line(capsys)
