"""Sweeps: many (instance, solver, seed) runs into one results CSV.

Every run gets the same wall-clock limit and its own seed, and runs in its own Python
process (:func:`hqts.experiments.runs.run_isolated`), so that a crash or an overrun is
recorded in its row and cannot take the sweep down. Runs go in parallel over local
processes (:class:`concurrent.futures.ProcessPoolExecutor`) or an existing Dask cluster.
"""

from __future__ import annotations

import logging
from collections.abc import Callable, Iterable, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from pathlib import Path
from typing import Any

from hqts.base.errors import InputError, SolverUnavailableError
from hqts.experiments.results import ResultsCSV
from hqts.experiments.runs import (
    ProgressCallback,
    RunRow,
    RunSpec,
    SweepProgress,
    _work,
)

logger = logging.getLogger(__name__)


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
    todo = _still_to_do(specs, store.done_keys(retry_errors))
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


def _still_to_do(specs: Sequence[RunSpec], done: set[Any]) -> list[RunSpec]:
    """The specs not yet in the CSV, each once, in their order."""
    todo: list[RunSpec] = []
    seen: set[tuple[str, str, str, int, str]] = set()
    for s in specs:
        if s.key() in done or s.key() in seen:
            continue
        seen.add(s.key())
        todo.append(s)
    return todo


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
