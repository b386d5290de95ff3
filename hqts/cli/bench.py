"""``hqts bench``: run solvers over instances and seeds into a resumable CSV.

Example::

    hqts bench ../shared/instances/solomon/R1*.vrp --solvers hqts,ortools,pyvrp,vroom \\
        --time-limit 60 --seeds 1,2,3 --out results/bench.csv --jobs 2

VROOM takes no time limit: it stops on its own, and the summary's runtime table shows how
long it ran beside the limit the others had.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from hqts.base.errors import InputError
from hqts.cli.argtypes import count, seconds, seed_list
from hqts.cli.text import markup_safe, plain


def parse_seeds(text: str | Sequence[int]) -> list[int]:
    """``"1,2,3"`` or ``"1-5"`` (or a mix, ``"1-3,7"``) -> list of seeds (see
    :func:`hqts.cli.argtypes.seed_list`); a list already parsed is returned as it is.

    Raises
    ------
    InputError
        For a negative, non-integer or too large seed, naming ``--seeds``.
    """
    if not isinstance(text, str):
        return list(text)
    try:
        return seed_list(text)
    except argparse.ArgumentTypeError as exc:
        raise InputError(str(exc), field="--seeds") from None


def parse_list(text: str, option: str) -> list[str]:
    """A comma-separated list, without blanks and duplicates."""
    items = [s.strip() for s in text.split(",") if s.strip()]
    if not items:
        raise InputError("empty list", field=option)
    return list(dict.fromkeys(items))


def add_sweep_options(p: argparse.ArgumentParser, time_limit: float = 60.0) -> None:
    """Options shared by ``hqts bench`` and ``hqts experiment cvrptw``."""
    p.add_argument(
        "--time-limit",
        type=seconds,
        default=time_limit,
        metavar="T",
        help=f"seconds per run, the same for every solver (default {time_limit:g})",
    )
    p.add_argument(
        "--seeds",
        type=seed_list,
        default="1,2,3",
        help="seeds in 0..2^32-1, e.g. 1,2,3 or 1-5 (default 1,2,3)",
    )
    p.add_argument(
        "--jobs",
        type=count,
        default=1,
        metavar="N",
        help="solver processes at once on this machine; use at most one per core (default 1)",
    )
    p.add_argument(
        "--scheduler",
        metavar="tcp://HOST:PORT",
        help="run on this Dask cluster instead of local processes",
    )
    p.add_argument(
        "--timeout",
        type=seconds,
        metavar="S",
        help="kill a run after S seconds (default: twice the time limit, at least limit + 60 s)",
    )
    p.add_argument(
        "--retry-errors", action="store_true", help="run again the runs recorded with an error"
    )
    p.add_argument("--quiet", action="store_true", help="no progress bar")


def register(subparsers: Any) -> None:
    p = subparsers.add_parser(
        "bench",
        help="benchmark solvers over instances and seeds",
        description=(
            "Run every solver on every instance with every seed, under the same time limit. "
            "One CSV row per run, appended as it finishes; rerunning the same command skips "
            "the runs already in the CSV. Writes <out>.md and <out>.png (mean gap per "
            "Solomon family; the .md also has each solver's runtime, since VROOM stops on its "
            "own rather than at the limit), <out>.html (an interactive report) and run.json "
            "beside the CSV."
        ),
    )
    p.add_argument("instances", nargs="+", help="instance files (.vrp) or directories of them")
    p.add_argument(
        "--solvers",
        default="hqts,ortools,pyvrp",
        help="comma-separated: hqts, ortools, pyvrp, vroom (default hqts,ortools,pyvrp)",
    )
    p.add_argument(
        "--router",
        default="classical",
        help="HQTS router(s), comma-separated, each name[:formulation[:sampler[:mode]]] "
        "(default classical); mode sequential|concurrent|async for leap or leap-sim@S, the "
        "latency double answering after S s (results marked SIMULATED)",
    )
    p.add_argument(
        "--out", default="results.csv", type=Path, help="results CSV (default results.csv)"
    )
    p.add_argument(
        "--wait",
        action="store_true",
        help="when another bench is writing the same CSV, wait for it to end instead of "
        "exiting with code 2",
    )
    add_sweep_options(p)
    p.set_defaults(func=run)


@contextmanager
def sweep_progress(
    quiet: bool, description: str = "runs"
) -> Iterator[Callable[[Any], None] | None]:
    """A rich progress bar fed by :class:`hqts.experiments.SweepProgress` updates.

    Yields ``None`` (no bar) when ``quiet`` or when stderr is not a terminal.
    """
    if quiet or not sys.stderr.isatty():
        yield None
        return
    from rich.console import Console
    from rich.progress import (
        BarColumn,
        MofNCompleteColumn,
        Progress,
        TextColumn,
        TimeElapsedColumn,
    )

    console = Console(stderr=True)
    with Progress(
        TextColumn("[bold]{task.description}"),
        BarColumn(),
        MofNCompleteColumn(),
        TextColumn("running {task.fields[running]}"),
        TextColumn("[red]failed {task.fields[failed]}"),
        TextColumn("{task.fields[last]}"),
        TimeElapsedColumn(),
        console=console,
        transient=False,
    ) as bar:
        task = bar.add_task(description, total=None, running=0, failed=0, last="")

        def update(state: Any) -> None:
            last = ""
            if state.last is not None:
                r = state.last
                what = "error" if r.error else ("-" if r.distance is None else f"{r.distance:g}")
                # A file's name, read as markup by the progress column: escaped.
                last = markup_safe(f"last: {r.instance} {r.label} s{r.seed} {what}")
            bar.update(
                task,
                total=state.total,
                completed=state.done,
                running=state.running,
                failed=state.failed,
                last=last,
            )

        yield update


def print_summary(summary: Any, title: str) -> None:
    """Print a :class:`hqts.experiments.Summary` as a rich table."""
    from rich.console import Console
    from rich.table import Table

    table = Table(title=title)
    table.add_column("Family")
    for s in summary.solvers:
        table.add_column(f"{s}\nmean gap % (feasible/runs)", justify="right")
    for fam in summary.families:
        table.add_row(plain(fam), *(summary.cell(fam, s) for s in summary.solvers))
    Console().print(table)


def print_fleet_summary(summary: Any, title: str) -> None:
    """The fleet table (:func:`hqts.experiments.reports.fleet_records`) as a rich table: per
    family, each solver's mean gap (feasible/runs, errors) and mean routes used."""
    from rich.console import Console
    from rich.table import Table

    table = Table(title=title)
    table.add_column("Family")
    for s in summary.solvers:
        table.add_column(f"{s}\ngap % (feasible/runs)", justify="right")
        table.add_column(f"{s}\nroutes", justify="right")
    for fam in summary.families:
        cells = []
        for s in summary.solvers:
            errors = summary.errors.get((fam, s), 0)
            cells.append(summary.cell(fam, s) + (f" {errors} err" if errors else ""))
            routes = summary.mean_routes.get((fam, s))
            cells.append("" if routes is None else f"{routes:.1f}")
        table.add_row(plain(fam), *cells)
    Console().print(table)


