"""The benchmark harness: many (instance, solver, seed) runs, one CSV row each.

Protocol (see ``benchmarks/README.md``):

* every run gets the same wall-clock limit and its own seed, and runs in its own Python
  process (:func:`run_isolated`), so that a crash or a run that overruns its limit is
  recorded in its row and cannot take the sweep down;
* runs go in parallel over local processes (:class:`concurrent.futures.ProcessPoolExecutor`,
  one solver process per job) or on an existing Dask cluster (``dask.distributed``);
* each finished run is appended to the CSV and flushed at once; a rerun of the same sweep
  skips the runs already in the CSV (resume after a crash or Ctrl-C);
* every answer is judged by the project's checker (:func:`hqts.evaluation.check_solution`);
  the gap to the best-known solution (BKS, the ``.sol`` file with the same stem beside the
  instance) is ``100 (distance - BKS) / BKS``, for feasible answers only.
"""

from __future__ import annotations

import csv
import io
import json
import logging
import math
import os
import re
import subprocess
import sys
import time
import traceback
from collections.abc import Callable, Iterable, Iterator, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from dataclasses import asdict, dataclass, field, fields
from pathlib import Path
from typing import Any

from hqts.atomic import atomic_path, atomic_write_text
from hqts.bks import find_bks, gap_pct
from hqts.errors import InputError, SolverUnavailableError

logger = logging.getLogger(__name__)

#: The columns of the results CSV, in order.
CSV_FIELDS = (
    "instance",
    "solver",
    "router",
    "seed",
    "time_limit",
    "distance",
    "routes",
    "feasible",
    "bks",
    "gap_pct",
    "runtime_s",
    "error",
    "solution",
    "info",
)

#: Solvers the harness knows.
SOLVERS = ("hqts", "ortools", "pyvrp")

#: Solomon families in report order; ``all`` is every instance together.
FAMILIES = ("C1", "C2", "R1", "R2", "RC1", "RC2")

#: Marker of the result line a child process prints.
_ROW_MARK = "HQTS-BENCH-ROW "

#: Extra seconds a run may take beyond its time limit (start-up, model building, the last
#: iteration) before it is killed as overrunning.
DEFAULT_GRACE_S = 60.0


# ----------------------------------------------------------------------------- data


@dataclass(frozen=True)
class RunSpec:
    """One run of a sweep.

    Attributes
    ----------
    instance
        Path of the ``.vrp`` file (made absolute, so that remote workers find it on a shared
        file system).
    solver
        ``"hqts"``, ``"ortools"`` or ``"pyvrp"``.
    seed
        The run's seed.
    time_limit
        Wall-clock limit in seconds.
    router
        HQTS only: the router, ``name[:formulation[:sampler]]`` (e.g. ``"classical"``,
        ``"cqm:tsptw-arrival:highs"``); empty for the baselines.
    """

    instance: str
    solver: str
    seed: int
    time_limit: float
    router: str = ""

    @property
    def name(self) -> str:
        """The instance name as written in the CSV (the file stem)."""
        return Path(self.instance).stem

    @property
    def label(self) -> str:
        """Solver label of the reports: ``hqts/classical``, ``ortools``, ..."""
        return solver_label(self.solver, self.router)

    def key(self) -> tuple[str, str, str, int, str]:
        """Identity of the run in the CSV (used to resume)."""
        return run_key(self.name, self.solver, self.router, self.seed, self.time_limit)


@dataclass
class RunRow:
    """One row of the results CSV (see :data:`CSV_FIELDS`).

    Attributes
    ----------
    instance, solver, router, seed, time_limit
        The run (see :class:`RunSpec`).
    distance
        Total distance per the project's checker (``None`` when there is no solution).
    routes
        Number of routes (vehicles).
    feasible
        The checker's verdict.
    bks
        Best-known distance, from the ``.sol`` beside the instance (``None`` when absent).
    gap_pct
        ``100 (distance - bks) / bks`` for a feasible answer, else ``None``.
    runtime_s
        Seconds the solver took, as measured in the run's process.
    error
        Empty on success; else what went wrong (exception, crash, time-out).
    solution
        The routes, customers separated by spaces and routes by ``|``.
    info
        Solver details, as JSON.
    """

    instance: str
    solver: str
    router: str
    seed: int
    time_limit: float
    distance: float | None = None
    routes: int | None = None
    feasible: bool = False
    bks: float | None = None
    gap_pct: float | None = None
    runtime_s: float | None = None
    error: str = ""
    solution: str = ""
    info: str = ""

    @property
    def label(self) -> str:
        return solver_label(self.solver, self.router)

    @property
    def ok(self) -> bool:
        """The run finished without error."""
        return not self.error

    def key(self) -> tuple[str, str, str, int, str]:
        return run_key(self.instance, self.solver, self.router, self.seed, self.time_limit)

    def route_list(self) -> list[list[int]]:
        """The routes of :attr:`solution` as lists of customers."""
        return parse_solution(self.solution)

    def to_csv(self) -> dict[str, str]:
        """The row as CSV strings."""
        out: dict[str, str] = {}
        for f in fields(self):
            value = getattr(self, f.name)
            if value is None:
                out[f.name] = ""
            elif f.name == "time_limit":
                out[f.name] = f"{float(value):g}"
            elif isinstance(value, bool):
                out[f.name] = "true" if value else "false"
            elif isinstance(value, float):
                out[f.name] = f"{value:.4f}".rstrip("0").rstrip(".") if math.isfinite(value) else ""
            else:
                out[f.name] = str(value)
        return out

    @classmethod
    def from_csv(cls, rec: dict[str, str | None]) -> RunRow:
        """Parse a CSV record; raises ``ValueError`` on a damaged one (e.g. a cut last line)."""
        if any(rec.get(k) is None for k in CSV_FIELDS[:12]):
            raise ValueError("incomplete row")

        def num(key: str) -> float | None:
            text = rec.get(key) or ""
            return float(text) if text.strip() else None

        routes = num("routes")
        return cls(
            instance=str(rec["instance"]),
            solver=str(rec["solver"]),
            router=str(rec["router"] or ""),
            seed=int(str(rec["seed"])),
            time_limit=float(str(rec["time_limit"])),
            distance=num("distance"),
            routes=None if routes is None else int(routes),
            feasible=str(rec["feasible"]).strip().lower() in ("true", "1", "yes"),
            bks=num("bks"),
            gap_pct=num("gap_pct"),
            runtime_s=num("runtime_s"),
            error=str(rec.get("error") or ""),
            solution=str(rec.get("solution") or ""),
            info=str(rec.get("info") or ""),
        )


