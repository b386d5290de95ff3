"""Paper §V-B: one route at a time (TSPTW), Tables II-VI and Fig. 3.

Test routes are taken from the best-known solutions of C207, C104, C102 and C202:

* sizes: the paper's 2, 4, 6, 8, 9, 10, 13 and 35 stops, plus every other size between 2 and
  ``max_stops`` that some best-known route has;
* for each size, the first best-known route (in file order) with exactly that many stops;
  when there is none, the first ``size`` stops of the shortest route that is longer (a
  prefix of a time-feasible route keeps all its windows; the return to the depot is checked
  anyway and reported). A size longer than every route of an instance is skipped there.

Each test route is given in several starting orders: its own order (order 0) and seeded
shuffles (orders 1, 2, ...). The distance of the starting order is the *pre-optimized
cost*. Each starting order is sent to every router configuration available here (classical,
CQM formulations on HiGHS, QUBO on simulated annealing, ...), which gives the *optimized
cost*, whether the router's route breaks a time window (*time violated*, before any repair)
and whether the cost went down (*improved*). Fix-Route (paper Algorithm 1) is then applied
and its outcome recorded as well.

The determinism table (Table VI) solves the same input (order 0 of every size up to 10 stops
of C102) ``repeats`` times with each router, each time with a fresh random stream.

Everything is appended to ``tsptw_results.csv`` as it finishes; a rerun skips what is there.
"""

from __future__ import annotations

import logging
import math
import time
from collections.abc import Callable, Iterable, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from hqts.base.atomic import atomic_write_text
from hqts.base.errors import HQTSError, SolverUnavailableError
from hqts.check.evaluation import evaluate_route, round_cost
from hqts.experiments.reports import markdown_table, save_figure, write_csv
from hqts.experiments.results import append_record, read_records
from hqts.experiments.tsptw_nl import validation_rows as nl_validation_rows
from hqts.model.instance import Instance
from hqts.routing.registry import RouterSpec, all_specs

logger = logging.getLogger(__name__)

#: Instances of the paper's TSPTW study.
PAPER_INSTANCES = ("C207", "C104", "C102", "C202")
#: Route sizes named in the paper (Tables II-VI, Fig. 3).
PAPER_SIZES = (2, 4, 6, 8, 9, 10, 13, 35)
#: The paper's tables: (table, instance, stops).
PAPER_TABLES = (
    ("Table II", "C207", 10),
    ("Table III", "C207", 13),
    ("Table IV", "C207", 35),
    ("Table V", "C102", 13),
)
#: Instance and largest size of the determinism table (Table VI).
REPEAT_INSTANCE = "C102"
REPEAT_MAX_STOPS = 10

RESULT_FIELDS = (
    "kind",
    "instance",
    "stops",
    "source",
    "order",
    "repeat",
    "model",
    "router",
    "formulation",
    "sampler",
    "pre_cost",
    "pre_violated",
    "opt_cost",
    "time_violated",
    "improved",
    "repair_step",
    "repaired_cost",
    "repaired_violated",
    "solve_time_s",
    "route",
    "error",
)


@dataclass(frozen=True)
class TestRoute:
    """A route cut from a best-known solution.

    Attributes
    ----------
    instance
        Instance name.
    stops
        Number of stops.
    route
        The customers in the best-known order.
    source
        How it was chosen: ``"BKS route 3"`` or ``"first 13 of BKS route 2 (35 stops)"``.
    feasible
        Whether this order keeps every window (the return to the depot included).
    """

    instance: str
    stops: int
    route: tuple[int, ...]
    source: str
    feasible: bool


