"""One benchmark run: what to run (:class:`RunSpec`), what came of it (:class:`RunRow`), and
running it, in this process (:func:`execute`) or in a fresh one (:func:`run_isolated`).

Solvers are looked up by name in :data:`BENCH_SOLVERS`. Every answer is judged by the
project's checker (:func:`hqts.check.evaluation.check_solution`); the gap to the best-known
solution (:func:`hqts.io.bks.find_bks`) is ``100 (distance - BKS) / BKS``, for feasible answers
only. Protocol: ``benchmarks/README.md``.
"""

from __future__ import annotations

import contextlib
import json
import logging
import math
import os
import re
import signal
import subprocess
import sys
import time
import traceback
from collections.abc import Callable, Iterable, Sequence
from dataclasses import asdict, dataclass, fields
from pathlib import Path
from typing import Any

from hqts.base.errors import InputError, SolverUnavailableError
from hqts.experiments.anytime import ANYTIME_FIELDS, best_at_fractions, hqts_trace, take_trace
from hqts.io.bks import find_bks, gap_pct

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
    "instance_sha256",
    *ANYTIME_FIELDS,
)

#: The columns of a results CSV written before runs were keyed by content: still read, and
#: migrated to :data:`CSV_FIELDS` before a sweep appends to it.
LEGACY_CSV_FIELDS = CSV_FIELDS[: CSV_FIELDS.index("instance_sha256")]

#: The columns of a results CSV written before the anytime columns
#: (:mod:`hqts.experiments.anytime`): still read (those cells are "not recorded"), and
#: migrated to :data:`CSV_FIELDS` before a sweep appends to it.
PRE_ANYTIME_CSV_FIELDS = CSV_FIELDS[: CSV_FIELDS.index("instance_sha256") + 1]

#: Hex digits of the instance file's SHA-256 kept in the ``instance_sha256`` column.
SHA_DIGITS = 16

#: Solvers the harness knows (the keys of :data:`BENCH_SOLVERS`).
SOLVERS = ("hqts", "ortools", "pyvrp", "vroom")

#: Solomon families in report order; ``all`` is every instance together.
FAMILIES = ("C1", "C2", "R1", "R2", "RC1", "RC2")

#: Marker of the result line a child process prints.
_ROW_MARK = "HQTS-BENCH-ROW "

#: Extra seconds a run may take beyond its time limit (start-up, model building, the last
#: iteration) before it is killed as overrunning.
DEFAULT_GRACE_S = 60.0


@dataclass(frozen=True)
class RunSpec:
    """One run of a sweep.

    Attributes
    ----------
    instance
        Path of the ``.vrp`` file (made absolute, so that remote workers find it on a shared
        file system).
    solver
        ``"hqts"``, ``"ortools"``, ``"pyvrp"`` or ``"vroom"``.
    seed
        The run's seed.
    time_limit
        Wall-clock limit in seconds. VROOM takes none and stops on its own; its row's
        ``runtime_s`` says how long it ran.
    router
        HQTS only: the router, ``name[:formulation[:sampler]]`` (e.g. ``"classical"``,
        ``"cqm:tsptw-arrival:highs"``); empty for the baselines.
    display
        The instance's name in the CSV: its path relative to the sweep's root, without the
        suffix (``R101``, ``a/X``); empty: the file stem.
    sha256
        Content hash of the instance file (:func:`file_sha256`): two files with one name
        are two instances, one content under two names is one.
    """

    instance: str
    solver: str
    seed: int
    time_limit: float
    router: str = ""
    display: str = ""
    sha256: str = ""

    @property
    def name(self) -> str:
        """The instance name as written in the CSV: :attr:`display`, else the file stem."""
        return self.display or Path(self.instance).stem

    @property
    def label(self) -> str:
        """Solver label of the reports: ``hqts/classical``, ``ortools``, ..."""
        return solver_label(self.solver, self.router)

    def key(self) -> tuple[str, str, str, int, str]:
        """Identity of the run in the CSV (used to resume): the instance file's content
        hash when known (:func:`file_sha256`), else its name."""
        inst = self.sha256 or f"name:{self.name}"
        return run_key(inst, self.solver, self.router, self.seed, self.time_limit)

    def blank_row(self) -> RunRow:
        """The row of this run, before it has a result."""
        row = RunRow(self.name, self.solver, self.router, self.seed, self.time_limit)
        row.instance_sha256 = self.sha256
        return row


