"""The helpers every sub-command shares (:mod:`hqts.cli.common`), as the commands use them."""

from __future__ import annotations

import json
import os
import shutil
from pathlib import Path

import pytest

from hqts.cli import main

DATA = Path(__file__).resolve().parents[1] / "data"


@pytest.fixture
def gen(tmp_path: Path) -> Path:
    """``gen100.vrp`` with its best-known ``gen100.sol`` beside it, in a scratch folder."""
    for name in ("gen100.vrp", "gen100.sol"):
        shutil.copy(DATA / name, tmp_path / name)
    return tmp_path / "gen100.vrp"


def _refused(capsys: pytest.CaptureFixture[str], cmd: list[str], victim: Path) -> str:
    before = victim.read_bytes()
    assert main(cmd) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1, err
    assert "is an input of this command" in err[0]
    assert victim.read_bytes() == before  # nothing was written over it
    return err[0]


def test_solve_refuses_to_replace_the_bks_it_reads_beside_the_instance(
    gen: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    sol = gen.with_suffix(".sol")
    line = _refused(capsys, ["solve", str(gen), "--iterations", "1", "--quiet",
                             "--sol", str(sol)], sol)  # fmt: skip
    assert line.startswith(f"hqts: {sol}: --sol: ")


@pytest.mark.parametrize("option", ["--bks", "--initial"])
def test_solve_refuses_to_replace_a_solution_it_reads(
    gen: Path, option: str, capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    given = tmp_path / "given.sol"
    shutil.copy(gen.with_suffix(".sol"), given)
    _refused(capsys, ["solve", str(gen), "--iterations", "1", "--quiet", option, str(given),
                      "--json", str(given)], given)  # fmt: skip


@pytest.mark.parametrize("link", ["symlink", "hardlink", "dotdot"])
def test_an_input_is_recognised_through_links(
    gen: Path, link: str, capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    alias = tmp_path / "alias.vrp"
    if link == "symlink":
        alias.symlink_to(gen)
    elif link == "hardlink":
        os.link(gen, alias)
    else:
        (tmp_path / "sub").mkdir()
        alias = tmp_path / "sub" / ".." / gen.name
    _refused(capsys, ["solve", str(gen), "--iterations", "1", "--quiet", "--html", str(alias)],
             gen)  # fmt: skip


def test_cqm_export_refuses_to_replace_its_instance(
    gen: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    _refused(capsys, ["cqm", "export", str(gen), "--first", "3", "-o", str(gen)], gen)


def test_report_refuses_to_replace_the_instance_its_result_names(
    gen: Path, capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    res = tmp_path / "res.json"
    assert main(["solve", str(gen), "--iterations", "5", "--quiet", "--json", str(res)]) in (0, 1)
    assert json.loads(res.read_text())["source"] == str(gen)
    capsys.readouterr()
    _refused(capsys, ["report", str(res), "-o", str(gen)], gen)
    _refused(capsys, ["report", str(res), "-o", str(res)], res)


def test_bench_refuses_side_files_that_are_its_instances(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    inst = tmp_path / "r.md"  # an instance under an odd name, named on its own
    inst.write_bytes((DATA / "gen100.vrp").read_bytes())
    line = _refused(capsys, ["bench", str(inst), "--solvers", "pyvrp", "--time-limit", "0.2",
                             "--seeds", "1", "--out", str(tmp_path / "r.csv")], inst)  # fmt: skip
    assert line.startswith(f"hqts: {inst}: --out: is an input")
    assert not (tmp_path / "r.csv").exists()