@dataclass(frozen=True)
class SweepProgress:
    """Where a sweep stands, passed to the progress callback.

    Attributes
    ----------
    total
        Runs to do in this invocation (those already in the CSV excluded).
    done
        Runs finished, failed ones included.
    running
        Runs under way (an estimate on a Dask cluster).
    failed
        Finished runs with an error.
    skipped
        Runs found in the CSV and not run again.
    last
        The row that just finished, if any.
    """

    total: int
    done: int
    running: int
    failed: int
    skipped: int = 0
    last: RunRow | None = None


ProgressCallback = Callable[[SweepProgress], None]


def solver_label(solver: str, router: str = "") -> str:
    """``hqts/<router>`` for HQTS, the solver's name for a baseline."""
    return f"{solver}/{router}" if router else solver


def run_key(
    instance: str, solver: str, router: str, seed: int, time_limit: float
) -> tuple[str, str, str, int, str]:
    """The identity of a run, normalised so that CSV text and specs compare equal."""
    return (str(instance), str(solver), str(router or ""), int(seed), f"{float(time_limit):g}")


def format_solution(routes: Iterable[Sequence[int]]) -> str:
    """Routes as text: ``"1 2 3|4 5"``."""
    return "|".join(" ".join(str(int(c)) for c in r) for r in routes if len(r))


def parse_solution(text: str) -> list[list[int]]:
    """Inverse of :func:`format_solution`."""
    return [[int(c) for c in part.split()] for part in text.split("|") if part.strip()]


def family(name: str) -> str:
    """Solomon family of an instance name: ``"R101"`` -> ``"R1"``; ``"other"`` if none."""
    m = re.match(r"^(RC|R|C)([12])", Path(name).stem.upper())
    return m.group(1) + m.group(2) if m else "other"


def check_router(text: str) -> None:
    """Fail before a sweep on a router that cannot be built, not once per run.

    The combination is checked by :func:`hqts.routing.registry.make_router`; a cloud sampler
    (``leap``, ``qpu``, ``nl``) also needs a token.

    Raises
    ------
    InputError
        For a malformed or unknown router, formulation or sampler (the message names
        ``--router`` and the valid choices).
    SolverUnavailableError
        For a cloud sampler without a token.
    """
    from hqts.routing.registry import RouterSpec

    try:
        spec = RouterSpec.parse(text)
        spec.build()
    except InputError as exc:
        raise InputError(f"{text!r}: {exc.message}", field="--router") from None
    if spec.needs_cloud:
        from hqts.cqm.samplers.cloud import require_token

        require_token()  # the cloud needs a token: fail before the sweep, not in every row


# ----------------------------------------------------------------------------- running


def hqts_available() -> bool:
    """Whether the HQTS solver (``hqts.solver``) is part of this build."""
    import importlib.util

    return importlib.util.find_spec("hqts.solver") is not None


def check_solvers(solvers: Iterable[str]) -> None:
    """Fail early, before a sweep, when a solver cannot run here.

    Raises
    ------
    SolverUnavailableError
        For an unknown solver or a missing package.
    """
    import importlib.util

    needs = {"ortools": "ortools", "pyvrp": "pyvrp", "hqts": "hqts.solver"}
    for s in solvers:
        if s not in needs:
            raise SolverUnavailableError(f"unknown solver {s!r}; choose from {list(SOLVERS)}")
        if importlib.util.find_spec(needs[s]) is None:
            raise SolverUnavailableError(f"solver {s!r} needs {needs[s]!r}, which is not installed")


def _solve(spec: RunSpec, instance: Any) -> tuple[list[list[int]] | None, float, dict[str, Any]]:
    """Run the solver of ``spec``; returns (routes or None, runtime, info)."""
    if spec.solver == "hqts":
        from hqts.routing.registry import RouterSpec
        from hqts.solver import solve
        from hqts.stop import MaxRuntime

        router = RouterSpec.parse(spec.router or "classical").build()
        t0 = time.perf_counter()
        res = solve(instance, MaxRuntime(spec.time_limit), seed=spec.seed, router=router)
        runtime = time.perf_counter() - t0
        stats = res.stats
        info: dict[str, Any] = {
            "iterations": res.iterations,
            "router": res.router,
            "router_calls": stats.router_calls,
            "cache_hits": stats.cache_hits,
            "trajectories": stats.trajectories,
            "repairs": dict(stats.repairs),
            "solver_distance": res.distance,
            "interrupted": res.interrupted,
        }
        if router is not None:
            from hqts.routing.cqm_router import sampler_report

            # What ran, not what the --router text asked for (a fallback says so).
            info["formulation"] = getattr(router, "formulation", None)
            info.update(sampler_report(router, stats.calls))
        return [list(r) for r in res.routes], runtime, info
    if spec.solver in ("ortools", "pyvrp"):
        from hqts.baselines import get_baseline

        out = get_baseline(spec.solver)(instance, spec.time_limit, spec.seed)
        info = dict(out.info)
        if "violations" in info:
            info["violations"] = info["violations"][:5]
        routes = [list(r) for r in out.routes] if out.info.get("found", True) else None
        return routes, out.runtime_s, info
    raise SolverUnavailableError(f"unknown solver {spec.solver!r}; choose from {list(SOLVERS)}")


