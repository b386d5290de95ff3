"""The assignment-phase tabu search on a real fleet (paper §IV; issue 28).

:class:`FleetEngine` runs the compiled tabu iterations of :mod:`hqts.search.kernels` with a
:class:`hqts.search.vehicles.FleetArrays` record, so that every move is judged against the
vehicle of each route it changes, in O(1) from segment data. It implements the pipeline's
:class:`hqts.search.protocol.SearchEngine`, with *vehicles* where the homogeneous engine has
route slots: ``best_slots()`` gives ``(vehicle, customers)``.

Around the kernel:

- the start is the cheapest insertion of every client over all vehicles
  (:func:`hqts.search.fleet_moves.insert_all`), or the user's vehicle-aligned routes;
- a restart goes back to the best (or the walk's best, record-to-record as
  :class:`hqts.search.tabu.TabuEngine`), puts whole routes on free vehicles of other types
  where that is cheaper (:func:`hqts.search.fleet_moves.reassign_vehicles`), and ruins and
  recreates: a client and its nearest neighbours, or a whole short route, reinserted over
  all vehicles; with several types it also exchanges the vehicles of two routes when that
  is cheaper (:func:`hqts.search.fleet_moves.swap_vehicles`).

Distances, times, loads and costs inside the engine are scaled to the sizes of today's
benchmarks (:func:`hqts.search.fleet_layout._units`), so that the adaptive penalty weights
(bounded to ``[1e-2, 1e4]``) meet the scale they were tuned on;
:attr:`FleetEngine.best_distance` is in the instance's units.

Route elimination, SWAP* and the crossover of :class:`hqts.search.multistart.MultiStart`
work on today's problem only; the fleet engine is one trajectory.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from hqts.base.tolerances import FEASIBILITY_TOL
from hqts.model.instance import Instance
from hqts.model.segments import NFIELDS
from hqts.search.fleet_layout import FleetLayout, fleet_layout
from hqts.search.fleet_moves import (
    insert_all,
    merge_routes,
    reassign_vehicles,
    remove_clients,
    swap_vehicles,
)
from hqts.search.kernels import (
    BASIC_PAIR_MOVES,
    INTRA_MOVES,
    Record,
    Schedule,
    _update,
    tabu_iterations,
    update_route,
)
from hqts.search.state import SearchState, _related
from hqts.search.tabu import TabuParams, TenureDraws, search_memories
from hqts.search.vehicles import FleetArrays, fleet_totals

#: Weight of a unit of excess load or time in the construction and the recreate step, in
#: distance units: feasibility first.
INSERT_WEIGHT = 100.0
#: Exchange the vehicles of two routes at restarts (:func:`swap_vehicles`).
SWAP_VEHICLES = True
#: Pairs of routes a restart tries to join on one free vehicle
#: (:func:`hqts.search.fleet_moves.merge_routes`); 0 turns it off.
MERGE_PAIRS = 20000


def type_ranks(layout: FleetLayout, fleet: FleetArrays) -> tuple[np.ndarray, np.ndarray]:
    """Each type's start terminal, and its estimated cost per unit of capacity.

    The estimate is ``(fixed + unit * 2 * mean distance from the start to the clients) /
    capacity``: what a full route of that type costs per unit it carries, the quantity a
    fleet-size-and-mix answer trades off.
    """
    T = len(fleet.empty)
    group = np.zeros(T, dtype=np.int64)
    rank = np.zeros(T)
    cost, first = layout.problem.cost, layout.first
    for s in range(layout.slots):
        t = int(fleet.klass[s])
        group[t] = layout.start[s]
        reach = 2.0 * float(cost[layout.start[s], first:].mean())
        rank[t] = (fleet.fixed[s] + fleet.unit[s] * reach) / max(fleet.cap[s], 1e-9)
    return group, rank


def _state(layout: FleetLayout) -> SearchState:
    s, w = layout.slots, layout.width
    n1 = layout.problem.cost.shape[0]
    routes = np.zeros((s, w), dtype=np.int64)
    routes[:, 0] = layout.start
    routes[:, 1] = layout.end
    return SearchState(
        routes, np.zeros(s, dtype=np.int64), np.full(n1, -1, dtype=np.int64),
        np.zeros(n1, dtype=np.int64), np.zeros((s, w, NFIELDS)), np.zeros((s, w, NFIELDS)),
    )  # fmt: skip


class FleetEngine:
    """Tabu search over the vehicles of a fleet instance.

    Parameters
    ----------
    instance
        With a :class:`~hqts.model.fleet.Fleet`.
    params
        :class:`hqts.search.tabu.TabuParams` (neighbours, tenure, restarts, acceptance,
        ruin size and the move set are used).
    rng
        The run's seeded generator.
    initial
        Vehicle-aligned routes (``initial[k]``: instance clients of vehicle ``k``), or
        ``None`` for the construction. Clients missing from it are inserted.
    """

    def __init__(
        self,
        instance: Instance,
        params: TabuParams,
        rng: np.random.Generator,
        initial: Sequence[Sequence[int]] | None = None,
        layout: FleetLayout | None = None,
    ) -> None:
        self.instance = instance
        self.params = params
        self.rng = rng
        self.layout = layout or fleet_layout(instance)
        lay = self.layout
        self.problem = lay.problem
        self.fleet = lay.arrays
        self.scale = lay.cost_unit
        n1 = self.problem.cost.shape[0]
        n = n1 - lay.first
        k = max(0, min(params.neighbours, n - 1))
        self.nbrs = _related(self.problem, k, lay.first) if k else np.zeros((n1, 0), np.int64)
        self.state = _state(lay)
        self._vslot = {int(v): s for s, v in enumerate(lay.vehicle)}
        self._group, self._rank = type_ranks(lay, self.fleet)
        self._start(initial)
        self.best = self.state.copy()
        cost, feasible = self._evaluate()
        self._best_cost = np.array([cost if feasible else math.inf])
        self._walk_cost = self._best_cost.copy()
        self.walk = self.state.copy()
        slots = lay.slots
        self.memory, self.moves, self.penalties = search_memories(
            params, n1, slots, self.nbrs.shape[1] + len(self.fleet.empty), n
        )
        self.tenure = params.tenure or max(5.0, 7.5 * math.log10(max(n, 2)))
        self.restart_after = params.restart_after or 400
        self.iteration = 0
        self.last_improvement = 0
        self.restarts = 0
        self._pending = 0
        self._tenures = TenureDraws(self.tenure, rng)
        self._cached = False

    # --- state ------------------------------------------------------------------------

    def _refresh_all(self, st: SearchState) -> None:
        """Rebuild ``st``'s segment data; the open suffixes (one table, shared) only for the
        state the kernel searches."""
        sol = st.arrays()
        for r in range(len(st.rlen)):
            if st is self.state:
                _update(self.problem, sol, r, self.fleet)
            else:
                update_route(self.problem, sol, r)

    def _place_initial(self, initial: Sequence[Sequence[int]] | None) -> set[int]:
        """Put the user's routes into their vehicles' slots; the instance clients placed."""
        st, lay = self.state, self.layout
        placed: set[int] = set()
        for vehicle, route in enumerate(initial or ()):
            s = self._vslot.get(vehicle)
            if s is None or not len(route):
                continue
            nodes = [lay.to_search(c) for c in route if int(c) not in placed]
            placed.update(int(c) for c in route)
            st.routes[s, 1 : len(nodes) + 1] = nodes
            st.routes[s, len(nodes) + 1] = lay.end[s]
            st.rlen[s] = len(nodes)
        self._refresh_all(st)
        return placed

    def _start(self, initial: Sequence[Sequence[int]] | None) -> None:
        lay = self.layout
        placed = self._place_initial(initial)
        rest = [c for c in range(lay.first, self.problem.cost.shape[0])
                if lay.to_instance(c) not in placed]  # fmt: skip
        if rest:
            self._insert(np.array(self._construction_order(rest), dtype=np.int64))

    def _construction_order(self, nodes: list[int]) -> list[int]:
        """Farthest from every start terminal first (the classic insertion order)."""
        starts = np.unique(self.layout.start)
        far = self.problem.cost[np.ix_(starts, np.asarray(nodes, dtype=np.int64))].min(axis=0)
        return [nodes[i] for i in np.argsort(-far, kind="stable")]

    def _insert(self, order: np.ndarray) -> None:
        missed = insert_all(self.problem, self.state.arrays(), self.fleet, order,
                            INSERT_WEIGHT, INSERT_WEIGHT, self._group, self._rank)  # fmt: skip
        if missed:  # validation makes every client servable: a bug, not the user's input
            raise RuntimeError(f"{missed} clients found no vehicle in the fleet search")

    def _evaluate(self, st: SearchState | None = None) -> tuple[float, bool]:
        """(cost in the engine's units, feasible) of ``st`` (default: the state)."""
        st = st or self.state
        cost, ex, tw, _ = fleet_totals(st.arrays(), self.fleet)
        unserved = int((st.route_of[self.layout.first :] < 0).sum())
        return cost, ex <= FEASIBILITY_TOL and tw <= FEASIBILITY_TOL and unserved == 0

    # --- what the pipeline uses (hqts.search.protocol.SearchEngine) ---------------------

    @property
    def best_distance(self) -> float:
        """Cost of the best feasible solution in the instance's units (``inf``: none yet)."""
        return float(self._best_cost[0]) * self.scale

    def _routes_of(self, st: SearchState) -> list[tuple[int, tuple[int, ...]]]:
        lay = self.layout
        out = []
        for s in range(len(st.rlen)):
            if st.rlen[s]:
                nodes = st.routes[s, 1 : st.rlen[s] + 1]
                out.append((int(lay.vehicle[s]), tuple(lay.to_instance(c) for c in nodes)))
        return out

    def best_slots(self) -> list[tuple[int, tuple[int, ...]]]:
        """``(vehicle, clients)`` of every route of the best solution."""
        return self._routes_of(self.best)

    @property
    def best_routes(self) -> list[tuple[int, ...]]:
        return [r for _, r in self.best_slots()]

    def best_vehicles(self) -> list[int]:
        """The vehicle of each of :attr:`best_routes`."""
        return [v for v, _ in self.best_slots()]

    def current_routes(self) -> list[tuple[int, ...]]:
        return [r for _, r in self._routes_of(self.state)]

    def current_slots(self) -> list[tuple[int, tuple[int, ...]]]:
        return self._routes_of(self.state)

    @property
    def trajectories(self) -> int:
        return 1

    @property
    def swap_star_moves(self) -> int:
        return 0

    @property
    def crossovers(self) -> int:
        return 0

    def replace_best_route(self, slot: int, customers: tuple[int, ...]) -> None:
        """Put another order of vehicle ``slot``'s clients into the best solution."""
        s = self._vslot[slot]
        lay, st = self.layout, self.best
        nodes = [lay.to_search(c) for c in customers]
        st.routes[s, 1 : len(nodes) + 1] = nodes
        st.routes[s, len(nodes) + 1] = lay.end[s]
        st.rlen[s] = len(nodes)
        self._refresh_all(st)
        self._best_cost[0] = self._evaluate(st)[0]

    # --- the search -------------------------------------------------------------------

    def run(self, iterations: int) -> int:
        """Run ``iterations`` tabu iterations with restarts; return how many improved."""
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
            record = Record(self.best.routes, self.best.rlen, self._best_cost,
                            self.walk.routes, self.walk.rlen, self._walk_cost)  # fmt: skip
            improvements, steps, last = tabu_iterations(
                self.problem, self.nbrs, self.state.arrays(), record, self.memory,
                self.moves, self.penalties, schedule, self.fleet,
            )  # fmt: skip
            self._cached = True
            done += steps
            self.iteration += steps
            self.last_improvement = last
            if improvements:
                total += improvements
                self._refresh_all(self.best)
            if self.iteration - self.last_improvement >= self.restart_after:
                self.restart()
                total += self._pending
                self._pending = 0
        return total

    def restart(self) -> None:
        """Back to the best (or the walk), other vehicles for whole routes, ruin and recreate."""
        best, walk = float(self._best_cost[0]), float(self._walk_cost[0])
        if math.isfinite(walk) and best < walk <= best * (1 + self.params.accept):
            self.state = self.walk.copy()
        elif math.isfinite(best):
            self.state = self.best.copy()
        self._refresh_all(self.state)
        self._walk_cost[0] = math.inf
        self.penalties.weights[:] = 1.0
        self.restarts += 1
        sol = self.state.arrays()
        moved = reassign_vehicles(self.problem, sol, self.fleet, INSERT_WEIGHT, INSERT_WEIGHT)
        if MERGE_PAIRS and len(self.fleet.empty) > 1 and self.fleet.qx.shape[1] == 0:
            moved += merge_routes(self.problem, sol, self.fleet, INSERT_WEIGHT, INSERT_WEIGHT,
                                  MERGE_PAIRS)  # fmt: skip
        if SWAP_VEHICLES and len(self.fleet.empty) > 1:
            moved += swap_vehicles(self.problem, sol, self.fleet, INSERT_WEIGHT, INSERT_WEIGHT)
        if moved:
            self._offer_state()
        self._ruin_recreate()
        self._cached = False
        self.last_improvement = self.iteration

    def _ruin_recreate(self) -> None:
        st, lay = self.state, self.layout
        first, n1 = lay.first, self.problem.cost.shape[0]
        used = [s for s in range(len(st.rlen)) if st.rlen[s] > 0]
        if self.restarts % 4 == 0 and len(used) > 1:
            used.sort(key=lambda s: (st.rlen[s], s))
            victim = used[int(self.rng.integers(min(3, len(used))))]
            removed = st.routes[victim, 1 : st.rlen[victim] + 1].copy()
        else:
            size = int(min(max(5, self.params.ruin), n1 - first))
            seed = int(self.rng.integers(first, n1))
            near = self.nbrs[seed, : max(0, size - 1)]
            removed = np.concatenate([[seed], near]).astype(np.int64)
        remove_clients(self.problem, st.arrays(), self.fleet, removed)
        self._insert(self.rng.permutation(removed))

    def _offer_state(self) -> None:
        cost, feasible = self._evaluate()
        if feasible and cost < self._best_cost[0] - FEASIBILITY_TOL:
            self.best = self.state.copy()
            self._best_cost[0] = cost
            self._pending += 1
