"""The fleet search with optional visits: prizes and mutually exclusive groups (issue 29).

:class:`VisitsEngine` is :class:`hqts.search.fleet_engine.FleetEngine` on an instance with
:class:`~hqts.model.visits.Visits` (a homogeneous instance is first given its one-type fleet,
:func:`hqts.pipeline.solver_visits.search_instance`). The objective is the fleet's cost plus
the prizes of the clients left out (PyVRP's ``uncollected_prizes``). A client left out has
``route_of = -1``: the tabu kernel makes no move with it, so between two changes of the
served set the prizes are a constant, and the kernel's record is kept in its own frame (the
best cost minus the current uncollected prizes, :meth:`VisitsEngine.run`).

Who is served is decided by :mod:`hqts.search.optional_moves`:

- the construction puts every optional client where it fits (cheapest feasible insertion),
  gives every required group its cheapest member and serves every required client
  (penalized insertion); the walk's sweeps then trim what does not pay;
- after every chunk of kernel iterations, one sweep of the optional moves (insert when the
  cheapest feasible insertion costs less than the prize, remove when the saving is larger,
  replace a served optional neighbour, re-decide each group's member) on the current state,
  with the kernel's penalty weights;
- each restart ruins and recreates: a client and its neighbours or a short route are taken out
  (as the fleet engine does), or, every third restart, a cluster of left-out clients is put in
  (penalized) to open a route no single insertion pays for; then the sweep decides what stays.

The answer is feasible only with every required client served, exactly one member of each
required group and at most one of each optional group.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from hqts.base.tolerances import FEASIBILITY_TOL
from hqts.model.instance import Instance
from hqts.search.fleet_engine import INSERT_WEIGHT, FleetEngine
from hqts.search.fleet_layout import FleetLayout, fleet_layout
from hqts.search.fleet_moves import insert_all, remove_clients
from hqts.search.kernels import (
    BASIC_PAIR_MOVES,
    INTRA_MOVES,
    Record,
    Schedule,
    tabu_iterations,
)
from hqts.search.optional_moves import drop_routes, group_pass, insert_feasible, optional_pass
from hqts.search.state import SearchState
from hqts.search.tabu import TabuParams
from hqts.search.vehicles import fleet_totals

#: Sweeps of the optional moves at a restart; chunks of kernel iterations between two sweeps
#: during the walk (a sweep that changes the served set makes the kernel re-evaluate every
#: move, about a chunk's time at 1,000 clients).
RESTART_SWEEPS = 4
SWEEP_EVERY = 5


class VisitArrays(NamedTuple):
    """The visits per search node (see :mod:`hqts.search.optional_moves`)."""

    prize: NDArray[np.float64]
    required: NDArray[np.bool_]
    gid: NDArray[np.int64]
    gptr: NDArray[np.int64]
    gmem: NDArray[np.int64]
    greq: NDArray[np.bool_]


def visit_arrays(instance: Instance, layout: FleetLayout) -> VisitArrays:
    """``instance.visits`` in the search's node numbering, prizes in its cost units."""
    visits = instance.visits
    assert visits is not None, "VisitsEngine needs an instance with visits"
    n1 = layout.problem.cost.shape[0]
    first = layout.first
    base = layout.base
    prize = np.zeros(n1)
    required = np.ones(n1, dtype=np.bool_)
    prize[first:] = visits.prize[base[first:]] / layout.cost_unit
    required[first:] = visits.required[base[first:]]
    gid = np.full(n1, -1, dtype=np.int64)
    gptr, gmem = [0], []
    for g, grp in enumerate(visits.groups):
        nodes = [layout.to_search(c) for c in grp.clients]
        gid[nodes] = g
        gmem.extend(nodes)
        gptr.append(len(gmem))
    greq = np.array([grp.required for grp in visits.groups], dtype=np.bool_)
    return VisitArrays(prize, required, gid, np.asarray(gptr, dtype=np.int64),
                       np.asarray(gmem, dtype=np.int64), greq)  # fmt: skip