def _sampler_never_ran(info: dict[str, Any]) -> str:
    """An error when the requested sampler solved none of the routes, else ``""``.

    Such a run (Leap unreachable: every call fell back or kept its route) would otherwise
    be summarised under ``hqts/cqm:...:leap`` although Leap never ran; its row keeps the
    answer, but as a failed run it is left out of the mean gaps.
    """
    requested = info.get("requested_sampler")
    ran = info.get("sampler_calls") or {}
    not_run = int(info.get("fallback_calls") or 0) + int(info.get("kept_calls") or 0)
    if not requested or not not_run or ran.get(requested):
        return ""
    why = info.get("fallback_reason") or "unknown"
    text = f"sampler {requested} never ran ({not_run} calls fell back or kept their route: {why})"
    return text[:500]


def execute(spec: RunSpec) -> RunRow:
    """Do one run in this process and judge it; an exception becomes the row's ``error``.

    Parameters
    ----------
    spec
        The run.

    Returns
    -------
    RunRow
        Distance and feasibility per :func:`hqts.evaluation.check_solution` on the instance
        read under the DIMACS convention.
    """
    from hqts.evaluation import check_solution, round_cost
    from hqts.io import read_instance

    row = RunRow(spec.name, spec.solver, spec.router, spec.seed, spec.time_limit)
    try:
        row.bks = find_bks(spec.instance)
    except Exception as exc:  # noqa: BLE001 - a bad .sol must not stop the run
        logger.warning("%s: cannot read the BKS: %s", spec.name, exc)
    t0 = time.perf_counter()
    try:
        instance = read_instance(spec.instance, "dimacs")
        routes, runtime, info = _solve(spec, instance)
    except Exception as exc:  # noqa: BLE001 - recorded in the row, the sweep goes on
        row.runtime_s = time.perf_counter() - t0
        row.error = f"{type(exc).__name__}: {exc}".replace("\n", " ")[:500]
        logger.debug("run %s failed:\n%s", spec, traceback.format_exc())
        return row
    row.runtime_s = runtime
    row.info = json.dumps(info, default=str, separators=(",", ":"))
    if routes is None:
        row.error = "no solution found"
        return row
    report = check_solution(instance, routes)
    row.distance = round_cost(instance, report.distance)
    row.routes = report.num_routes
    row.feasible = report.feasible
    row.solution = format_solution(routes)
    row.gap_pct = gap_pct(row.distance, row.bks) if row.feasible else None
    row.error = _sampler_never_ran(info)
    return row


def run_isolated(spec: RunSpec, timeout_s: float | None = None) -> RunRow:
    """Do one run in a fresh Python process and return its row.

    A crash (segfault, out of memory, ``sys.exit``) or a run that exceeds ``timeout_s`` is
    turned into a row whose ``error`` says so; nothing is raised. A plain subprocess is used
    (not :mod:`multiprocessing`) so that this also works inside daemonic Dask workers.

    Parameters
    ----------
    spec
        The run.
    timeout_s
        Seconds after which the process is killed; default ``time_limit + max(time_limit,
        DEFAULT_GRACE_S)``.
    """
    if timeout_s is None:
        timeout_s = spec.time_limit + max(spec.time_limit, DEFAULT_GRACE_S)
    payload = json.dumps(asdict(spec))
    t0 = time.perf_counter()
    row = RunRow(spec.name, spec.solver, spec.router, spec.seed, spec.time_limit)
    try:
        proc = subprocess.run(
            [sys.executable, "-m", "hqts.experiments.bench", "--child"],
            input=payload,
            capture_output=True,
            text=True,
            timeout=timeout_s,
            check=False,
        )
    except subprocess.TimeoutExpired:
        row.runtime_s = time.perf_counter() - t0
        row.error = f"timed out: killed after {timeout_s:g} s (limit {spec.time_limit:g} s)"
        try:
            row.bks = find_bks(spec.instance)
        except Exception:  # noqa: BLE001
            pass
        return row
    for line in reversed(proc.stdout.splitlines()):
        if line.startswith(_ROW_MARK):
            return RunRow(**json.loads(line[len(_ROW_MARK) :]))
    tail = " ".join(proc.stderr.strip().splitlines()[-3:])
    row.runtime_s = time.perf_counter() - t0
    row.error = f"crashed (exit code {proc.returncode}): {tail}"[:500]
    return row


def _child_main() -> int:
    """Entry point of the process started by :func:`run_isolated`."""
    spec = RunSpec(**json.loads(sys.stdin.read()))
    row = execute(spec)
    sys.stdout.write("\n" + _ROW_MARK + json.dumps(asdict(row)) + "\n")
    sys.stdout.flush()
    return 0


def _work(spec: RunSpec, isolate: bool, timeout_s: float | None) -> RunRow:
    """What a pool or cluster worker does with one spec (module level: picklable)."""
    return run_isolated(spec, timeout_s) if isolate else execute(spec)