@dataclass
class RunRow:
    """One row of the results CSV (see :data:`CSV_FIELDS`).

    Attributes
    ----------
    instance, solver, router, seed, time_limit
        The run (see :class:`RunSpec`).
    distance
        The objective's total per the project's checker: the distance, or the travel time
        when the instance minimises duration (``None`` when there is no solution).
    routes
        Number of routes (vehicles).
    feasible
        The checker's verdict.
    bks
        Best-known distance, from the ``.sol`` beside the instance (``None`` when absent).
    gap_pct
        ``100 (distance - bks) / bks`` for a feasible answer, else ``None``.
    runtime_s
        Seconds the solver took, as measured in the run's process (for VROOM, which has no
        time limit, this may be above or below ``time_limit``).
    error
        Empty on success; else what went wrong (exception, crash, time-out).
    solution
        The routes, customers separated by spaces and routes by ``|``.
    info
        Solver details, as JSON.
    instance_sha256
        The first 16 hex digits of the instance file's SHA-256: with the solver, router,
        seed and limit, the run's identity (empty in rows of older CSVs).
    best_at_10pct, best_at_25pct, best_at_50pct, best_at_100pct
        The best feasible cost the solver held at 10, 25, 50 and 100 % of ``time_limit``
        (:mod:`hqts.experiments.anytime`): ``inf`` when it held none by then, ``None`` when
        not recorded (OR-Tools, VROOM, rows of older CSVs).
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
    instance_sha256: str = ""
    best_at_10pct: float | None = None
    best_at_25pct: float | None = None
    best_at_50pct: float | None = None
    best_at_100pct: float | None = None

    @property
    def label(self) -> str:
        return solver_label(self.solver, self.router)

    @property
    def ok(self) -> bool:
        """The run finished without error."""
        return not self.error

    def key(self) -> tuple[str, str, str, int, str]:
        """As :meth:`RunSpec.key`: a row from before content keys (no hash) goes by name."""
        inst = self.instance_sha256 or f"name:{self.instance}"
        return run_key(inst, self.solver, self.router, self.seed, self.time_limit)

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
            elif f.name in ANYTIME_FIELDS and not math.isfinite(value):
                out[f.name] = "inf"  # no feasible solution by then; "" is not recorded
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
            instance_sha256=str(rec.get("instance_sha256") or ""),
            # Columns an older CSV lacks are None: not recorded.
            **{name: num(name) for name in ANYTIME_FIELDS},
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
    """``hqts/<router>`` for HQTS, the solver's name for a baseline.

    A router on the latency double (``leap-sim``) is labelled ``(simulated latency)``, so
    that every table and figure of a bench says so where its numbers are.
    """
    if not router:
        return solver
    simulated = " (simulated latency)" if "leap-sim" in router else ""
    return f"{solver}/{router}{simulated}"


def file_sha256(path: str | Path) -> str:
    """The first :data:`SHA_DIGITS` hex digits of a file's SHA-256 (``""`` if unreadable)."""
    import hashlib

    try:
        data = Path(path).read_bytes()
    except OSError:
        return ""
    return hashlib.sha256(data).hexdigest()[:SHA_DIGITS]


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


def row_family(row: RunRow) -> str:
    """The summary family of a row: the fleet family its ``info`` names
    (:func:`hqts.experiments.fleet.fleet_family`), else the Solomon family of its name."""
    if '"family"' in row.info:
        try:
            fam = json.loads(row.info).get("family")
        except (ValueError, AttributeError):
            fam = None
        if isinstance(fam, str) and fam:
            return fam
    return family(row.instance)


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


#: What a solver returns: routes (``None`` when it found none), seconds, and its ``info``.
SolverOutput = tuple[list[list[int]] | None, float, dict[str, Any]]


@dataclass(frozen=True)
class BenchSolver:
    """A solver the harness can run.

    Attributes
    ----------
    requires
        The module it needs (checked before a sweep, so that a missing package fails once).
    run
        ``run(spec, instance) -> (routes or None, runtime_s, info)``.
    """

    requires: str
    run: Callable[[RunSpec, Any], SolverOutput]