class VisitsEngine(FleetEngine):
    """Tabu search over a fleet that also decides which optional clients to serve.

    Parameters are :class:`hqts.search.fleet_engine.FleetEngine`'s; ``instance`` has a fleet
    and visits. ``initial`` may leave optional clients out: they stay out unless a move
    finds them worth their prize.
    """

    def __init__(
        self,
        instance: Instance,
        params: TabuParams,
        rng: np.random.Generator,
        initial: Sequence[Sequence[int]] | None = None,
        layout: FleetLayout | None = None,
    ) -> None:
        layout = layout or fleet_layout(instance)
        self.va = visit_arrays(instance, layout)
        first = layout.first
        clients = np.arange(first, layout.problem.cost.shape[0])
        self._req = clients[self.va.required[first:]]
        self._opt = clients[~self.va.required[first:] & (self.va.gid[first:] < 0)]
        self.optional_moves = 0
        self._chunks = 0
        super().__init__(instance, params, rng, initial, layout)

    # --- state and objective -------------------------------------------------------------

    def _refresh_all(self, st: SearchState) -> None:
        st.route_of[:] = -1  # a copied state's route_of may name clients it left out
        super()._refresh_all(st)

    def uncollected(self, st: SearchState | None = None) -> float:
        """The prizes of the clients ``st`` leaves out, in the engine's cost units."""
        st = st or self.state
        lay = self.layout
        served = np.flatnonzero(st.route_of[lay.first :] >= 0) + lay.first
        visits = self.instance.visits
        assert visits is not None
        nodes = lay.base[served]
        return visits.uncollected(nodes.tolist(), self.instance.num_depots) / lay.cost_unit

    def rules_hold(self, st: SearchState | None = None) -> bool:
        """Every required client served, each group's count within its rule."""
        st = st or self.state
        if (st.route_of[self._req] < 0).any():
            return False
        va = self.va
        if not len(va.greq):
            return True
        on = np.flatnonzero((st.route_of >= 0) & (va.gid >= 0))
        counts = np.bincount(va.gid[on], minlength=len(va.greq))
        return bool((counts <= 1).all() and (counts[va.greq] == 1).all())

    def _evaluate(self, st: SearchState | None = None) -> tuple[float, bool]:
        st = st or self.state
        cost, ex, tw, _ = fleet_totals(st.arrays(), self.fleet)
        ok = ex <= FEASIBILITY_TOL and tw <= FEASIBILITY_TOL and self.rules_hold(st)
        return cost + self.uncollected(st), ok

    # --- construction and the optional moves --------------------------------------------

    def _start(self, initial: Sequence[Sequence[int]] | None) -> None:
        st = self.state
        self._place_initial(initial)
        if initial is None:
            # Every optional client in where it fits (a route of optional clients only pays
            # as a whole, which no insertion into an empty solution sees); the walk's sweeps
            # trim what does not pay as its routes improve. Trimming at once, before the
            # routes are any good, left C2_10_1 at 26,301 after the construction and 17,459
            # after 40 s; this start gives 16,603 (BKS 16,581).
            order = np.array(self._construction_order([int(c) for c in self._opt]), np.int64)
            insert_feasible(self.problem, st.arrays(), self.fleet, order, self._group, self._rank)
        va = self.va
        group_pass(self.problem, st.arrays(), self.fleet, va.prize, va.gptr, va.gmem, va.greq,
                   INSERT_WEIGHT, INSERT_WEIGHT, self._group, self._rank)  # fmt: skip
        self._penalized([int(c) for c in self._req])

    def _penalized(self, nodes: list[int]) -> None:
        """Cheapest (penalized) insertion of the left-out ``nodes``, farthest first."""
        st = self.state
        todo = [c for c in nodes if st.route_of[c] < 0]
        if todo:
            order = np.array(self._construction_order(todo), dtype=np.int64)
            insert_all(self.problem, st.arrays(), self.fleet, order,
                       INSERT_WEIGHT, INSERT_WEIGHT, self._group, self._rank)  # fmt: skip

    def _sweep(self, w_ex: float, w_tw: float, sweeps: int) -> int:
        """The optional moves (and route drops) on the state; how many changes."""
        va, sol = self.va, self.state.arrays()
        order = self.rng.permutation(self._opt).astype(np.int64)
        moved = optional_pass(self.problem, sol, self.fleet, order, va.prize, va.required,
                              va.gid, va.gptr, va.gmem, va.greq, self.nbrs, w_ex, w_tw,
                              self._group, self._rank, sweeps)  # fmt: skip
        moved += drop_routes(self.problem, sol, self.fleet, va.prize, va.required, va.gid,
                             w_ex, w_tw)  # fmt: skip
        self.optional_moves += moved
        return int(moved)

    def _recreate(self, sweeps: int) -> None:
        """Serve the required clients left out, then let the optional moves decide."""
        self._penalized([int(c) for c in self._req])
        self._sweep(INSERT_WEIGHT, INSERT_WEIGHT, sweeps)
        self._cached = False

    def _ruin_recreate(self) -> None:
        st, lay = self.state, self.layout
        out = np.flatnonzero(st.route_of[lay.first :] < 0) + lay.first
        out = out[~self.va.required[out] & (self.va.gid[out] < 0)]
        if self.restarts % 3 == 2 and len(out):
            # Grow: a left-out client and its left-out neighbours in, then trimmed.
            seed = int(self.rng.choice(out))
            near = [int(v) for v in self.nbrs[seed] if st.route_of[v] < 0]
            size = int(max(5, self.params.ruin))
            self._penalized([seed, *near[: size - 1]])
            self._recreate(RESTART_SWEEPS)
            return
        used = [s for s in range(len(st.rlen)) if st.rlen[s] > 0]
        if self.restarts % 4 == 0 and len(used) > 1:
            used.sort(key=lambda s: (st.rlen[s], s))
            victim = used[int(self.rng.integers(min(3, len(used))))]
            removed = st.routes[victim, 1 : st.rlen[victim] + 1].copy()
        else:
            on = np.flatnonzero(st.route_of[lay.first :] >= 0) + lay.first
            if not len(on):
                self._recreate(RESTART_SWEEPS)
                return
            seed = int(self.rng.choice(on))
            size = int(max(5, self.params.ruin))
            near = [int(v) for v in self.nbrs[seed] if st.route_of[v] >= 0][: size - 1]
            removed = np.array([seed, *near], dtype=np.int64)
        remove_clients(self.problem, st.arrays(), self.fleet, removed)
        self._recreate(RESTART_SWEEPS)

    def restart(self) -> None:
        super().restart()
        self._offer_state()

    # --- the search -------------------------------------------------------------------

    def run(self, iterations: int) -> int:
        """:meth:`FleetEngine.run`, with a sweep of the optional moves after each chunk.

        The kernel sees a fixed served set, so its record is passed in its frame: the
        best (and the walk's best) total minus the state's uncollected prizes.
        """
        total, self._pending = self._pending, 0
        done = 0
        while done < iterations:
            n_it = iterations - done
            schedule = Schedule(
                self.iteration + 1, n_it, self._tenures(self.iteration, n_it),
                self.last_improvement, self.restart_after, self._cached,
                INTRA_MOVES if self.params.string_moves else BASIC_PAIR_MOVES,
                self.params.intra_descent, self.params.split_moves,
            )  # fmt: skip
            off = self.uncollected()
            self._best_cost[0] -= off
            self._walk_cost[0] -= off
            record = Record(self.best.routes, self.best.rlen, self._best_cost,
                            self.walk.routes, self.walk.rlen, self._walk_cost)  # fmt: skip
            try:
                improvements, steps, last = tabu_iterations(
                    self.problem, self.nbrs, self.state.arrays(), record, self.memory,
                    self.moves, self.penalties, schedule, self.fleet,
                )  # fmt: skip
            finally:
                self._best_cost[0] += off
                self._walk_cost[0] += off
            self._cached = True
            done += steps
            self.iteration += steps
            self.last_improvement = last
            if improvements:
                total += improvements
                self._refresh_all(self.best)
            w = self.penalties.weights
            self._chunks += 1
            if self._chunks % SWEEP_EVERY == 0 and self._sweep(float(w[0]), float(w[1]), 1):
                self._cached = False
                self._offer_state()
            if self.iteration - self.last_improvement >= self.restart_after:
                self.restart()
            total += self._pending
            self._pending = 0
        return total