@dataclass(frozen=True)
class TSPTWConfig:
    """Parameters of the TSPTW experiment.

    Attributes
    ----------
    instance_dir
        Where the Solomon ``.vrp`` and ``.sol`` files are.
    instances
        Instance names.
    sizes
        Route sizes wanted (sizes of whole best-known routes up to ``max_stops`` are added).
    max_stops
        Largest route size.
    orders
        Starting orders per test route (the own order plus ``orders - 1`` shuffles).
    time_limit_s
        Time limit per router call.
    repeats
        Solves of the same input in the determinism table (0: no table).
    seed
        Seed of the experiment's generator (shuffles and the routers' random streams).
    configs
        Router configurations; ``None``: every one available here.
    cloud
        With ``configs=None``: also the cloud samplers (Leap CQM, Leap NL, QPU), which need an
        account.
    nl_validation
        Check the NL model (:mod:`hqts.nl.models`) locally on every starting order
        (``nl_model.csv`` and a section of the tables); needs no token, but needs
        dwave-optimization (the ``leap`` extra), and is left out without it.
    """

    instance_dir: Path
    instances: tuple[str, ...] = PAPER_INSTANCES
    sizes: tuple[int, ...] = PAPER_SIZES
    max_stops: int = 35
    orders: int = 5
    time_limit_s: float = 10.0
    repeats: int = 3
    seed: int = 0
    configs: tuple[RouterSpec, ...] | None = None
    cloud: bool = False
    nl_validation: bool = True

    def __post_init__(self) -> None:
        if self.max_stops < 1:
            raise ValueError(f"max_stops must be >= 1, got {self.max_stops}")
        if self.orders < 1:
            raise ValueError(f"orders must be >= 1, got {self.orders}")
        if not self.time_limit_s > 0:
            raise ValueError(f"time_limit_s must be > 0, got {self.time_limit_s}")
        if self.repeats < 0:
            raise ValueError(f"repeats must be >= 0, got {self.repeats}")


# ----------------------------------------------------------------------------- routers


def available_routers(
    configs: Iterable[RouterSpec] | None = None, cloud: bool = False
) -> tuple[list[tuple[RouterSpec, Any]], list[tuple[RouterSpec, str]]]:
    """The routers that can be built here, and why the others cannot.

    Parameters
    ----------
    configs
        Configurations to try; default every one of :func:`hqts.routing.registry.all_specs`.
    cloud
        With the default list: include the cloud samplers.

    Returns
    -------
    (usable, unavailable)
        ``(config, router)`` pairs, and ``(config, reason)`` pairs.
    """
    wanted = list(configs) if configs is not None else all_specs(cloud)
    usable: list[tuple[RouterSpec, Any]] = []
    missing: list[tuple[RouterSpec, str]] = []
    for cfg in dict.fromkeys(wanted):
        try:
            usable.append((cfg, cfg.build()))
        except (HQTSError, ImportError, ValueError, KeyError, TypeError) as exc:
            logger.info("router %s unavailable: %s", cfg.label, exc)
            missing.append((cfg, f"{type(exc).__name__}: {exc}"))
    return usable, missing


# ----------------------------------------------------------------------------- test routes


def select_routes(
    instance: Instance,
    bks_routes: Sequence[Sequence[int]],
    sizes: Iterable[int] = PAPER_SIZES,
    max_stops: int = 35,
) -> list[TestRoute]:
    """The test routes of one instance (see the module docstring for the rule).

    Parameters
    ----------
    instance
        The instance.
    bks_routes
        Its best-known routes, in file order.
    sizes
        Sizes wanted; whole-route sizes between 2 and ``max_stops`` are added.
    max_stops
        Largest size.
    """
    routes = [tuple(int(c) for c in r) for r in bks_routes if len(r)]
    wanted = {int(s) for s in sizes if 1 <= int(s) <= max_stops}
    wanted |= {len(r) for r in routes if 2 <= len(r) <= max_stops}
    out: list[TestRoute] = []
    for size in sorted(wanted):
        exact = [k for k, r in enumerate(routes) if len(r) == size]
        if exact:
            k = exact[0]
            route, source = routes[k], f"BKS route {k + 1}"
        else:
            longer = sorted((len(r), k) for k, r in enumerate(routes) if len(r) > size)
            if not longer:
                logger.info("%s: no route has %d stops or more; size skipped", instance.name, size)
                continue
            n, k = longer[0]
            route, source = routes[k][:size], f"first {size} of BKS route {k + 1} ({n} stops)"
        feasible = evaluate_route(instance, route).feasible
        out.append(TestRoute(instance.name, size, route, source, feasible))
    return out


