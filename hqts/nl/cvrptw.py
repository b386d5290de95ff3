"""The whole CVRPTW of a small instance as an NL model: one list per vehicle (disjoint lists).

The CQM side has :func:`hqts.cqm.models.build_cvrptw_cqm` (paper §III-B, eq. 7) with
``|K| |N|^2`` binaries. Here the decision is a :class:`~dwave.optimization.symbols.DisjointLists`
symbol: ``|K|`` lists that together hold every customer exactly once, so neither the
"visit once" constraints nor subtour elimination are needed. Written here, with the
project's semantics (:func:`hqts.check.evaluation.check_solution`), for the reasons given in
:mod:`hqts.nl.models` (the package's generator bounds the end of service, starts at 0, and
caps the stops per route at ``max(10, 3 n / |K|)``).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from hqts.base.errors import InputError
from hqts.base.tolerances import FEASIBILITY_TOL
from hqts.model.instance import Instance
from hqts.nl.models import NLModelSize, require_dwave_optimization

#: Due date of the padding node that unused positions of a list point to.
_OPEN = 1e12


@dataclass(frozen=True)
class CVRPTWVerdict:
    """What the model says of one state.

    Attributes
    ----------
    routes
        The state decoded into customer numbers, one tuple per vehicle (empty ones kept).
    objective
        Total distance.
    feasible
        Every constraint holds.
    violated
        Labels of the constraints that do not hold (``"capacity v2"``, ``"due v0 pos 3"``,
        ``"return v1"``, ``"stops v4"``).
    """

    routes: tuple[tuple[int, ...], ...]
    objective: float
    feasible: bool
    violated: tuple[str, ...]


@dataclass(frozen=True, eq=False)
class CVRPTWNLModel:
    """A locked NL model of a CVRPTW and how to read it.

    Attributes
    ----------
    model
        The :class:`dwave.optimization.Model` (locked).
    lists
        Its disjoint-lists decision.
    customers
        The customers served; list value ``i`` is ``customers[i]``.
    constraints
        Constraint symbols, in the order of ``labels``.
    labels
        One label per constraint.
    max_stops
        Positions per list that carry a time window (and a cap on the list's length when
        smaller than the number of customers).
    """

    model: Any
    lists: Any
    customers: tuple[int, ...]
    constraints: tuple[Any, ...]
    labels: tuple[str, ...]
    max_stops: int

    @property
    def num_vehicles(self) -> int:
        """Number of lists."""
        return int(self.lists.num_disjoint_lists())

    def size(self) -> NLModelSize:
        """Number of decisions, constraints and expression-graph nodes."""
        m = self.model
        return NLModelSize(
            int(m.num_decisions()), int(m.num_constraints()), int(m.num_nodes()),
            int(m.state_size()),
        )  # fmt: skip

    def set_routes(self, routes: Sequence[Sequence[int]]) -> None:
        """Make ``routes`` (customer numbers; empty routes may be left out) the only state."""
        pos = {c: k for k, c in enumerate(self.customers)}
        routes = [list(map(int, r)) for r in routes if len(r)]
        if len(routes) > self.num_vehicles:
            raise ValueError(f"{len(routes)} routes for {self.num_vehicles} vehicles")
        if sorted(c for r in routes for c in r) != sorted(self.customers):
            raise ValueError("the routes do not serve each of the model's customers once")
        state = [[pos[c] for c in r] for r in routes]
        state += [[] for _ in range(self.num_vehicles - len(state))]
        self.model.states.resize(1)
        self.lists.set_state(0, state)

    def verdict(self, index: int = 0) -> CVRPTWVerdict:
        """Objective and constraints of state ``index``."""
        routes = tuple(
            tuple(self.customers[int(i)] for i in np.asarray(self.lists[v].state(index)))
            for v in range(self.num_vehicles)
        )
        violated = tuple(
            lab
            for lab, c in zip(self.labels, self.constraints, strict=True)
            if not bool(c.state(index))
        )
        objective = float(self.model.objective.state(index))
        return CVRPTWVerdict(routes, objective, not violated, violated)

    def evaluate(self, routes: Sequence[Sequence[int]]) -> CVRPTWVerdict:
        """Set ``routes`` as the only state and read the verdict."""
        self.set_routes(routes)
        return self.verdict(0)


def _fleet_arguments(
    instance: Instance,
    customers: Sequence[int] | None,
    num_vehicles: int | None,
    max_stops: int | None,
) -> tuple[list[int], int, int]:
    """Checked ``(customers, number of lists, positions per list)`` of :func:`build_cvrptw_nl`."""
    n_all = instance.num_customers
    custs = list(range(1, n_all + 1)) if customers is None else [int(c) for c in customers]
    if not custs or len(set(custs)) != len(custs) or any(not 1 <= c <= n_all for c in custs):
        raise InputError(f"customers must be distinct numbers 1..{n_all}")
    n = len(custs)
    k_max = min(instance.num_vehicles, n) if num_vehicles is None else int(num_vehicles)
    if k_max < 1:
        raise InputError(f"num_vehicles must be >= 1, got {k_max}")
    length = n if max_stops is None else min(int(max_stops), n)
    if length < 1:
        raise InputError(f"max_stops must be >= 1, got {max_stops}")
    return custs, k_max, length


def _padded_data(instance: Instance, custs: list[int], time_eps: float) -> dict[str, Any]:
    """The model's constants, with a padding node ``len(custs)`` that costs and takes nothing.

    ``cost`` and ``time`` are ``(between, out, back)``: customer to customer, depot to
    customer and customer to depot, from the cost and the travel-time matrices.
    """
    s = np.asarray(custs)
    n = len(custs)

    def padded(mat: NDArray[np.float64]) -> tuple[NDArray[np.float64], ...]:
        between = np.zeros((n + 1, n + 1))
        between[:n, :n] = mat[np.ix_(s, s)]
        return between, np.r_[mat[0, s], 0.0], np.r_[mat[s, 0], 0.0]

    return {
        "cost": padded(np.asarray(instance.cost, dtype=float)),
        "time": padded(np.asarray(instance.duration, dtype=float)),
        "ready": np.r_[np.asarray(instance.ready, dtype=float)[s], 0.0],
        "due": np.r_[np.asarray(instance.due, dtype=float)[s] + time_eps, _OPEN],
        "service": np.r_[np.asarray(instance.service, dtype=float)[s], 0.0],
        "demand": np.asarray(instance.demand, dtype=float)[s],
    }


def _time_chain(r: Any, size: Any, c: dict[str, Any]) -> list[tuple[str, Any]]:
    """The due-date rows of one list ``r`` and its return, as ``(label, expression)``.

    A position past the list's end points to the padding node, whose time is the previous
    one; ``c`` holds the model's constants (travel times, windows, service, positions).
    """
    from dwave.optimization.mathematical import maximum, where

    rows = []
    t: Any = c["depot_ready"]
    prev: Any = None
    for k, position in enumerate(c["positions"]):
        idx = where(size >= position, r[k : k + 1].sum(), c["pad"])
        travel = c["out"][idx] if prev is None else c["between"][prev, idx]
        start = maximum(t + travel, c["ready"][idx])
        rows.append((f"due v{{v}} pos {k}", start <= c["due"][idx]))
        t = start + c["service"][idx]
        prev = idx
    last = where(size >= c["positions"][0], r[-1:].sum(), c["pad"])
    rows.append(("return v{v}", t + c["back"][last] <= c["depot_due"]))
    return rows


def _constants(
    m: Any, instance: Instance, data: dict[str, Any], time_eps: float, length: int
) -> dict[str, Any]:
    """The model's constant nodes; travel times share the cost's nodes when they are equal.

    ``cost`` is ``(out, between, back)``; the time chain's nodes are ``out``, ``between``
    and ``back`` (see :func:`_time_chain`).
    """
    between, out, back = data["cost"]
    c_between, c_out, c_back = m.constant(between), m.constant(out), m.constant(back)
    c: dict[str, Any] = {"cost": (c_out, c_between, c_back)}
    c["between"], c["out"], c["back"] = c_between, c_out, c_back
    if instance.cost is not instance.duration:
        t_between, t_out, t_back = data["time"]
        c["between"], c["out"], c["back"] = (m.constant(t_between), m.constant(t_out),
                                             m.constant(t_back))  # fmt: skip
    c["ready"], c["due"] = m.constant(data["ready"]), m.constant(data["due"])
    c["service"] = m.constant(data["service"])
    c["demand"], c["pad"] = m.constant(data["demand"]), m.constant(float(len(data["demand"])))
    c["depot_ready"] = m.constant(float(instance.ready[0]))
    c["depot_due"] = m.constant(float(instance.due[0]) + time_eps)
    c["capacity"], c["length"] = m.constant(float(instance.capacity)), m.constant(float(length))
    c["positions"] = [m.constant(float(k + 1)) for k in range(length)]
    return c


def build_cvrptw_nl(
    instance: Instance,
    customers: Sequence[int] | None = None,
    num_vehicles: int | None = None,
    max_stops: int | None = None,
    time_eps: float = FEASIBILITY_TOL,
) -> CVRPTWNLModel:
    """The CVRPTW on (a subset of) the customers as an NL model with disjoint lists.

    Parameters
    ----------
    instance
        The problem; the objective sums ``instance.cost`` and the time chain uses
        ``instance.duration`` (one matrix on coordinate instances), arcs in travel direction.
    customers
        The customers to serve; all of them by default.
    num_vehicles
        Number of lists; default ``min(instance.num_vehicles, len(customers))``.
    max_stops
        Positions per list with a time window; default ``len(customers)`` (exact). A smaller
        value adds the constraint *list length <= max_stops* and makes the graph smaller
        (it has ``O(|K| max_stops)`` nodes).
    time_eps
        Slack on every due date, the checker's tolerance.

    Returns
    -------
    CVRPTWNLModel

    Notes
    -----
    For each vehicle ``v`` with list ``r`` of length ``m``: objective ``d[0, r_0] + Σ d[r_{k-1},
    r_k] + d[r_{m-1}, 0]`` (eq. 1 summed over the vehicles, an empty list costs 0);
    ``Σ q[r_k] <= Q`` (capacity, eq. 7's load constraint); for each position ``k <
    max_stops`` the start of service ``s_k = max(s_{k-1} + σ_{k-1} + d[r_{k-1}, r_k], e_{r_k})
    <= l_{r_k} + ε``, where a position past the list's end points to a padding node with no
    distance, no service and no due date, so that its time is the previous one; and the
    return ``s_last + σ_last + d[r_{m-1}, 0] <= l_0 + ε``. The depot is left at its ready time.
    """
    require_dwave_optimization()
    from dwave.optimization import Model

    custs, k_max, length = _fleet_arguments(instance, customers, num_vehicles, max_stops)
    n = len(custs)
    m = Model()
    lists = m.disjoint_lists_symbol(primary_set_size=n, num_disjoint_lists=k_max)
    c = _constants(m, instance, _padded_data(instance, custs, time_eps), time_eps, length)
    constraints: list[Any] = []
    labels: list[str] = []
    costs: list[Any] = []
    for v in range(k_max):
        r = lists[v]
        size: Any = r.size()
        constraints.append(m.add_constraint(c["demand"][r].sum() <= c["capacity"]))
        labels.append(f"capacity v{v}")
        if length < n:
            constraints.append(m.add_constraint(size <= c["length"]))
            labels.append(f"stops v{v}")
        for label, row in _time_chain(r, size, c):
            constraints.append(m.add_constraint(row))
            labels.append(label.format(v=v))
        cost_out, cost_between, cost_back = c["cost"]
        costs += [cost_out[r[:1]].sum(), cost_back[r[-1:]].sum(), cost_between[r[:-1], r[1:]].sum()]
    total = costs[0]
    for term in costs[1:]:
        total = total + term
    m.minimize(total)
    m.lock()
    return CVRPTWNLModel(m, lists, tuple(custs), tuple(constraints), tuple(labels), length)