# ----------------------------------------------------------------------------- CSV


@dataclass
class CSVScan:
    """A results CSV read record by record, with what is damaged in it.

    Attributes
    ----------
    header
        The column names of the first line (empty for a new or empty file).
    records
        ``(line, record)`` for every sound record after the header, ``line`` being the
        1-based line on which it starts.
    damaged_lines
        First lines of the damaged records *before* the last one: they are ignored (and
        their runs done again) but left in the file, since good rows follow them.
    tail_offset
        Byte offset at which a damaged last record starts, or ``None`` when the file ends
        with a sound record.
    tail_line
        The line on which that damaged last record starts (0 when there is none).
    tail_lines
        Physical lines in the damaged last record.
    """

    header: list[str] = field(default_factory=list)
    records: list[tuple[int, dict[str, str]]] = field(default_factory=list)
    damaged_lines: list[int] = field(default_factory=list)
    tail_offset: int | None = None
    tail_line: int = 0
    tail_lines: int = 0


RecordCheck = Callable[[dict[str, str]], None]


def _split_records(data: bytes) -> Iterator[tuple[int, int, int, bytes]]:
    """``(offset, first line, physical lines, bytes)`` of each CSV record of ``data``.

    A record ends at a newline outside quotes. Quotes are escaped by doubling them in CSV,
    so a record is inside a quoted field exactly when it holds an odd number of ``"``;
    counting them gives the same split as :mod:`csv` and, unlike it, the byte offsets.
    """
    offset, line, start, start_line, quotes, count = 0, 1, 0, 1, 0, 0
    for raw in data.split(b"\n"):
        end = offset + len(raw) + 1  # the newline split() removed
        count += 1
        quotes += raw.count(b'"')
        if quotes % 2 == 0 or end > len(data):
            yield start, start_line, count, data[start : min(end, len(data))]
            start, start_line, quotes, count = end, line + 1, 0, 0
        offset = end
        line += 1


def _parse_record(chunk: bytes) -> list[str] | None:
    """The fields of one complete record, or ``None`` when it is cut or unparsable."""
    if not chunk.endswith(b"\n") or chunk.count(b'"') % 2:
        return None
    try:
        rows = list(csv.reader(io.StringIO(chunk.decode("utf-8"), newline="")))
    except (csv.Error, UnicodeDecodeError):
        return None
    return rows[0] if len(rows) == 1 else None


def scan_csv(
    path: str | Path, columns: Sequence[str] | None = None, check: RecordCheck | None = None
) -> CSVScan:
    """Read a CSV written by :func:`append_record`, finding what a crash may have damaged.

    A record is damaged when it lacks its final newline, ends inside a quoted field, has a
    number of fields other than the header's, or fails ``check``. A damaged *last* record is
    what a crash in the middle of an append leaves: :func:`repair_tail` cuts it off.

    Parameters
    ----------
    path
        The CSV; a missing file scans as empty.
    columns
        The header the file must have; ``None`` accepts the file's own.
    check
        Raises ``ValueError`` (or ``TypeError``/``KeyError``) on a record that is not sound.

    Raises
    ------
    InputError
        For a file that is not UTF-8 text, or whose header is not ``columns``.
    """
    p = Path(path)
    scan = CSVScan()
    if not p.exists() or p.stat().st_size == 0:
        return scan
    try:
        data = p.read_bytes()
    except OSError as exc:
        raise InputError(f"cannot be read ({exc.strerror or exc})", p) from None
    _check_text(p, data)
    chunks = list(_split_records(data))
    off, line, nlines, first = chunks[0]
    head = _parse_record(first)
    if head is None or (columns is not None and head != list(columns)):
        if columns is not None and _is_cut_header(first, columns) and len(chunks) == 1:
            # A crash while writing the header of a new file: nothing but the cut header.
            scan.header = list(columns)
            scan.tail_offset, scan.tail_line, scan.tail_lines = off, line, nlines
            return scan
        expected = ",".join(columns) if columns is not None else "a CSV header"
        raise InputError(
            f"the header is not that of this results file (expected {expected}); "
            "choose another file name",
            p,
            1,
        )
    scan.header = head
    width = len(head)
    body = [c for c in chunks[1:] if c[3].strip()]  # blank lines are no records
    for k, (off, line, nlines, chunk) in enumerate(body):
        fields_ = _parse_record(chunk)
        ok = fields_ is not None and len(fields_) == width
        if ok and fields_ is not None:
            rec = dict(zip(head, fields_, strict=True))
            try:
                if check is not None:
                    check(rec)
            except (ValueError, TypeError, KeyError):
                ok = False
            else:
                scan.records.append((line, rec))
        if not ok:
            if k == len(body) - 1:
                scan.tail_offset, scan.tail_line, scan.tail_lines = off, line, nlines
            else:
                scan.damaged_lines.append(line)
    return scan


def _check_text(path: Path, data: bytes) -> None:
    """Refuse a binary file: appending rows to it would damage it further."""
    if b"\x00" in data:
        line = data[: data.index(b"\x00")].count(b"\n") + 1
        raise InputError("not a CSV text file (contains NUL bytes)", path, line)
    try:
        data.decode("utf-8")
    except UnicodeDecodeError as exc:
        line = data[: exc.start].count(b"\n") + 1
        raise InputError(f"not a UTF-8 CSV text file ({exc.reason})", path, line) from None