def starting_orders(
    route: Sequence[int], orders: int, rng: np.random.Generator
) -> list[tuple[int, ...]]:
    """The route's own order, then ``orders - 1`` shuffles drawn from ``rng``.

    A shuffle equal to an earlier order is kept (routes of 2 stops have only 2 orders).
    """
    base = tuple(int(c) for c in route)
    out = [base]
    for _ in range(orders - 1):
        out.append(tuple(int(c) for c in rng.permutation(np.asarray(base))))
    return out


# ----------------------------------------------------------------------------- solving


def _cost(instance: Instance, route: Sequence[int]) -> tuple[float, bool]:
    rep = evaluate_route(instance, route)
    return round_cost(instance, rep.distance), not rep.time_feasible


def solve_one(
    instance: Instance,
    order: Sequence[int],
    router: Any,
    rng: np.random.Generator,
    time_limit_s: float,
) -> dict[str, Any]:
    """Route one starting order with one router, then repair; the measures of one row."""
    from hqts.routing.repair import fix_route

    pre_cost, pre_violated = _cost(instance, order)
    rec: dict[str, Any] = {"pre_cost": pre_cost, "pre_violated": pre_violated}
    t0 = time.perf_counter()
    try:
        res = router.route(instance, list(order), rng, time_limit_s)
    except Exception as exc:  # noqa: BLE001 - recorded in the row
        rec["solve_time_s"] = time.perf_counter() - t0
        rec["error"] = f"{type(exc).__name__}: {exc}".replace("\n", " ")[:300]
        return rec
    routed = tuple(int(c) for c in res.route)
    rec["solve_time_s"] = float(getattr(res, "solve_time_s", time.perf_counter() - t0))
    if res.info.get("status") == "not-sent":  # a cloud call the deadline left no room for
        rec["sampler"] = ""
        rec["error"] = f"not sent: {res.info.get('reason', '')}"[:300]
        return rec
    if sorted(routed) != sorted(int(c) for c in order):
        rec["error"] = "router returned a route that is not a permutation of the stops"
        rec["route"] = " ".join(map(str, routed))
        return rec
    opt_cost, violated = _cost(instance, routed)
    rep = fix_route(instance, routed, order)
    rep_cost, rep_violated = _cost(instance, rep.route)
    rec.update(
        opt_cost=opt_cost,
        time_violated=violated,
        improved=opt_cost < pre_cost - 1e-9,
        repair_step=rep.step,
        repaired_cost=rep_cost,
        repaired_violated=rep_violated,
        route=" ".join(map(str, routed)),
    )
    if res.formulation:
        rec["formulation"] = res.formulation
    if res.sampler:
        rec["sampler"] = res.sampler
    return rec


def _row_key(rec: dict[str, Any]) -> tuple[str, str, str, str, str, str]:
    return tuple(
        str(rec.get(k, "")) for k in ("kind", "instance", "stops", "order", "repeat", "model")
    )  # type: ignore[return-value]


@dataclass
class TSPTWOutputs:
    """Files written by :func:`run_tsptw`."""

    results_csv: Path
    tables_md: Path
    tables_csv: Path
    routes_csv: Path
    determinism_csv: Path
    violations_csv: Path
    figure: Path
    nl_csv: Path | None = None
    unavailable: list[tuple[str, str]] = field(default_factory=list)


