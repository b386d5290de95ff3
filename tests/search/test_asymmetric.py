"""The assignment phase on asymmetric data where travel time is not distance.

Every cached move delta (inter-route, intra-route, onto an empty route) is compared with the
from-scratch change computed by :func:`tests._asym.simulate`, which shares no code with the
kernels. A reversed stretch (intra-route 2-opt) costs differently in each direction here, so a
symmetric assumption anywhere in the kernels fails this test.
"""

from __future__ import annotations

import numpy as np
import pytest

from hqts.model.instance import Instance
from hqts.search.construction import clarke_wright
from hqts.search.kernels import INTRA_MOVES, NUM_MOVES, RELOCATE_EMPTY, SPLIT
from hqts.search.tabu import TabuEngine, TabuParams
from tests._asym import asymmetric_instance, objective, simulate
from tests.search._moves import Routes, inter_move, intra_move


def _totals(inst: Instance, routes: Routes) -> np.ndarray:
    sim = simulate(inst, [r for r in routes if r], whole=False)
    return np.array([objective(inst, sim), sim.excess, sim.warp])


@pytest.mark.parametrize(("objective_name", "split"), [("distance", True), ("duration", False)])
def test_every_cached_move_delta_is_the_from_scratch_change(
    objective_name: str, split: bool
) -> None:
    inst = asymmetric_instance(50, seed=5, objective=objective_name)
    assert not np.array_equal(inst.distance, inst.distance.T)
    assert not np.array_equal(inst.duration, inst.distance)
    start_routes = list(clarke_wright(inst))
    eng = TabuEngine(inst, start_routes, TabuParams(split_moves=split), np.random.default_rng(0),
                     len(start_routes) + 1)  # fmt: skip
    start = eng.state.copy()
    eng.run(1)  # evaluates every move of the start, then applies one
    after = eng.state.route_list()
    changed = {r for r, seq in enumerate(start.route_list()) if after[r] != seq}
    cached = np.stack([eng.moves.distance, eng.moves.excess, eng.moves.warp], axis=-1)
    counts = dict.fromkeys(("inter", "intra", "empty"), 0)
    for u in range(1, inst.num_nodes):
        a, i = int(start.route_of[u]), int(start.pos_of[u])
        if a in changed:
            continue
        ra = [int(c) for c in start.routes[a, 1 : start.rlen[a] + 1]]
        old = _totals(inst, (ra,))
        for kk, v in enumerate([*eng.nbrs[u], -1]):
            if v < 0:  # the move onto the empty route
                want: dict[int, Routes | None] = {RELOCATE_EMPTY: None}
                if len(ra) > 1:
                    want[RELOCATE_EMPTY] = ([c for c in ra if c != u], [u])
                if split and i < len(ra):  # the stops after u open the empty route
                    want[SPLIT] = (ra[:i], ra[i:])
                base, kind = old, "empty"
            else:
                b, j = int(start.route_of[v]), int(start.pos_of[v])
                if b in changed:
                    continue
                rb = [int(c) for c in start.routes[b, 1 : start.rlen[b] + 1]]
                if a == b:
                    want = {
                        m: (r,) if (r := intra_move(m, ra, i, j)) else None
                        for m in range(INTRA_MOVES)
                    }
                    base, kind = old, "intra"
                else:
                    want = {m: inter_move(m, ra, i, rb, j) for m in range(INTRA_MOVES)}
                    base, kind = _totals(inst, (ra, rb)), "inter"
            for mtype in range(NUM_MOVES):
                new = want.get(mtype)
                assert bool(eng.moves.valid[u, kk, mtype]) == (new is not None), (u, v, mtype)
                if new is None:
                    continue
                np.testing.assert_allclose(
                    cached[u, kk, mtype], _totals(inst, new) - base, atol=1e-6,
                    err_msg=f"{kind} move {mtype} of {u} towards {v}",
                )  # fmt: skip
                counts[kind] += 1
    assert counts["inter"] > 500 and counts["intra"] > 100 and counts["empty"] > 10, counts
    assert eng.moves.valid[:, :, SPLIT].any() == split


def test_the_search_state_totals_are_the_simulated_ones_after_many_moves() -> None:
    inst = asymmetric_instance(50, seed=6)
    start_routes = list(clarke_wright(inst))
    eng = TabuEngine(inst, start_routes, TabuParams(), np.random.default_rng(1),
                     len(start_routes) + 1)  # fmt: skip
    eng.run(2000)
    routes = [r for r in eng.state.route_list() if r]
    sim = simulate(inst, routes)
    cost, excess, warp = eng.state.totals(inst.capacity)
    assert sim.every_customer_once
    np.testing.assert_allclose([cost, excess, warp], [sim.distance, sim.excess, sim.warp],
                               atol=1e-6)  # fmt: skip
    best = simulate(inst, eng.best_routes)
    assert best.feasible
    assert abs(best.distance - eng.best_distance) < 1e-6


def test_savings_start_is_whole_and_simulates_to_its_cost() -> None:
    inst = asymmetric_instance(60, seed=7)
    routes = [list(r) for r in clarke_wright(inst)]
    sim = simulate(inst, routes)
    assert sim.every_customer_once
    # A symmetric savings formula would still give whole routes; the cost must be the
    # directed one, route by route.
    for r in routes:
        legs = zip([0, *r], [*r, 0], strict=True)
        assert sum(inst.distance[p, q] for p, q in legs) == pytest.approx(
            simulate(inst, [r], whole=False).distance
        )