def _run_hqts(spec: RunSpec, instance: Any) -> SolverOutput:
    from hqts.pipeline.solver import solve
    from hqts.pipeline.stop import MaxRuntime
    from hqts.pipeline.warmup import warmup
    from hqts.routing.registry import RouterSpec
    from hqts.routing.usage import leap_report, sampler_report

    router = RouterSpec.parse(spec.router or "classical").build()
    # As `hqts solve` does: a compilation (the first run after installation or a kernel
    # change) is not the search's time. Without this, the first rows of a sweep on a cold
    # numba cache ran out of time before their first iteration (C101 at 10 s: 0 iterations).
    warmup(fleet=instance.fleet is not None)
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
        "swap_star_moves": stats.swap_star_moves,
        "crossovers": stats.crossovers,
        "repairs": dict(stats.repairs),
        "solver_distance": res.distance,
        "interrupted": res.interrupted,
        # What ran, not what the --router text asked for (a fallback says so).
        "formulation": getattr(router, "formulation", None),
        **sampler_report(router, stats.calls),
        # The wall time the search was stopped for routing phases, and on a remote sampler
        # the Leap ledger (issue #33): problems, Leap's run/charge/QPU time, pending at end.
        "tabu_s": round(stats.tabu_s, 3),
        "phase_s": round(stats.phase_s, 3),
        **leap_report(router),
        # Taken out by execute() into the anytime columns (hqts.experiments.anytime).
        "anytime_trace": hqts_trace(res.history),
    }
    if res.vehicles:  # a fleet instance: the vehicle of each route (hqts.experiments.fleet)
        info["vehicles"] = list(res.vehicles)
    return [list(r) for r in res.routes], runtime, info


def _run_baseline(spec: RunSpec, instance: Any) -> SolverOutput:
    from hqts.baselines import get_baseline

    out = get_baseline(spec.solver)(instance, spec.time_limit, spec.seed)
    info = dict(out.info)
    if "violations" in info:
        info["violations"] = info["violations"][:5]
    routes = [list(r) for r in out.routes] if out.info.get("found", True) else None
    return routes, out.runtime_s, info


#: The solvers of ``hqts bench --solvers``, by name.
BENCH_SOLVERS: dict[str, BenchSolver] = {
    "hqts": BenchSolver("hqts.pipeline.solver", _run_hqts),
    "ortools": BenchSolver("ortools", _run_baseline),
    "pyvrp": BenchSolver("pyvrp", _run_baseline),
    # pyvroom's module is called vroom; the exploration level lands in the row's info.
    "vroom": BenchSolver("vroom", _run_baseline),
}


def check_solvers(solvers: Iterable[str]) -> None:
    """Fail early, before a sweep, when a solver cannot run here.

    Raises
    ------
    SolverUnavailableError
        For an unknown solver or a missing package.
    """
    import importlib.util

    for s in solvers:
        if s not in BENCH_SOLVERS:
            raise SolverUnavailableError(f"unknown solver {s!r}; choose from {list(SOLVERS)}")
        need = BENCH_SOLVERS[s].requires
        if importlib.util.find_spec(need) is None:
            raise SolverUnavailableError(f"solver {s!r} needs {need!r}, which is not installed")


def _solve(spec: RunSpec, instance: Any) -> SolverOutput:
    """Run the solver of ``spec``; returns (routes or None, runtime, info)."""
    if spec.solver not in BENCH_SOLVERS:
        raise SolverUnavailableError(f"unknown solver {spec.solver!r}; choose from {list(SOLVERS)}")
    return BENCH_SOLVERS[spec.solver].run(spec, instance)