def run_tsptw(
    config: TSPTWConfig,
    out_dir: str | Path,
    progress: Callable[[int, int, str], None] | None = None,
) -> TSPTWOutputs:
    """Run the TSPTW experiment and write its tables and figure into ``out_dir``.

    Parameters
    ----------
    config
        The experiment's parameters.
    out_dir
        Output folder (created).
    progress
        Called as ``progress(done, total, what)`` after each solve.

    Returns
    -------
    TSPTWOutputs
    """

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    results = out / "tsptw_results.csv"
    usable, missing = available_routers(config.configs, config.cloud)
    if not usable:
        raise SolverUnavailableError("no router can run here")

    nl_validation = config.nl_validation and _has_dwave_optimization()
    rng = np.random.default_rng(config.seed)
    tests, instances = _test_routes(config)
    write_csv(
        out / "tsptw_routes.csv",
        [
            {
                "instance": t.instance,
                "stops": t.stops,
                "source": t.source,
                "feasible": t.feasible,
                "route": " ".join(map(str, t.route)),
            }
            for t in tests
        ],
    )

    tasks, nl_rows = _plan_tasks(config, tests, instances, usable, rng, nl_validation)

    done = {_row_key(r) for r in read_records(results) if r.get("model")}
    total = len(tasks)
    for n, (base, order, router, stream) in enumerate(tasks, start=1):
        if _row_key(base) in done:
            continue
        inst = instances[str(base["instance"])]
        rec = {**base, **solve_one(inst, order, router, stream, config.time_limit_s)}
        append_record(results, RESULT_FIELDS, rec)
        if progress is not None:
            progress(n, total, f"{base['instance']} {base['stops']} stops {base['model']}")

    rows = [r for r in read_records(results) if r.get("model")]
    nl_csv = write_csv(out / "nl_model.csv", nl_rows) if nl_rows else None
    outputs = write_tsptw_report(rows, out, nl_rows)
    outputs.nl_csv = nl_csv
    outputs.unavailable = [(c.label, why) for c, why in missing]
    return outputs


_Task = tuple[dict[str, Any], tuple[int, ...], Any, np.random.Generator]


def _test_routes(config: TSPTWConfig) -> tuple[list[TestRoute], dict[str, Instance]]:
    """The test routes cut from each instance's best-known solution, and the instances."""
    from hqts.io import read_instance, read_solution

    tests: list[TestRoute] = []
    instances: dict[str, Instance] = {}
    for name in config.instances:
        inst = read_instance(Path(config.instance_dir) / f"{name}.vrp", "dimacs")
        sol = read_solution(Path(config.instance_dir) / f"{name}.sol", inst)
        instances[name] = inst
        tests.extend(select_routes(inst, sol.routes, config.sizes, config.max_stops))
    return tests, instances


def _plan_tasks(
    config: TSPTWConfig,
    tests: list[TestRoute],
    instances: dict[str, Instance],
    usable: list[tuple[RouterSpec, Any]],
    rng: np.random.Generator,
    nl_validation: bool,
) -> tuple[list[_Task], list[dict[str, object]]]:
    """Every (route, starting order, router) task with its own random stream.

    They are drawn up front in a fixed order, so that a rerun (resume) gives each task the
    very same inputs whatever was done before.
    """
    tasks: list[_Task] = []
    nl_rows: list[dict[str, object]] = []
    for t in tests:
        orders = starting_orders(t.route, config.orders, rng)
        if nl_validation:
            nl_rows += nl_validation_rows(instances[t.instance], t.stops, t.source, orders)
        for k, order in enumerate(orders):
            for cfg, router in usable:
                tasks.append((_base(t, "orders", k, 0, cfg), order, router, rng.spawn(1)[0]))
    for t in tests if config.repeats else []:
        if t.instance != REPEAT_INSTANCE or t.stops > REPEAT_MAX_STOPS:
            continue
        for cfg, router in usable:
            for rep in range(config.repeats):
                tasks.append((_base(t, "repeat", 0, rep, cfg), t.route, router, rng.spawn(1)[0]))
    return tasks, nl_rows


def _has_dwave_optimization() -> bool:
    try:
        import dwave.optimization  # noqa: F401
    except ImportError:
        logger.warning("dwave-optimization is not installed: no NL model validation")
        return False
    return True