def _is_cut_header(chunk: bytes, columns: Sequence[str]) -> bool:
    header = (",".join(columns) + "\n").encode("utf-8")
    return not chunk.endswith(b"\n") and header.startswith(chunk)


def repair_tail(path: str | Path, scan: CSVScan) -> int:
    """Cut a damaged last record off the file; return the physical lines removed.

    The cut text is appended to ``<path>.damaged`` first, so that nothing the file held is
    lost; the next row then starts on a clean line.
    """
    if scan.tail_offset is None:
        return 0
    p = Path(path)
    with p.open("rb+") as fh:
        fh.seek(scan.tail_offset)
        cut = fh.read()
        keep = p.with_name(p.name + ".damaged")
        with keep.open("ab") as side:
            side.write(cut if cut.endswith(b"\n") else cut + b"\n")
            side.flush()
            os.fsync(side.fileno())
        fh.truncate(scan.tail_offset)
        fh.flush()
        os.fsync(fh.fileno())
    logger.warning(
        "%s: dropped %d damaged line(s) at the end, from line %d (a run cut by a crash; "
        "it is run again); the text is kept in %s",
        p,
        scan.tail_lines,
        scan.tail_line,
        keep,
    )
    lines = scan.tail_lines
    scan.tail_offset, scan.tail_line, scan.tail_lines = None, 0, 0
    return lines


def _check_run_record(rec: dict[str, str]) -> None:
    """A bench row is sound when it parses and its ``info`` is empty or a JSON object."""
    RunRow.from_csv(dict(rec))
    info = rec.get("info") or ""
    if info and not isinstance(json.loads(info), dict):
        raise ValueError("info is not a JSON object")


class ResultsCSV:
    """The append-only results file.

    Rows are appended one at a time, each in one write followed by ``fsync``, so that a
    crash loses at most the run in progress. A damaged last line (cut by a crash) is cut
    off before the next append and its run done again; a file with another header, or
    not a text file, is refused (:class:`hqts.errors.InputError`).
    """

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        self._warned: set[int] = set()

    def scan(self) -> CSVScan:
        """The file's sound rows and damage (see :func:`scan_csv`)."""
        scan = scan_csv(self.path, CSV_FIELDS, _check_run_record)
        for line in scan.damaged_lines:
            if line not in self._warned:  # once per line, however often the file is read
                self._warned.add(line)
                logger.warning(
                    "%s:%d: damaged row ignored (its run is done again)", self.path, line
                )
        return scan

    def check(self) -> None:
        """Raise :class:`hqts.errors.InputError` when the file cannot take bench rows."""
        scan_csv(self.path, CSV_FIELDS, _check_run_record)

    def repair(self) -> int:
        """Cut a damaged last row off the file; return the lines removed."""
        return repair_tail(self.path, self.scan())

    def rows(self) -> list[RunRow]:
        """Every sound row, in file order (a damaged last line is left out)."""
        return [RunRow.from_csv(dict(rec)) for _, rec in self.scan().records]

    def latest(self) -> list[RunRow]:
        """One row per run: the last one written (a retried run replaces its failure)."""
        by_key: dict[tuple[str, str, str, int, str], RunRow] = {}
        for row in self.rows():
            by_key[row.key()] = row
        return list(by_key.values())

    def done_keys(self, retry_errors: bool = False) -> set[tuple[str, str, str, int, str]]:
        """Keys of the runs already recorded (failed ones too, unless ``retry_errors``)."""
        return {r.key() for r in self.latest() if r.ok or not retry_errors}

    def append(self, row: RunRow) -> None:
        """Append one row (writing the header first in a new file) and flush it to disk."""
        append_record(self.path, CSV_FIELDS, row.to_csv(), _check_run_record)


def read_records(path: str | Path, columns: Sequence[str] | None = None) -> list[dict[str, str]]:
    """The sound records of a CSV file (none when it does not exist).

    A damaged last record (cut by a crash) is left out; see :func:`scan_csv`.
    """
    return [rec for _, rec in scan_csv(path, columns).records]


def append_record(
    path: str | Path,
    columns: Sequence[str],
    record: dict[str, Any],
    check: RecordCheck | None = None,
) -> None:
    """Append one record to a CSV file in one write, and ``fsync`` it.

    The header is written first when the file is new. When the file does not end cleanly
    (a crash cut its last record), the damaged record is cut off first (:func:`repair_tail`)
    so that the new one starts on a line of its own.

    Raises
    ------
    InputError
        For a file whose header is not ``columns`` or that is not text.
    """
    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    if p.exists() and p.stat().st_size > 0:
        if not _ends_with_newline(p):
            repair_tail(p, scan_csv(p, columns, check))
        else:
            _check_header(p, columns)
    new = not p.exists() or p.stat().st_size == 0
    buf = io.StringIO()
    writer = csv.DictWriter(
        buf, fieldnames=list(columns), lineterminator="\n", extrasaction="ignore"
    )
    if new:
        writer.writeheader()
    writer.writerow({k: "" if v is None else v for k, v in record.items()})
    _append_bytes(p, buf.getvalue().encode("utf-8"))


def _check_header(path: Path, columns: Sequence[str]) -> None:
    """Refuse to append to a CSV with another header (reads the first line only)."""
    with path.open("rb") as fh:
        first = fh.readline()
    expected = ",".join(columns).encode("utf-8")
    if first.rstrip(b"\r\n") != expected:  # a file saved with CRLF line ends is still ours
        _check_text(path, first)
        raise InputError(
            f"the header is not that of this results file (expected {','.join(columns)}); "
            "choose another file name",
            path,
            1,
        )


