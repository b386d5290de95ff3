"""Experiments as code: the benchmark harness and one module per part of the paper's §V.

* the benchmark harness, in four parts: :mod:`~hqts.experiments.runs` (one run: its spec,
  its row, the solver registry, running it in a fresh process), :mod:`~hqts.experiments.sweep`
  (many runs over local processes or Dask), :mod:`~hqts.experiments.results` (the resumable
  CSV) and :mod:`~hqts.experiments.reports` (summaries, tables and plots);
* :mod:`hqts.experiments.tsptw`: §V-B, Tables II-VI and Fig. 3;
* :mod:`hqts.experiments.cvrptw`: §V-C, Table VII and Figs. 4-5;
* :mod:`hqts.experiments.runinfo`: the ``run.json`` written beside every result.
"""

from hqts.experiments.reports import Summary, summarize, write_bench_report
from hqts.experiments.results import ResultsCSV
from hqts.experiments.runinfo import RunInfo, collect_run_info, write_run_info
from hqts.experiments.runs import (
    CSV_FIELDS,
    RunRow,
    RunSpec,
    SweepProgress,
    execute,
    family,
    run_isolated,
)
from hqts.experiments.sweep import plan_runs, run_sweep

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
