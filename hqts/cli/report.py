"""``hqts report``: one HTML page from a solve's result JSON or a bench's results CSV.

Example::

    hqts solve --json result.json && hqts report result.json -o report.html
    hqts report results/bench.csv -o bench.html
"""

from __future__ import annotations

import argparse
from pathlib import Path

from hqts.base.errors import InputError


def register(sub: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
    p = sub.add_parser(
        "report",
        help="HTML report of a result JSON (hqts solve --json) or a bench CSV",
        description=(
            "Write one self-contained HTML page (works offline) from a result JSON of "
            "`hqts solve --json` (routes map, per-route timelines and tables, the run's facts) "
            "or a results CSV of `hqts bench` (mean gap per family, per-instance table, HQTS "
            "against its peers). The kind of input is recognised from its content."
        ),
    )
    p.add_argument("input", help="RESULT.json or RESULTS.csv")
    p.add_argument(
        "-o",
        "--out",
        metavar="FILE.html",
        help="the HTML file to write (default: the input with .html)",
    )
    p.add_argument(
        "--instance",
        metavar="FILE",
        help="the instance a result JSON solves, when the path it names cannot be found",
    )
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from hqts.base.atomic import check_writable
    from hqts.report import write_bench_html, write_solve_html
    from hqts.report.load import load_result_instance, read_report_input
    from hqts.report.page import require_plotly

    src = Path(args.input)
    out = Path(args.out) if args.out else src.with_suffix(".html")
    if out.resolve() == src.resolve():
        raise InputError("the report would overwrite its input; give -o", out)
    why = check_writable(out)
    if why:
        raise InputError(f"cannot write: {why}", out)
    require_plotly()
    given = read_report_input(src)
    if given.kind == "result":
        assert given.doc is not None
        instance = load_result_instance(given.doc, src, args.instance)
        write_solve_html(out, given.doc, instance)
    else:
        if args.instance:
            raise InputError("--instance applies to a result JSON, not a bench CSV", src)
        write_bench_html(out, src)
    print(f"wrote {out}")
    return 0