def print_records(records: Sequence[dict[str, object]], title: str) -> None:
    """Print a list of dicts (same keys) as a rich table; floats with two decimals."""
    from rich.console import Console
    from rich.table import Table

    if not records:
        return
    table = Table(title=title)
    for key in records[0]:
        table.add_column(str(key), justify="left" if key == "Problem" else "right")
    for rec in records:
        table.add_row(
            *(
                "" if v is None else (f"{v:.2f}" if isinstance(v, float) else plain(v))
                for v in rec.values()
            )
        )
    Console().print(table)


def print_runtimes(records: Sequence[dict[str, object]]) -> None:
    """Print :func:`hqts.experiments.results.runtime_table` records as a rich table."""
    print_records(records, "Runtime per run (s)")


def add_runtime_section(markdown: Path, records: Sequence[dict[str, object]]) -> None:
    """Append the runtime table to the summary ``<out>.md`` (rewritten atomically).

    The mean gaps alone would hide that VROOM ran for its own time, not the limit.
    """
    from hqts.base.atomic import atomic_write_text
    from hqts.experiments.reports import markdown_table

    if not records:
        return
    text = markdown.read_text(encoding="utf-8")
    section = (
        "\n## Runtime\n\n"
        "Seconds per run, as measured in the run's process (`runtime_s`), over runs without "
        "error. OR-Tools, PyVRP and hqts stop at the time limit; VROOM takes none and stops "
        "on its own.\n\n" + markdown_table(list(records))
    )
    atomic_write_text(markdown, text.rstrip("\n") + "\n" + section)