def _base(t: TestRoute, kind: str, order: int, repeat: int, cfg: RouterSpec) -> dict[str, Any]:
    return {
        "kind": kind,
        "instance": t.instance,
        "stops": t.stops,
        "source": t.source,
        "order": order,
        "repeat": repeat,
        "model": cfg.label,
        "router": cfg.router,
        "formulation": cfg.formulation or "",
        "sampler": cfg.sampler or "",
    }


# ----------------------------------------------------------------------------- reports


def _yes(value: object) -> str:
    text = str(value).strip().lower()
    if text in ("true", "1", "yes"):
        return "Yes"
    if text in ("false", "0", "no"):
        return "No"
    return ""


def _num(value: object) -> float | None:
    try:
        v = float(str(value))
    except ValueError:
        return None
    return v if math.isfinite(v) else None


def paper_shaped(rows: Sequence[dict[str, Any]]) -> list[dict[str, object]]:
    """Rows shaped like Tables II-V: per model and starting order, pre-optimized cost,
    optimized cost, time violated, improved (plus the repair's outcome)."""
    out: list[dict[str, object]] = []
    for r in rows:
        out.append(
            {
                "Instance": r["instance"],
                "Stops": int(str(r["stops"])),
                "Model": r["model"],
                "Order": int(str(r["order"])),
                "Pre-Optimized Cost": _num(r.get("pre_cost")),
                "Optimized Cost": _num(r.get("opt_cost")),
                "Time Violated": _yes(r.get("time_violated")),
                "Improved Cost": _yes(r.get("improved")),
                "After Fix-Route": _num(r.get("repaired_cost")),
                "Repair": r.get("repair_step") or "",
                "Error": r.get("error") or "",
            }
        )
    return out


def violation_proportions(rows: Sequence[dict[str, Any]]) -> list[dict[str, object]]:
    """Fig. 3 data: per model and size, the share of routes with a time-window violation
    before repair (over all instances and starting orders)."""
    cells: dict[tuple[str, int], list[bool]] = {}
    for r in rows:
        if r.get("kind") != "orders" or r.get("error") or _yes(r.get("time_violated")) == "":
            continue
        cells.setdefault((str(r["model"]), int(str(r["stops"]))), []).append(
            _yes(r["time_violated"]) == "Yes"
        )
    return [
        {
            "model": m,
            "stops": s,
            "routes": len(v),
            "violated": sum(v),
            "proportion": sum(v) / len(v),
        }
        for (m, s), v in sorted(cells.items())
    ]


