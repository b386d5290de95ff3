"""Experiments as code: the benchmark harness and one module per part of the paper's §V.

* :mod:`hqts.experiments.bench`: sweeps of (instance, solver, seed) runs into a resumable CSV;
* :mod:`hqts.experiments.tsptw`: §V-B, Tables II-VI and Fig. 3;
* :mod:`hqts.experiments.cvrptw`: §V-C, Table VII and Figs. 4-5;
* :mod:`hqts.experiments.runinfo`: the ``run.json`` written beside every result.
"""

from hqts.experiments.bench import (
    CSV_FIELDS,
    ResultsCSV,
    RunRow,
    RunSpec,
    Summary,
    SweepProgress,
    execute,
    family,
    plan_runs,
    run_isolated,
    run_sweep,
    summarize,
    write_bench_report,
)
from hqts.experiments.runinfo import RunInfo, collect_run_info, write_run_info

__all__ = [
    "CSV_FIELDS",
    "ResultsCSV",
    "RunInfo",
    "RunRow",
    "RunSpec",
    "Summary",
    "SweepProgress",
    "collect_run_info",
    "execute",
    "family",
    "plan_runs",
    "run_isolated",
    "run_sweep",
    "summarize",
    "write_bench_report",
    "write_run_info",
]