def runtime_records(out: Path) -> list[dict[str, object]]:
    """The runtime table of the CSV ``out``, with limits written as given (``10``, not
    ``10.00``)."""
    from hqts.experiments.results import ResultsCSV, runtime_table

    records = runtime_table(ResultsCSV(out).latest())
    return [{**rec, "time_limit": f"{float(str(rec['time_limit'])):g}"} for rec in records]


def solver_versions(solvers: Sequence[str]) -> dict[str, str | None]:
    """Versions of the solver packages asked for that ``run.json`` does not list itself."""
    from hqts.experiments.runinfo import package_version

    # pyvroom is imported as ``vroom`` but distributed as ``pyvroom``.
    dists = {"vroom": "pyvroom"}
    return {dists[s]: package_version(dists[s]) for s in solvers if s in dists}


def write_bench_html_if_possible(csv_path: Path) -> Path | None:
    """Write ``<out>.html`` beside the CSV; without plotly, say so and write nothing."""
    from hqts.experiments.sidefiles import SideFiles
    from hqts.report import write_bench_html
    from hqts.report.page import ReportUnavailableError

    try:
        return write_bench_html(SideFiles.of(csv_path).html, csv_path)
    except ReportUnavailableError as exc:
        print(f"hqts: no HTML report: {exc}", file=sys.stderr)
        return None


def report_skipped(skipped: Sequence[tuple[Path, str]]) -> None:
    """List, once, the files of an instance folder that were left out as not instances."""
    if not skipped:
        return
    print(f"skipped {len(skipped)} file(s) that are not instances:", file=sys.stderr)
    for path, why in skipped:
        print(f"  {path}: {why}", file=sys.stderr)


def check_out(out: Path) -> None:
    """Refuse, before any run, a ``--out`` that cannot take bench rows."""
    from hqts.base.atomic import check_writable
    from hqts.experiments.results import ResultsCSV
    from hqts.experiments.sidefiles import check_side_files

    if out.suffix.lower() != ".csv":
        raise InputError("must end in .csv", out, field="--out")
    if out.parent.exists():
        why = check_writable(out)
        if why is not None:
            raise InputError(f"cannot be written: {why}", out, field="--out")
    ResultsCSV(out).check()
    check_side_files(out)


def check_inputs(out: Path, instances: Sequence[Path]) -> None:
    """Refuse a ``--out`` whose CSV or side files would replace one of the instances."""
    from hqts.cli.common import refuse_inputs
    from hqts.experiments.sidefiles import SideFiles

    refuse_inputs([("--out", p) for p in (out, *SideFiles.of(out).paths())], instances)