def plot_violations(props: Sequence[dict[str, object]], path: str | Path) -> Path:
    """Fig. 3: proportion of routes with a time-window violation against the number of stops,
    one line per model and sampler."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.5, 4.0))
    for model in dict.fromkeys(str(p["model"]) for p in props):
        pts = [p for p in props if p["model"] == model]
        xs = [int(str(p["stops"])) for p in pts]
        ys = [float(str(p["proportion"])) for p in pts]
        ax.plot(xs, ys, marker="o", label=model)
    ax.set_xlabel("number of stops")
    ax.set_ylabel("proportion of routes with a time violation")
    ax.set_ylim(-0.05, 1.05)
    ax.set_title("Time-window violations before repair")
    ax.grid(alpha=0.3)
    ax.legend(fontsize="small")
    fig.tight_layout()
    return save_figure(fig, path, dpi=150)


def determinism_table(rows: Sequence[dict[str, Any]]) -> list[dict[str, object]]:
    """Table VI: the same input solved several times; one row per solve, plus whether all
    solves of that input gave the same route."""
    rep = [r for r in rows if r.get("kind") == "repeat"]
    groups: dict[tuple[str, str, str], list[dict[str, Any]]] = {}
    for r in rep:
        groups.setdefault((str(r["model"]), str(r["instance"]), str(r["stops"])), []).append(r)
    out: list[dict[str, object]] = []
    for (model, inst, stops), grp in sorted(
        groups.items(), key=lambda kv: (kv[0][0], int(kv[0][2]))
    ):
        same = len({g.get("route") for g in grp}) == 1 and not any(g.get("error") for g in grp)
        for g in sorted(grp, key=lambda g: int(str(g["repeat"]))):
            out.append(
                {
                    "Model": model,
                    "Instance": inst,
                    "Stops": int(stops),
                    "Repeat": int(str(g["repeat"])),
                    "Pre-Optimized Cost": _num(g.get("pre_cost")),
                    "Optimized Cost": _num(g.get("opt_cost")),
                    "Time Violated": _yes(g.get("time_violated")),
                    "Improved Cost": _yes(g.get("improved")),
                    "Same Route Every Time": "Yes" if same else "No",
                    "Error": g.get("error") or "",
                }
            )
    return out


def write_tsptw_report(
    rows: Sequence[dict[str, Any]],
    out_dir: str | Path,
    nl_rows: Sequence[dict[str, Any]] = (),
) -> TSPTWOutputs:
    """Write the TSPTW tables (CSV + Markdown) and Fig. 3 from the result rows.

    ``nl_rows`` (:func:`hqts.experiments.tsptw_nl.validation_rows`) add the NL model's
    section: its local validation, and its solves when the ``nl`` router ran.
    """
    out = Path(out_dir)
    main = [r for r in rows if r.get("kind") == "orders"]
    shaped = paper_shaped(main)
    tables_csv = write_csv(out / "tsptw_tables.csv", shaped)
    props = violation_proportions(main)
    violations_csv = write_csv(out / "fig3_time_violations.csv", props)
    figure = plot_violations(props, out / "fig3_time_violations.png")
    det = determinism_table(rows)
    determinism_csv = write_csv(out / "table6_determinism.csv", det)

    lines = [
        "# TSPTW experiment (paper §V-B)\n",
        "Pre-optimized cost: distance of the starting order (order 0 = the best-known "
        "solution's own order, others = seeded shuffles). Time violated: the router's route "
        "starts a service after its due date (before Fix-Route). Improved: optimized cost "
        "below the pre-optimized cost.\n",
    ]
    paper = {(inst, stops): table for table, inst, stops in PAPER_TABLES}
    cells = sorted({(str(r["Instance"]), int(str(r["Stops"]))) for r in shaped})
    for inst, stops in cells:
        title = f"## {inst}, {stops} stops"
        if (inst, stops) in paper:
            title += f" (paper {paper[(inst, stops)]})"
        sel = [
            {k: v for k, v in r.items() if k not in ("Instance", "Stops")}
            for r in shaped
            if r["Instance"] == inst and r["Stops"] == stops
        ]
        lines += [title + "\n", markdown_table(sel, 1)]
    lines += ["## Fig. 3 data: proportion of routes with a time violation\n"]
    lines += [markdown_table(props, 2)]
    lines += ["## Table VI: the same input solved repeatedly\n", markdown_table(det, 1)]
    if nl_rows:
        from hqts.experiments.tsptw_nl import markdown_lines, solve_summary

        lines += markdown_lines(nl_rows, solve_summary(rows))
    tables_md = out / "tsptw_tables.md"
    atomic_write_text(tables_md, "\n".join(lines))
    return TSPTWOutputs(
        results_csv=out / "tsptw_results.csv",
        tables_md=tables_md,
        tables_csv=tables_csv,
        routes_csv=out / "tsptw_routes.csv",
        determinism_csv=determinism_csv,
        violations_csv=violations_csv,
        figure=figure,
    )


def config_dict(config: TSPTWConfig) -> dict[str, Any]:
    """The configuration as JSON-friendly data (for ``run.json``)."""
    d = asdict(config)
    d["instance_dir"] = str(config.instance_dir)
    d["configs"] = None if config.configs is None else [c.label for c in config.configs]
    return d
