"""The bench's files survive crashes and bad input (issue #12, items 1, 5, 11, 14).

Outputs are replaced, never rewritten in place; a results CSV damaged by a crash loses only
the damaged run, which is done again; a file that is not a bench CSV is refused with one
line and exit code 2; a bad ``--router`` is refused before any run; files of an instance
folder that are not instances are listed and left out.
"""

from __future__ import annotations

import json
import logging
import os
from pathlib import Path

import pytest

from hqts.base.errors import InputError
from hqts.experiments.reports import write_bench_report
from hqts.experiments.results import ResultsCSV
from hqts.experiments.runinfo import write_run_info
from hqts.experiments.runs import CSV_FIELDS, RunRow, RunSpec
from hqts.experiments.sweep import expand_instances, run_sweep

HEADER = ",".join(CSV_FIELDS) + "\n"


def _row(seed: int, instance: str = "C101", solver: str = "pyvrp") -> RunRow:
    return RunRow(
        instance,
        solver,
        "",
        seed,
        0.5,
        distance=827.3,
        routes=10,
        feasible=True,
        bks=827.3,
        gap_pct=0.0,
        runtime_s=0.5,
        solution="1 2 3|4 5",
        info=json.dumps({"found": True, "iterations": 10}),
    )


def _line(row: RunRow) -> str:
    """The exact text ResultsCSV.append writes for ``row`` (header excluded)."""
    import csv
    import io

    buf = io.StringIO()
    csv.DictWriter(buf, fieldnames=list(CSV_FIELDS), lineterminator="\n").writerow(row.to_csv())
    return buf.getvalue()


# --- item 1: outputs are replaced, not rewritten in place ---------------------------------------


def test_report_and_run_json_are_replaced_not_rewritten(tmp_path: Path) -> None:
    # A hard link keeps the old inode: a file rewritten in place changes under it too, a file
    # replaced by os.replace does not. So the link shows that a reader (or a crash) never sees
    # a half-written report.
    out = tmp_path / "results.csv"
    store = ResultsCSV(out)
    store.append(_row(1))
    rep = write_bench_report(out)
    info = write_run_info(tmp_path, ["hqts", "bench"], extra={"n": 1})
    outputs = [rep.markdown, rep.png, rep.instances_csv, info]
    before = {p: p.read_bytes() for p in outputs}
    for p in outputs:
        os.link(p, tmp_path / f"old-{p.name}")

    store.append(_row(2, instance="R101"))
    rep2 = write_bench_report(out)
    write_run_info(tmp_path, ["hqts", "bench"], extra={"n": 2})
    assert "R101" in rep2.markdown.read_text()
    for p in outputs:
        assert (tmp_path / f"old-{p.name}").read_bytes() == before[p], p.name
        assert p.read_bytes() != before[p], p.name
    assert json.loads(info.read_text())["previous"][0]["extra"] == {"n": 1}
    assert not list(tmp_path.glob(".*.tmp*"))  # no temporary file left behind


