"""The NL model's row of the TSPTW experiment (paper §V-B, issue #16).

Two parts:

* **local validation**, which needs no token: for every test route and starting order of the
  experiment (and the reversed best-known order), the list-variable model of
  :func:`hqts.nl.models.build_tsptw_nl` is given that order as the state of its list variable;
  its objective is compared with the checker's distance (:data:`hqts.nl.models.OBJECTIVE_RTOL`)
  and its verdict (every constraint satisfied) with the checker's (no window broken). The row
  also gives the model's size: decisions, constraints, nodes of the expression graph, and the
  solver's minimum time limit by dwave-system's default formula;
* **the solve**, when the ``nl`` router ran (``--cloud`` or ``--routers nl``, with a token):
  per route size, how often the NL solver's route kept every window before Fix-Route, the gap
  to the exact optimum (the ``cqm/tsptw-arrival/highs`` route of the same input when HiGHS
  proved it optimal, i.e. no error), and the solve time.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from typing import Any

from hqts.check.evaluation import evaluate_route
from hqts.model.instance import Instance
from hqts.nl.models import build_tsptw_nl, objective_matches
from hqts.nl.sampler import default_min_time_limit

#: Label of the NL model in the tables.
NL_MODEL = "nl/tsptw-nl"
#: The configuration whose routes are the exact optimum (an exact MIP).
EXACT_MODEL = "cqm/tsptw-arrival/highs"


def validation_rows(
    instance: Instance, stops: int, source: str, orders: Sequence[Sequence[int]]
) -> list[dict[str, object]]:
    """Local validation of the NL model on the given orders of one test route.

    Parameters
    ----------
    instance
        The instance.
    stops
        Number of stops (for the table).
    source
        Where the test route comes from (for the table).
    orders
        Orders to check; order 0 is the best-known one, and its reverse is added.

    Returns
    -------
    list of dict
        One row per order: the model's size, objective and verdict beside the checker's.
    """
    nl = build_tsptw_nl(instance, orders[0])
    size = nl.size()
    minimum = default_min_time_limit(nl.model)
    labelled = [(str(k), o) for k, o in enumerate(orders)]
    labelled.append(("reversed", tuple(reversed(orders[0]))))
    rows: list[dict[str, object]] = []
    for label, order in labelled:
        v = nl.evaluate(order)
        rep = evaluate_route(instance, order)
        rows.append(
            {
                "instance": instance.name,
                "stops": stops,
                "source": source,
                "order": label,
                "decisions": size.decisions,
                "constraints": size.constraints,
                "nodes": size.nodes,
                "state_size": size.state_size,
                "min_time_limit_s": round(minimum, 3),
                "nl_objective": v.objective,
                "checker_distance": rep.distance,
                "objective_match": objective_matches(v.objective, rep.distance),
                "nl_feasible": v.feasible,
                "checker_feasible": rep.time_feasible,
                "verdict_agrees": v.feasible == rep.time_feasible,
                "violated_constraints": len(v.violated),
            }
        )
    return rows


def validation_summary(rows: Iterable[dict[str, Any]]) -> list[dict[str, object]]:
    """Per route size: model size, orders checked, objective and verdict agreements."""
    by: dict[int, list[dict[str, Any]]] = {}
    for r in rows:
        by.setdefault(int(r["stops"]), []).append(r)
    out: list[dict[str, object]] = []
    for stops, grp in sorted(by.items()):
        out.append(
            {
                "Model": NL_MODEL,
                "Stops": stops,
                "Decisions": max(int(g["decisions"]) for g in grp),
                "Constraints": max(int(g["constraints"]) for g in grp),
                "Nodes": max(int(g["nodes"]) for g in grp),
                "Min time limit (s)": max(float(g["min_time_limit_s"]) for g in grp),
                "Orders checked": len(grp),
                "Late (checker)": sum(not _true(g["checker_feasible"]) for g in grp),
                "Objective = distance": sum(_true(g["objective_match"]) for g in grp),
                "Verdict agrees": sum(_true(g["verdict_agrees"]) for g in grp),
            }
        )
    return out


def _true(value: object) -> bool:
    return str(value).strip().lower() in ("true", "1", "yes")


def solve_summary(rows: Sequence[dict[str, Any]]) -> list[dict[str, object]]:
    """Per route size, the NL solver's results (rows of router ``nl`` without an error).

    A solve is a row that the NL solver answered (sampler ``nl``); the others (an error, a
    call not sent for lack of time, a fallback) are counted apart. Feasible before Fix-Route
    counts solves with no time violation; the gap is ``100 (nl - exact) / exact`` over the
    inputs where the exact model's row has no error.
    """
    exact = {
        (r["kind"], r["instance"], str(r["stops"]), str(r["order"]), str(r["repeat"])): r
        for r in rows
        if r.get("model") == EXACT_MODEL
        and not r.get("error")
        and r.get("opt_cost") not in ("", None)
    }
    by: dict[int, list[tuple[dict[str, Any], dict[str, Any] | None]]] = {}
    for r in rows:
        if r.get("router") != "nl" or r.get("kind") != "orders":
            continue
        key = (r["kind"], r["instance"], str(r["stops"]), str(r["order"]), str(r["repeat"]))
        by.setdefault(int(str(r["stops"])), []).append((r, exact.get(key)))
    out: list[dict[str, object]] = []
    for stops, grp in sorted(by.items()):
        ok = [(r, e) for r, e in grp if not r.get("error") and r.get("sampler") == "nl"]
        gaps = [
            100.0 * (float(r["opt_cost"]) - float(e["opt_cost"])) / float(e["opt_cost"])
            for r, e in ok
            if e is not None and float(e["opt_cost"]) > 0
        ]
        times = [float(r["solve_time_s"]) for r, _ in ok if r.get("solve_time_s") not in ("", None)]
        out.append(
            {
                "Model": str(grp[0][0]["model"]),
                "Stops": stops,
                "Calls": len(grp),
                "Answered by NL": len(ok),
                "Feasible before Fix-Route": sum(not _true(r.get("time_violated")) for r, _ in ok),
                "Mean gap to exact (%)": sum(gaps) / len(gaps) if gaps else None,
                "Mean time (s)": sum(times) / len(times) if times else None,
            }
        )
    return out


def markdown_lines(
    valid: Sequence[dict[str, Any]], solved: Sequence[dict[str, object]]
) -> list[str]:
    """The NL section of ``tsptw_tables.md``."""
    from hqts.experiments.reports import markdown_table

    lines = [
        "## NL model (list variable, `hqts.nl.models.build_tsptw_nl`)\n",
        "Local validation, no token needed: each starting order of each test route (and the "
        "reversed best-known order) is set as the state of the model's list variable, and the "
        "model's objective and constraints are read and compared with the checker "
        "(`hqts.check.evaluation`). Objective = distance within a relative 1e-9. Min time limit: "
        "dwave-system's default estimate for the Leap hybrid NL solver.\n",
        markdown_table(validation_summary(valid), 3),
    ]
    if solved:
        lines += [
            "NL solves (Leap hybrid NL solver):\n",
            markdown_table(list(solved), 2),
        ]
    else:
        lines += [
            "No NL solve in these results: the Leap hybrid NL solver runs only in D-Wave's "
            "cloud and needs a token (`--cloud` or `--routers nl`).\n"
        ]
    return lines