def _ends_with_newline(path: Path) -> bool:
    with path.open("rb") as fh:
        fh.seek(-1, os.SEEK_END)
        return fh.read(1) == b"\n"


def _append_bytes(path: Path, data: bytes) -> None:
    """Append ``data`` with ``O_APPEND`` writes, then ``fsync``: one row, one write."""
    fd = os.open(path, os.O_WRONLY | os.O_APPEND | os.O_CREAT, 0o666)
    try:
        view = memoryview(data)
        while view:
            # A regular file takes the whole buffer at once; loop for the rare short write.
            n = os.write(fd, view)
            view = view[n:]
        os.fsync(fd)
    finally:
        os.close(fd)


# ----------------------------------------------------------------------------- sweeps


def expand_instances(
    items: Iterable[str | Path], skipped: list[tuple[Path, str]] | None = None
) -> list[Path]:
    """Instance files from files and directories (a directory gives its ``*.vrp`` and
    ``*.txt``, sorted).

    A file found in a directory that is not an instance (a README, notes, a binary) is left
    out, and added with the reason to ``skipped`` when given: it would only become a failed
    run that lowers the summary. A file named on its own is always kept.

    Raises
    ------
    InputError
        For a path that does not exist or a directory without instance files.
    """
    out: list[Path] = []
    for item in items:
        p = Path(item)
        if p.is_dir():
            found = sorted(p.glob("*.vrp")) + sorted(p.glob("*.txt"))
            kept = []
            for f in found:
                why = not_an_instance(f)
                if why is None:
                    kept.append(f)
                elif skipped is not None:
                    skipped.append((f, why))
            if not kept:
                raise InputError("no instance files (.vrp, Solomon .txt) in this directory", p)
            out.extend(kept)
        elif p.exists():
            out.append(p)
        else:
            raise InputError("no such instance file", p)
    return out


def not_an_instance(path: Path) -> str | None:
    """Why ``path`` is not an instance file at all, or ``None`` when it looks like one.

    Only the layout is recognised here (:func:`hqts.io.detect_format`); a file in a
    known layout with bad data stays an instance, so that its run reports the error.
    """
    from hqts.io import detect_format

    if not path.is_file():
        return "not a regular file"
    try:
        data = path.read_bytes()
    except OSError as exc:
        return f"cannot be read ({exc.strerror or exc})"
    if b"\x00" in data:
        return "binary file"
    try:
        text = data.decode("utf-8-sig")
    except UnicodeDecodeError:
        return "not UTF-8 text"
    lines = [ln.strip() for ln in text.split("\n") if ln.strip()]
    if not lines:
        return "empty"
    if detect_format(lines) is None:
        return "neither VRPLIB nor Solomon layout"
    return None


def plan_runs(
    instances: Iterable[str | Path],
    solvers: Sequence[str],
    seeds: Sequence[int],
    time_limit: float,
    routers: Sequence[str] = ("classical",),
) -> list[RunSpec]:
    """Every (instance, solver[, router], seed) run of a sweep, instance by instance.

    HQTS gets one run per router; the baselines ignore the routers.
    """
    specs: list[RunSpec] = []
    for inst in instances:
        path = str(Path(inst).resolve())
        for solver in solvers:
            for router in routers if solver == "hqts" else ("",):
                for seed in seeds:
                    specs.append(RunSpec(path, solver, int(seed), float(time_limit), router))
    return specs


def _connect(scheduler: Any) -> tuple[Any, bool]:
    """A ``distributed.Client`` (and whether we made it, hence must close it)."""
    try:
        from distributed import Client
    except ImportError as exc:  # pragma: no cover - depends on the environment
        raise SolverUnavailableError(
            "dask.distributed is not installed (pip install 'hqts[cluster]')"
        ) from exc
    if isinstance(scheduler, Client):
        return scheduler, False
    return Client(scheduler), True


def run_sweep(
    specs: Sequence[RunSpec],
    csv_path: str | Path,
    jobs: int = 1,
    scheduler: Any = None,
    progress: ProgressCallback | None = None,
    isolate: bool = True,
    retry_errors: bool = False,
    timeout_s: float | None = None,
) -> list[RunRow]:
    """Do the runs not yet in the CSV, appending each row as it finishes.

    Parameters
    ----------
    specs
        The runs (see :func:`plan_runs`).
    csv_path
        The results CSV, created or extended.
    jobs
        Local solver processes at once (ignored with ``scheduler``).
    scheduler
        A Dask scheduler address (``"tcp://host:8786"``) or a ``distributed.Client``; runs
        are then submitted to that cluster.
    progress
        Called with a :class:`SweepProgress` when runs start and finish.
    isolate
        Run each solver in its own process (:func:`run_isolated`). ``False`` runs in the
        worker itself (faster start, for tests; a crash then takes the worker with it).
    retry_errors
        Run again the runs whose recorded row has an error.
    timeout_s
        Kill a run after this many seconds (see :func:`run_isolated`).

    Returns
    -------
    list of RunRow
        The rows written by this call, in completion order.
    """
    store = ResultsCSV(csv_path)
    # A row cut by a crash of the last sweep is cut off now, before anything is appended,
    # and its run is done again.
    store.repair()
    done = store.done_keys(retry_errors)
    todo: list[RunSpec] = []
    seen: set[tuple[str, str, str, int, str]] = set()
    for s in specs:
        if s.key() in done or s.key() in seen:
            continue
        seen.add(s.key())
        todo.append(s)
    skipped = len(specs) - len(todo)
    if skipped:
        logger.info("%d runs already in %s: skipped", skipped, store.path)
    rows: list[RunRow] = []
    state = {"failed": 0}

    def report(running: int, last: RunRow | None = None) -> None:
        if progress is not None:
            progress(SweepProgress(len(todo), len(rows), running, state["failed"], skipped, last))

    def finish(row: RunRow) -> None:
        store.append(row)
        rows.append(row)
        if not row.ok:
            state["failed"] += 1
            logger.warning("%s %s seed %d: %s", row.instance, row.label, row.seed, row.error)

    report(0)
    if not todo:
        return rows
    if scheduler is not None:
        _sweep_dask(todo, scheduler, isolate, timeout_s, finish, report)
    elif jobs <= 1:
        for spec in todo:
            report(1)
            row = _work(spec, isolate, timeout_s)
            finish(row)
            report(0, row)
    else:
        _sweep_pool(todo, jobs, isolate, timeout_s, finish, report)
    return rows


