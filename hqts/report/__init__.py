"""HTML reports a person looks at: a solve's routes and schedules, a benchmark's results.

Each report is one self-contained HTML file (plotly.js inlined, nothing from the network),
written atomically. Plotly is the optional extra ``hqts[report]``.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

from hqts.base.atomic import atomic_write_text
from hqts.model.instance import Instance
from hqts.report.schedule import RouteSchedule, StopTime, route_schedule, solution_schedule

__all__ = [
    "RouteSchedule",
    "StopTime",
    "route_schedule",
    "solution_schedule",
    "write_bench_html",
    "write_solve_html",
]


def write_solve_html(path: str | Path, doc: Mapping[str, Any], instance: Instance) -> Path:
    """Write the report of one solve.

    Parameters
    ----------
    path
        The HTML file to write.
    doc
        The result document of ``hqts solve --json``.
    instance
        The instance the result solves.

    Returns
    -------
    Path
        ``path``.
    """
    from hqts.report.solve import solve_report_html

    atomic_write_text(path, solve_report_html(doc, instance))
    return Path(path)


def write_bench_html(path: str | Path, csv_path: str | Path) -> Path:
    """Write the report of a bench results CSV to ``path`` and return ``path``."""
    from hqts.report.bench import bench_report_html

    atomic_write_text(path, bench_report_html(csv_path))
    return Path(path)