def run(args: argparse.Namespace, argv: Sequence[str] | None = None) -> int:
    from hqts.cli.common import terminate_as_interrupt
    from hqts.experiments.lock import sweep_lock
    from hqts.experiments.runs import check_router, check_solvers
    from hqts.experiments.sweep import expand_instances, plan_runs

    solvers = parse_list(args.solvers, "--solvers")
    routers = parse_list(args.router, "--router")
    seeds = parse_seeds(args.seeds)
    check_solvers(solvers)
    for r in routers:
        check_router(r)
    out: Path = args.out
    not_instances: list[tuple[Path, str]] = []
    instances = expand_instances(args.instances, not_instances)
    check_inputs(out, instances)
    check_out(out)
    report_skipped(not_instances)
    specs = plan_runs(instances, solvers, seeds, args.time_limit, routers)
    # SIGTERM (kill, a batch scheduler, timeout) ends the sweep as Ctrl-C does: the runs
    # under way are killed and reaped, the reports are written, and the exit code is 143.
    with terminate_as_interrupt(), sweep_lock(out, wait=args.wait):
        return _locked_run(args, argv, out, specs, instances, solvers, routers, seeds)


def _locked_run(
    args: argparse.Namespace,
    argv: Sequence[str] | None,
    out: Path,
    specs: Sequence[Any],
    instances: Sequence[Path],
    solvers: Sequence[str],
    routers: Sequence[str],
    seeds: Sequence[int],
) -> int:
    """The sweep and its reports, under the CSV's lock (:mod:`hqts.experiments.lock`)."""
    from hqts.experiments.reports import write_bench_report
    from hqts.experiments.runinfo import write_run_info
    from hqts.experiments.sweep import run_sweep

    # Checked again under the lock: another bench may have written the CSV meanwhile.
    check_out(out)
    write_run_info(
        out.parent,
        argv,
        extra={
            "instances": [str(p) for p in instances],
            "solvers": solvers,
            "routers": routers,
            "seeds": seeds,
            "time_limit_s": args.time_limit,
            "jobs": args.jobs,
            "scheduler": args.scheduler,
            "csv": str(out),
            "solver_versions": solver_versions(solvers),
        },
    )
    if "hqts" in solvers and args.scheduler is None:
        # Compile the kernels into numba's cache here, once: each run's child then loads
        # them, and a cold cache (the first bench after installation) no longer spends a
        # short run's whole timeout compiling (killed after 61 s at --time-limit 1).
        from hqts.pipeline.warmup import warmup

        # The fleet search's kernels too: a fleet file's first run would otherwise compile
        # them inside its timeout (PR01 at 30 s: killed after 90 s on a cold cache).
        warmup(fleet=True)
    try:
        with sweep_progress(args.quiet, "bench") as progress:
            rows = run_sweep(
                specs,
                out,
                jobs=args.jobs,
                scheduler=args.scheduler,
                progress=progress,
                retry_errors=args.retry_errors,
                timeout_s=args.timeout,
            )
    finally:
        has_rows = out.exists() and out.stat().st_size > 0
        report = write_bench_report(out) if has_rows else None
        runtimes = runtime_records(out) if report is not None else []
        if report is not None:
            add_runtime_section(report.markdown, runtimes)
        html = write_bench_html_if_possible(out) if has_rows else None
    failed = sum(not r.ok for r in rows)
    skipped = len(specs) - len(rows)
    print(
        f"{len(rows)} runs done ({failed} failed), {skipped} already in {out}",
        file=sys.stderr,
    )
    if report is not None:
        print_summary(report.summary, f"Mean gap to BKS ({out.name})")
        if report.families_json is not None:
            print_fleet_summary(
                report.summary, f"Fleet instances: gap in the BKS's units, routes used ({out.name})"
            )
        if report.anytime is not None and report.anytime.groups:
            print_records(report.anytime.records(), "Gap at 10/25/50/100 % of the limit")
        print_runtimes(runtimes)
        print(f"wrote {out}, {report.markdown}, {report.png}, {out.parent / 'run.json'}")
        if report.families_json is not None:
            print(f"wrote {report.families_json}")
    if html is not None:
        print(f"wrote {html}")
    return 1 if failed and failed == len(rows) else 0