def _error_row(spec: RunSpec, exc: BaseException) -> RunRow:
    row = RunRow(spec.name, spec.solver, spec.router, spec.seed, spec.time_limit)
    row.error = f"{type(exc).__name__}: {exc}".replace("\n", " ")[:500]
    return row


def _sweep_pool(
    todo: Sequence[RunSpec],
    jobs: int,
    isolate: bool,
    timeout_s: float | None,
    finish: Callable[[RunRow], None],
    report: Callable[..., None],
) -> None:
    # The pool workers only supervise: each run is its own child process (run_isolated),
    # so a crash cannot break the pool, and there is one solver process per job.
    pool = ProcessPoolExecutor(max_workers=jobs)
    futures: dict[Future[RunRow], RunSpec] = {
        pool.submit(_work, s, isolate, timeout_s): s for s in todo
    }
    pending = set(futures)
    try:
        while pending:
            finished, pending = wait(pending, timeout=0.5, return_when=FIRST_COMPLETED)
            for fut in finished:
                try:
                    row = fut.result()
                except Exception as exc:  # noqa: BLE001 - e.g. BrokenProcessPool
                    row = _error_row(futures[fut], exc)
                finish(row)
                report(min(jobs, sum(f.running() for f in pending)), row)
            if not finished:
                report(min(jobs, sum(f.running() for f in pending)))
    except BaseException:
        # Ctrl-C: do not wait for the runs under way (their solver processes get the same
        # SIGINT from the terminal); what finished is already in the CSV.
        pool.shutdown(wait=False, cancel_futures=True)
        raise
    pool.shutdown(wait=True)


def _sweep_dask(
    todo: Sequence[RunSpec],
    scheduler: Any,
    isolate: bool,
    timeout_s: float | None,
    finish: Callable[[RunRow], None],
    report: Callable[..., None],
) -> None:
    from distributed import as_completed

    client, owned = _connect(scheduler)
    try:
        slots = max(1, sum(client.nthreads().values()))
        futures = {client.submit(_work, s, isolate, timeout_s, pure=False): s for s in todo}
        left = len(futures)
        report(min(slots, left))
        try:
            for fut in as_completed(list(futures)):
                spec = futures[fut]
                try:
                    row = fut.result()
                except Exception as exc:  # noqa: BLE001 - a lost worker, ...
                    row = _error_row(spec, exc)
                left -= 1
                finish(row)
                report(min(slots, left), row)
        except BaseException:
            client.cancel(list(futures))
            raise
    finally:
        if owned:
            client.close()


# ----------------------------------------------------------------------------- reports


@dataclass
class Summary:
    """Mean gap per family and solver.

    Attributes
    ----------
    solvers
        Solver labels in column order.
    families
        Family names in row order (``all`` last).
    mean_gap
        ``(family, solver) -> mean gap_pct`` over feasible runs (missing when none).
    feasible
        ``(family, solver) -> (feasible runs, runs)``.
    """

    solvers: list[str]
    families: list[str]
    mean_gap: dict[tuple[str, str], float] = field(default_factory=dict)
    feasible: dict[tuple[str, str], tuple[int, int]] = field(default_factory=dict)

    def cell(self, fam: str, solver: str) -> str:
        """Table cell text: ``"2.35 (3/3)"``."""
        ok, n = self.feasible.get((fam, solver), (0, 0))
        if n == 0:
            return ""
        gap = self.mean_gap.get((fam, solver))
        text = "-" if gap is None else f"{gap:.2f}"
        return f"{text} ({ok}/{n})"

    def markdown(self) -> str:
        """The summary as a Markdown table."""
        head = ["Family", *self.solvers]
        lines = [
            "| " + " | ".join(head) + " |",
            "|" + "|".join(["---"] + ["---:"] * len(self.solvers)) + "|",
        ]
        for fam in self.families:
            lines.append(
                "| " + " | ".join([fam, *(self.cell(fam, s) for s in self.solvers)]) + " |"
            )
        return "\n".join(lines) + "\n"


def order_labels(labels: Iterable[str]) -> list[str]:
    """Solver labels in report order: HQTS routers, then OR-Tools, then PyVRP."""
    rank = {"hqts": 0, "ortools": 1, "pyvrp": 2}
    return sorted(set(labels), key=lambda s: (rank.get(s.split("/")[0], 9), s))