def _sampler_never_ran(info: dict[str, Any]) -> str:
    """An error when the requested sampler solved none of the routes, else ``""``.

    Such a run (Leap unreachable: every call fell back or kept its route) would otherwise
    be summarised under ``hqts/cqm:...:leap`` although Leap never ran; its row keeps the
    answer, but as a failed run it is left out of the mean gaps.
    """
    requested = info.get("requested_sampler")
    ran = info.get("sampler_calls") or {}
    not_run = int(info.get("fallback_calls") or 0) + int(info.get("kept_calls") or 0)
    leap = info.get("leap")
    pending = int(leap.get("pending_at_end") or 0) if isinstance(leap, dict) else 0
    not_run += pending  # problems still pending at the end never ran either
    if not requested or not not_run or ran.get(requested):
        return ""
    why = info.get("fallback_reason") or (
        f"{pending} still pending at the end of the run" if pending else "unknown"
    )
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
        Distance and feasibility per :func:`hqts.check.evaluation.check_solution` on the instance
        read under its set's convention (``rounding="auto"`` of
        :func:`hqts.io.read_instance`: DIMACS for Solomon and Gehring-Homberger, rounded
        integers for CVRPLIB's X set, explicit matrices as given), the convention its
        best-known costs use.
    """
    from hqts.check.evaluation import check_solution, round_cost
    from hqts.io import read_instance

    row = spec.blank_row()
    try:
        row.bks = find_bks(spec.instance)
    except Exception as exc:  # noqa: BLE001 - a bad .sol must not stop the run
        logger.warning("%s: cannot read the BKS: %s", spec.name, exc)
    t0 = time.perf_counter()
    try:
        # A fleet (several depots, vehicle types, ...) is read too, and judged by the fleet
        # checker (hqts.experiments.fleet); any other file reads as without ``fleet``.
        instance = read_instance(spec.instance, "auto", fleet=True)
        if instance.fleet is not None:
            from hqts.experiments.fleet import FleetRun, execute_fleet, on_vehicles

            run: FleetRun | None = None
            if spec.solver == "hqts":
                run = lambda s, i: on_vehicles(_run_hqts(s, i), i)  # noqa: E731
            return execute_fleet(spec, instance, row, t0, run)
        routes, runtime, info = _solve(spec, instance)
    except Exception as exc:  # noqa: BLE001 - recorded in the row, the sweep goes on
        row.runtime_s = time.perf_counter() - t0
        row.error = f"{type(exc).__name__}: {exc}".replace("\n", " ")[:500]
        logger.debug("run %s failed:\n%s", spec, traceback.format_exc())
        return row
    row.runtime_s = runtime
    trace = take_trace(info)
    if trace is not None:
        values = best_at_fractions(trace, spec.time_limit)
        row.best_at_10pct, row.best_at_25pct, row.best_at_50pct, row.best_at_100pct = values
    row.info = json.dumps(info, default=str, separators=(",", ":"))
    if routes is None:
        row.error = "no solution found"
        return row
    report = check_solution(instance, routes)
    row.distance = round_cost(instance, report.cost)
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
    row = spec.blank_row()
    try:
        returncode, stdout, stderr = _run_child(payload, timeout_s)
    except subprocess.TimeoutExpired:
        row.runtime_s = time.perf_counter() - t0
        row.error = f"timed out: killed after {timeout_s:g} s (limit {spec.time_limit:g} s)"
        try:
            row.bks = find_bks(spec.instance)
        except Exception:  # noqa: BLE001
            pass
        return row
    for line in reversed(stdout.splitlines()):
        if line.startswith(_ROW_MARK):
            return RunRow(**json.loads(line[len(_ROW_MARK) :]))
    tail = " ".join(stderr.strip().splitlines()[-3:])
    row.runtime_s = time.perf_counter() - t0
    row.error = f"crashed (exit code {returncode}): {tail}"[:500]
    return row


#: The solver processes this process has started and not yet reaped (see :func:`kill_children`).
_CHILDREN: set[subprocess.Popen[str]] = set()


def _run_child(payload: str, timeout_s: float) -> tuple[int, str, str]:
    """Run one child, killed and reaped on a time-out and on any exception (Ctrl-C, the
    SIGTERM a sweep turns into :class:`~hqts.base.errors.Terminated`), so that it never
    outlives its supervisor."""
    proc = subprocess.Popen(
        [sys.executable, "-m", "hqts.experiments.runs", "--child"],
        stdin=subprocess.PIPE,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    _CHILDREN.add(proc)
    try:
        stdout, stderr = proc.communicate(payload, timeout=timeout_s)
    except BaseException:
        proc.kill()
        proc.wait()
        raise
    finally:
        _CHILDREN.discard(proc)
    return proc.returncode, stdout, stderr


def kill_children() -> None:
    """Kill and reap every solver process this process started (see :func:`_run_child`)."""
    for proc in list(_CHILDREN):
        with contextlib.suppress(OSError):
            proc.kill()
        with contextlib.suppress(OSError, subprocess.TimeoutExpired):
            proc.wait(timeout=5)


def worker_init() -> None:
    """Initializer of a sweep's pool workers: SIGTERM kills the worker's solver child and
    then the worker, at once (the sweep sends it when it is itself ended)."""

    def on_term(signum: int, frame: object) -> None:
        kill_children()
        os._exit(128 + signum)

    signal.signal(signal.SIGTERM, on_term)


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


if __name__ == "__main__":
    if sys.argv[1:] == ["--child"]:
        sys.exit(_child_main())
    sys.exit("usage: python -m hqts.experiments.runs --child < spec.json")