def test_a_figure_that_fails_midway_leaves_the_old_one(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    import matplotlib.figure

    out = tmp_path / "results.csv"
    ResultsCSV(out).append(_row(1))
    png = write_bench_report(out).png
    old = png.read_bytes()

    def broken_savefig(self: object, fname: object, **kw: object) -> None:
        Path(str(fname)).write_bytes(b"\x89PNG half")  # a disk that fills up mid-write
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(matplotlib.figure.Figure, "savefig", broken_savefig)
    with pytest.raises(OSError, match="No space"):
        write_bench_report(out)
    assert png.read_bytes() == old
    assert not list(tmp_path.glob(".*.tmp*"))


def _replaced(paths: list[Path], write: object) -> None:
    """Assert that calling ``write`` gives each of ``paths`` a new inode (os.replace), so a
    hard link to the old file keeps the old content whole."""
    import warnings

    inodes = {p: p.stat().st_ino for p in paths}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # matplotlib: an empty legend
        write()  # type: ignore[operator]
    for p in paths:
        assert p.stat().st_ino != inodes[p], p.name


@pytest.mark.solomon
def test_experiment_tables_and_figures_are_replaced(solomon_dir: Path, tmp_path: Path) -> None:
    import warnings

    from hqts.experiments.cvrptw import write_cvrptw_report
    from hqts.experiments.runs import format_solution
    from hqts.experiments.tsptw import write_tsptw_report
    from hqts.io import read_solution

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        t = write_tsptw_report([], tmp_path)
    _replaced(
        [t.tables_md, t.tables_csv, t.determinism_csv, t.violations_csv, t.figure],
        lambda: write_tsptw_report([], tmp_path),
    )
    sol = read_solution(solomon_dir / "C101.sol")
    rows = [
        RunRow(
            "C101", "pyvrp", "", 1, 1.0, distance=827.3, routes=len(sol.routes), feasible=True,
            bks=827.3, gap_pct=0.0, solution=format_solution(sol.routes),
        )
    ]  # fmt: skip
    c = write_cvrptw_report(rows, tmp_path, solomon_dir)
    _replaced(
        [c.table_csv, c.table_md, c.gaps_png, c.routes_png],
        lambda: write_cvrptw_report(rows, tmp_path, solomon_dir),
    )
    assert not list(tmp_path.glob(".*.tmp*"))


def test_each_row_is_one_write_then_fsync(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    out = tmp_path / "r.csv"
    ResultsCSV(out).append(_row(1))
    writes: list[bytes] = []
    events: list[str] = []
    real_write, real_fsync = os.write, os.fsync

    def spy_write(fd: int, data: bytes) -> int:
        writes.append(bytes(data))
        events.append("write")
        return real_write(fd, data)

    def spy_fsync(fd: int) -> None:
        events.append("fsync")
        real_fsync(fd)

    monkeypatch.setattr(os, "write", spy_write)
    monkeypatch.setattr(os, "fsync", spy_fsync)
    ResultsCSV(out).append(_row(2))
    assert writes == [_line(_row(2)).encode()]
    assert events == ["write", "fsync"]


# --- item 5: a damaged CSV loses only the damaged run ------------------------------------------


def test_a_row_cut_inside_the_solution_is_not_a_finished_run(
    tmp_path: Path, caplog: pytest.LogCaptureFixture
) -> None:
    out = tmp_path / "r.csv"
    bad = RunSpec(str(tmp_path / "R199.vrp"), "pyvrp", 1, 0.5)  # no such file: fails fast
    cut = _line(RunRow("R199", "pyvrp", "", 1, 0.5, distance=1.0, solution="1 2 3|4 5"))
    cut = cut[: cut.index("|4")]  # the crash came inside the solution field
    out.write_text(HEADER + _line(_row(1)) + cut)
    store = ResultsCSV(out)
    assert [r.seed for r in store.rows()] == [1]
    assert bad.key() not in store.done_keys()

    caplog.set_level(logging.WARNING)
    rows = run_sweep([bad], out, isolate=False)
    assert len(rows) == 1 and "no such" in rows[0].error  # done again
    assert "dropped 1 damaged line(s)" in caplog.text
    text = out.read_text()
    assert text == HEADER + _line(_row(1)) + _line(rows[0])  # the cut text is gone ...
    assert (tmp_path / "r.csv.damaged").read_text() == cut + "\n"  # ... but kept aside


@pytest.mark.solomon
def test_cli_says_on_stderr_how_many_lines_it_dropped(solomon_dir: Path, tmp_path: Path) -> None:
    import subprocess
    import sys

    out = tmp_path / "r.csv"
    cut = _line(RunRow("C101", "pyvrp", "", 1, 0.3, distance=1.0, solution="1 2 3|4 5"))
    out.write_text(HEADER + cut[: cut.index("|4")])  # the crash came inside `solution`
    argv = [sys.executable, "-m", "hqts", "bench", str(solomon_dir / "C101.vrp")]
    argv += ["--solvers", "pyvrp", "--time-limit", "0.3", "--seeds", "1", "--out", str(out)]
    env = {**os.environ, "PYTHONPATH": str(Path(__file__).resolve().parents[2])}
    proc = subprocess.run(
        [*argv, "--quiet"], env=env, capture_output=True, text=True, timeout=120, check=False
    )
    assert proc.returncode == 0, proc.stderr
    assert "dropped 1 damaged line(s) at the end, from line 2" in proc.stderr
    rows = ResultsCSV(out).rows()
    assert [(r.instance, r.seed, r.ok) for r in rows] == [("C101", 1, True)]  # run again


def test_a_row_cut_inside_info_does_not_swallow_the_next(tmp_path: Path) -> None:
    out = tmp_path / "r.csv"
    cut = _line(_row(2))
    cut = cut[: cut.index("iterations")]  # inside the quoted JSON of `info`
    out.write_text(HEADER + _line(_row(1)) + cut)
    store = ResultsCSV(out)
    assert [r.seed for r in store.rows()] == [1]
    store.append(_row(3))
    assert [r.seed for r in store.rows()] == [1, 3]
    assert [r.seed for r in ResultsCSV(out).latest()] == [1, 3]
    assert out.read_text().endswith(_line(_row(3)))


def test_a_last_row_with_unparsable_info_is_damaged(tmp_path: Path) -> None:
    out = tmp_path / "r.csv"
    row = _row(2)
    row.info = "{not json"
    out.write_text(HEADER + _line(_row(1)) + _line(row))
    store = ResultsCSV(out)
    assert [r.seed for r in store.rows()] == [1]
    assert store.repair() == 1
    assert out.read_text() == HEADER + _line(_row(1))


def test_a_damaged_row_in_the_middle_is_ignored_and_kept(
    tmp_path: Path, caplog: pytest.LogCaptureFixture
) -> None:
    out = tmp_path / "r.csv"
    text = HEADER + _line(_row(1)) + "C101,pyvrp,,2,0.5,827.3\n" + _line(_row(3))
    out.write_text(text)
    caplog.set_level(logging.WARNING)
    store = ResultsCSV(out)
    assert [r.seed for r in store.rows()] == [1, 3]
    assert store.repair() == 0 and out.read_text() == text
    assert [r.seed for r in store.latest()] == [1, 3]
    assert caplog.text.count("r.csv:3: damaged row ignored") == 1  # said once


def test_a_csv_with_another_header_is_refused(tmp_path: Path) -> None:
    out = tmp_path / "r.csv"
    out.write_text("name,value\nx,1\n")
    with pytest.raises(InputError, match="header") as err:
        ResultsCSV(out).append(_row(1))
    assert err.value.line == 1
    with pytest.raises(InputError, match="header"):
        run_sweep([RunSpec(str(tmp_path / "R199.vrp"), "pyvrp", 1, 0.5)], out, isolate=False)
    assert out.read_text() == "name,value\nx,1\n"


def _cli(argv: list[str], capsys: pytest.CaptureFixture[str]) -> tuple[int, str]:
    from hqts.cli import main

    code = main(argv)
    return code, capsys.readouterr().err


@pytest.mark.solomon
def test_cli_refuses_another_header_with_one_line(
    solomon_dir: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "r.csv"
    out.write_text("name,value\nx,1\n")
    argv = ["bench", str(solomon_dir / "C101.vrp"), "--solvers", "pyvrp", "--time-limit", "0.3"]
    code, err = _cli([*argv, "--seeds", "1", "--out", str(out)], capsys)
    assert code == 2
    assert err.strip().splitlines() == [err.strip()] and f"{out}:1:" in err
    assert out.read_text() == "name,value\nx,1\n" and not (tmp_path / "run.json").exists()


# --- item 11: a binary --out -------------------------------------------------------------------


@pytest.mark.solomon
def test_cli_binary_out_is_one_line_and_exit_2(
    solomon_dir: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "r.csv"
    blob = bytes(range(256)) * 4
    out.write_bytes(blob)
    argv = ["bench", str(solomon_dir / "C101.vrp"), "--solvers", "pyvrp", "--time-limit", "0.3"]
    argv += ["--seeds", "1", "--out", str(out)]
    code, err = _cli(argv, capsys)
    assert code == 2
    assert len(err.strip().splitlines()) == 1 and "Traceback" not in err
    assert str(out) in err and "NUL" in err
    assert out.read_bytes() == blob and not (tmp_path / "run.json").exists()
    out.write_bytes(b"instance,solver\n\xff\xfe\n")  # no NUL, not UTF-8 either
    code, err = _cli(argv, capsys)
    assert code == 2 and len(err.strip().splitlines()) == 1 and "UTF-8" in err
    assert out.read_bytes() == b"instance,solver\n\xff\xfe\n"


# --- item 14: --router checked first; non-instances skipped -------------------------------------


@pytest.mark.parametrize(
    ("router", "match"),
    [
        ("quantum", "unknown router"),
        ("cqm:tsptw-nope", "formulation"),
        ("cqm::anneal", "anneal"),
        ("cqm:tsptw-arrival:highs:x", "unknown routing mode"),
        ("cqm:tsptw-arrival:highs:async", "remote sampler"),  # HiGHS is local: sequential
        ("cqm:tsptw-arrival:highs:async:x", "name[:formulation[:sampler[:mode]]]"),
    ],
)
@pytest.mark.solomon
def test_cli_checks_the_router_before_running_anything(
    router: str, match: str, solomon_dir: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "r.csv"
    argv = ["bench", str(solomon_dir / "C101.vrp"), "--solvers", "hqts", "--router", router]
    code, err = _cli([*argv, "--time-limit", "0.1", "--out", str(out)], capsys)
    assert code == 2
    assert len(err.strip().splitlines()) == 1 and "--router" in err and match in err
    assert not out.exists() and not (tmp_path / "run.json").exists()


@pytest.mark.solomon
def test_non_instance_files_in_a_folder_are_listed_and_skipped(
    solomon_dir: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    folder = tmp_path / "inst"
    folder.mkdir()
    (folder / "C101.vrp").symlink_to(solomon_dir / "C101.vrp")  # linked, not copied
    (folder / "C101.sol").symlink_to(solomon_dir / "C101.sol")
    (folder / "README.txt").write_text("Instances of the Solomon set, from the VRP-REP site.\n")
    (folder / "broken.vrp").write_bytes(b"\x00\x01binary")
    out = tmp_path / "r.csv"
    argv = ["bench", str(folder), "--solvers", "pyvrp", "--time-limit", "0.3", "--seeds", "1"]
    code, err = _cli([*argv, "--out", str(out), "--quiet"], capsys)
    assert code == 0
    rows = ResultsCSV(out).rows()
    assert [(r.instance, r.ok) for r in rows] == [("C101", True)]  # no failed runs added
    assert err.count("README.txt") == 1 and err.count("broken.vrp") == 1
    assert "skipped 2 file(s) that are not instances" in err

    skipped: list[tuple[Path, str]] = []
    assert expand_instances([folder], skipped) == [folder / "C101.vrp"]
    assert sorted(p.name for p, _ in skipped) == ["README.txt", "broken.vrp"]