def summarize(rows: Iterable[RunRow]) -> Summary:
    """Mean gap per Solomon family (and ``all``) and solver, over feasible runs."""
    rows = list(rows)
    solvers = order_labels(r.label for r in rows)
    present = {family(r.instance) for r in rows}
    families = [f for f in (*FAMILIES, "other") if f in present] + ["all"]
    summary = Summary(solvers, families)
    for fam in families:
        for s in solvers:
            sel = [r for r in rows if r.label == s and (fam == "all" or family(r.instance) == fam)]
            if not sel:
                continue
            gaps = [r.gap_pct for r in sel if r.ok and r.feasible and r.gap_pct is not None]
            summary.feasible[(fam, s)] = (sum(r.ok and r.feasible for r in sel), len(sel))
            if gaps:
                summary.mean_gap[(fam, s)] = sum(gaps) / len(gaps)
    return summary


def instance_table(rows: Iterable[RunRow]) -> list[dict[str, object]]:
    """Per instance and solver: BKS, mean distance and mean gap over feasible runs."""
    rows = list(rows)
    out: list[dict[str, object]] = []
    for inst in dict.fromkeys(r.instance for r in rows):
        for s in order_labels(r.label for r in rows if r.instance == inst):
            sel = [r for r in rows if r.instance == inst and r.label == s]
            good = [r for r in sel if r.ok and r.feasible and r.distance is not None]
            dists = [float(r.distance) for r in good if r.distance is not None]
            gaps = [r.gap_pct for r in good if r.gap_pct is not None]
            out.append(
                {
                    "instance": inst,
                    "solver": s,
                    "bks": sel[0].bks,
                    "runs": len(sel),
                    "feasible": len(good),
                    "errors": sum(not r.ok for r in sel),
                    "mean_distance": sum(dists) / len(dists) if dists else None,
                    "best_distance": min(dists) if dists else None,
                    "mean_gap_pct": sum(gaps) / len(gaps) if gaps else None,
                }
            )
    return out


def _fmt(v: object, digits: int = 2) -> str:
    if v is None:
        return ""
    if isinstance(v, float):
        return f"{v:.{digits}f}"
    return str(v)


def markdown_table(records: Sequence[dict[str, object]], digits: int = 2) -> str:
    """A list of dicts (same keys) as a Markdown table."""
    if not records:
        return "(no rows)\n"
    keys = list(records[0])
    lines = ["| " + " | ".join(keys) + " |", "|" + "|".join("---" for _ in keys) + "|"]
    for rec in records:
        lines.append("| " + " | ".join(_fmt(rec.get(k), digits) for k in keys) + " |")
    return "\n".join(lines) + "\n"


def write_csv(path: str | Path, records: Sequence[dict[str, object]]) -> Path:
    """Write a list of dicts as CSV, atomically (:func:`hqts.atomic.atomic_write_text`)."""
    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    buf = io.StringIO()
    if records:
        w = csv.DictWriter(buf, fieldnames=list(records[0]), lineterminator="\n")
        w.writeheader()
        for rec in records:
            w.writerow({k: _fmt(v, 4) for k, v in rec.items()})
    atomic_write_text(p, buf.getvalue())
    return p


def save_figure(fig: Any, path: str | Path, dpi: int = 150) -> Path:
    """``fig.savefig`` to a temporary file beside ``path``, then moved onto it.

    A crash or a full disk while matplotlib writes leaves the previous figure intact.
    """
    p = Path(path)
    with atomic_path(p) as tmp:
        fig.savefig(tmp, dpi=dpi, format=p.suffix.lstrip(".") or "png")
    return p


def plot_family_gaps(summary: Summary, path: str | Path) -> Path:
    """Grouped bars: mean gap per family, one bar per solver."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    fams = summary.families
    width = 0.8 / max(1, len(summary.solvers))
    fig, ax = plt.subplots(figsize=(max(5.0, 1.2 * len(fams) + 2), 3.5))
    x = np.arange(len(fams))
    for k, s in enumerate(summary.solvers):
        vals = [summary.mean_gap.get((f, s), np.nan) for f in fams]
        ax.bar(x + (k - (len(summary.solvers) - 1) / 2) * width, vals, width, label=s)
    ax.set_xticks(x, fams)
    ax.set_ylabel("mean gap to BKS (%)")
    ax.axhline(0, color="black", linewidth=0.6)
    ax.legend(fontsize="small")
    fig.tight_layout()
    try:
        return save_figure(fig, path, dpi=150)
    finally:
        plt.close(fig)


@dataclass(frozen=True)
class BenchReport:
    """Files written by :func:`write_bench_report` and the summary they show."""

    summary: Summary
    markdown: Path
    png: Path
    instances_csv: Path


def write_bench_report(csv_path: str | Path) -> BenchReport:
    """Summarise a results CSV: ``<stem>.md`` (per family and per instance), ``<stem>.png``
    (mean gap per family) and ``<stem>_instances.csv`` beside it."""
    store = ResultsCSV(csv_path)
    rows = store.latest()
    summary = summarize(rows)
    per_instance = instance_table(rows)
    base = store.path.with_suffix("")
    md = base.with_suffix(".md")
    text = [
        f"# Benchmark summary: `{store.path.name}`\n",
        "Mean gap to the BKS, `100 (distance - BKS) / BKS`, over feasible runs (feasible/runs).\n",
        summary.markdown(),
        "\n## Per instance\n",
        markdown_table(per_instance),
    ]
    atomic_write_text(md, "\n".join(text))
    png = plot_family_gaps(summary, base.with_suffix(".png"))
    inst_csv = write_csv(base.parent / f"{base.name}_instances.csv", per_instance)
    return BenchReport(summary, md, png, inst_csv)


if __name__ == "__main__":
    if sys.argv[1:] == ["--child"]:
        sys.exit(_child_main())
    sys.exit("usage: python -m hqts.experiments.bench --child < spec.json")
