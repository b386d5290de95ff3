"""The tabu engine on its own: moves keep the solution whole, restarts dissolve routes."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from hqts.check.evaluation import check_solution
from hqts.io import read_instance
from hqts.model.instance import Instance
from hqts.search.construction import clarke_wright
from hqts.search.kernels import INTRA_MOVES, OR_OPT3, SPLIT, SWAP21, apply_move
from hqts.search.state import granular_neighbours
from hqts.search.tabu import TabuEngine, TabuParams
from tests.search._moves import inter_move, intra_move


def _all_once(inst: Instance, routes: list[tuple[int, ...]]) -> bool:
    return sorted(c for r in routes for c in r) == list(range(1, inst.num_customers + 1))


def _assert_whole_and_exact(inst: Instance, eng: TabuEngine) -> None:
    """Every customer once, and segment totals that agree with the independent checker."""
    routes = [r for r in eng.state.route_list() if r]
    assert _all_once(inst, routes)
    dist, _, _ = eng.state.totals(inst.capacity)
    assert abs(dist - check_solution(inst, routes).distance) < 1e-6


def test_iterations_keep_every_customer_once_and_state_consistent(tiny_instance: Instance) -> None:
    eng = TabuEngine(
        tiny_instance, list(clarke_wright(tiny_instance)), TabuParams(), np.random.default_rng(0),
        tiny_instance.num_vehicles,
    )  # fmt: skip
    for _ in range(20):
        eng.run(7)
        _assert_whole_and_exact(tiny_instance, eng)
    assert check_solution(tiny_instance, eng.best_routes).feasible


def test_dissolving_a_route_removes_it_and_keeps_customers(small: Instance) -> None:
    routes = list(clarke_wright(small))
    eng = TabuEngine(small, routes, TabuParams(), np.random.default_rng(1), 25)
    before = int((eng.state.rlen > 0).sum())
    eng._dissolve_route()
    after = [r for r in eng.state.route_list() if r]
    assert len(after) == before - 1
    assert _all_once(small, after)


def test_granular_neighbours_are_customers_and_never_self(small: Instance) -> None:
    nb = granular_neighbours(small, 10)
    assert nb.shape == (small.num_nodes, 10)
    for u in range(1, small.num_nodes):
        assert u not in nb[u] and 0 not in nb[u]


def test_a_run_does_not_depend_on_how_it_is_chunked(small: Instance) -> None:
    # Restarts every 120 iterations without a new best, so that the 900 iterations cross
    # several of them; before, restarts and tenure draws moved with the chunk boundaries.
    params = TabuParams(restart_after=120)
    routes = list(clarke_wright(small))
    whole = TabuEngine(small, routes, params, np.random.default_rng(4), 25)
    whole.run(900)
    parts = TabuEngine(small, routes, params, np.random.default_rng(4), 25)
    for n in (1, 7, 100, 333, 13, 446):
        parts.run(n)
        # A restart is never left pending at the end of a chunk.
        assert parts.iteration - parts.last_improvement < parts.restart_after
    assert whole.restarts >= 3
    assert parts.iteration == whole.iteration == 900
    assert parts.restarts == whole.restarts
    assert parts.state.route_list() == whole.state.route_list()
    assert parts.best.route_list() == whole.best.route_list()
    assert parts.best_distance == whole.best_distance
    assert np.array_equal(parts.penalties.weights, whole.penalties.weights)


def test_inter_route_moves_are_evaluated_exactly(hundred: Instance) -> None:
    r101 = hundred
    # One iteration from the savings start evaluates every move. The cached deltas of the
    # inter-route moves (relocate after/before, swap, 2-opt*, or-opt) must match the new
    # routes computed from scratch; only the two routes the move changed are left out.
    from hqts.check.evaluation import route_distance
    from hqts.model.segments import segment_of_route

    start_routes = list(clarke_wright(r101))
    eng = TabuEngine(
        r101, start_routes, TabuParams(), np.random.default_rng(0), len(start_routes) + 1
    )
    start = eng.state.copy()
    eng.run(1)
    after = eng.state.route_list()
    changed = {r for r, seq in enumerate(start.route_list()) if after[r] != seq}

    def cost(routes: tuple[list[int], ...]) -> tuple[float, float, float]:
        return (
            sum(route_distance(r101, r) for r in routes if r),
            sum(max(0.0, float(r101.demand[r].sum()) - r101.capacity) for r in routes if r),
            sum(segment_of_route(r101, r)[1] for r in routes if r),
        )

    checked = 0
    for u in range(1, r101.num_nodes):
        for kk, v in enumerate(eng.nbrs[u]):
            a, b = int(start.route_of[u]), int(start.route_of[v])
            if a == b or a in changed or b in changed:
                continue
            i, j = int(start.pos_of[u]) - 1, int(start.pos_of[v]) - 1
            ra = [int(c) for c in start.routes[a, 1 : start.rlen[a] + 1]]
            rb = [int(c) for c in start.routes[b, 1 : start.rlen[b] + 1]]
            for mtype in range(INTRA_MOVES):
                moved = inter_move(mtype, ra, i + 1, rb, j + 1)
                assert bool(eng.moves.valid[u, kk, mtype]) == (moved is not None)
                if moved is None:
                    continue
                new = cost(moved)
                old = cost((ra, rb))
                cached = (eng.moves.distance, eng.moves.excess, eng.moves.warp)
                for field in range(3):
                    assert abs(cached[field][u, kk, mtype] - (new[field] - old[field])) < 1e-6
                checked += 1
    assert checked > 1000
    # Applying the moves keeps the solution whole and its segment data exact.
    eng.run(1500)
    _assert_whole_and_exact(r101, eng)
    assert check_solution(r101, eng.best_routes).feasible


def test_applied_string_moves_give_the_routes_of_their_definition(hundred: Instance) -> None:
    # Every valid or-opt-3 and swap-2-1 of the savings start, applied on a copy of the
    # state, must give the routes written from the moves' definitions, with exact segments.
    start_routes = list(clarke_wright(hundred))
    eng = TabuEngine(hundred, start_routes, TabuParams(), np.random.default_rng(0),
                     len(start_routes) + 1)  # fmt: skip
    eng.run(1)  # fills the move cache of the state after one move
    base = eng.state.copy()
    applied = {OR_OPT3: 0, SWAP21: 0}
    intra = 0
    for u in range(1, hundred.num_nodes):
        for kk, v in enumerate(eng.nbrs[u]):
            for mtype in (OR_OPT3, SWAP21):
                if not eng.moves.valid[u, kk, mtype]:
                    continue
                a, b = int(base.route_of[u]), int(base.route_of[v])
                i, j = int(base.pos_of[u]), int(base.pos_of[v])
                ra = [int(c) for c in base.routes[a, 1 : base.rlen[a] + 1]]
                rb = [int(c) for c in base.routes[b, 1 : base.rlen[b] + 1]]
                st = base.copy()
                scratch = np.empty(st.routes.shape[1], dtype=np.int64)
                apply_move(eng.problem, st.arrays(), eng.memory, mtype, u, int(v), 1, 3, scratch)
                got = st.route_list()
                if a == b:
                    assert list(got[a]) == intra_move(mtype, ra, i, j)
                    intra += 1
                else:
                    assert (list(got[a]), list(got[b])) == inter_move(mtype, ra, i, rb, j)
                routes = [r for r in got if r]
                assert _all_once(hundred, routes)
                dist, _, _ = st.totals(hundred.capacity)
                report = check_solution(hundred, routes)
                assert abs(dist - report.distance) < 1e-6
                applied[mtype] += 1
    assert min(applied.values()) > 100 and intra > 10, (applied, intra)


def test_an_applied_split_gives_the_two_routes_of_its_definition(hundred: Instance) -> None:
    start_routes = list(clarke_wright(hundred))
    eng = TabuEngine(hundred, start_routes, TabuParams(split_moves=True),
                     np.random.default_rng(0), len(start_routes) + 1)  # fmt: skip
    eng.run(1)
    base = eng.state.copy()
    empty = next(r for r in range(base.rlen.shape[0]) if base.rlen[r] == 0)
    applied = 0
    for u in range(1, hundred.num_nodes):
        if not eng.moves.valid[u, -1, SPLIT]:
            continue
        a, i = int(base.route_of[u]), int(base.pos_of[u])
        ra = [int(c) for c in base.routes[a, 1 : base.rlen[a] + 1]]
        st = base.copy()
        scratch = np.empty(st.routes.shape[1], dtype=np.int64)
        changed = apply_move(eng.problem, st.arrays(), eng.memory, SPLIT, u, empty, 1, 3, scratch)
        got = st.route_list()
        assert changed == (a, empty)
        assert (list(got[a]), list(got[empty])) == (ra[:i], ra[i:])
        dist, excess, warp = st.totals(hundred.capacity)
        new = np.array([dist, excess, warp]) - np.array(base.totals(hundred.capacity))
        cached = [eng.moves.distance, eng.moves.excess, eng.moves.warp]
        np.testing.assert_allclose(new, [c[u, -1, SPLIT] for c in cached], atol=1e-6)
        report = check_solution(hundred, [r for r in got if r])
        assert abs(dist - report.distance) < 1e-6
        applied += 1
    assert applied > 50, applied
    # Without the option the code is never valid; with it, a walk stays whole and exact.
    off = TabuEngine(hundred, start_routes, TabuParams(), np.random.default_rng(0),
                     len(start_routes) + 1)  # fmt: skip
    off.run(1)
    assert off.moves.valid[:, -1, :].any() and not off.moves.valid[:, :, SPLIT].any()
    eng.run(1500)
    _assert_whole_and_exact(hundred, eng)
    assert check_solution(hundred, eng.best_routes).feasible


def test_without_string_moves_their_codes_are_never_valid(hundred: Instance) -> None:
    start_routes = list(clarke_wright(hundred))
    on = TabuEngine(hundred, start_routes, TabuParams(), np.random.default_rng(0),
                    len(start_routes) + 1)  # fmt: skip
    off = TabuEngine(hundred, start_routes, TabuParams(string_moves=False),
                     np.random.default_rng(0), len(start_routes) + 1)  # fmt: skip
    on.run(1)
    off.run(1)
    assert on.moves.valid[:, :, OR_OPT3].any() and on.moves.valid[:, :, SWAP21].any()
    assert not off.moves.valid[:, :, OR_OPT3].any() and not off.moves.valid[:, :, SWAP21].any()
    assert off.moves.valid[:, :, : INTRA_MOVES - 2].any()


def _intra_steps(inst: Instance, params: TabuParams, steps: int) -> list[float]:
    """Change of the penalized objective, under the weights that chose it, of each step of
    a walk without restarts from the savings start that changed one route only."""
    start_routes = list(clarke_wright(inst))
    eng = TabuEngine(inst, start_routes, replace(params, restart_after=10**9, trajectories=1),
                     np.random.default_rng(2), len(start_routes))  # fmt: skip
    deltas = []
    for _ in range(steps):
        before = eng.state.route_list()
        alpha, beta = eng.penalties.weights  # the weights the next selection uses
        c0, e0, w0 = eng.state.totals(inst.capacity)
        eng.run(1)
        after = eng.state.route_list()
        c1, e1, w1 = eng.state.totals(inst.capacity)
        if sum(a != b for a, b in zip(after, before, strict=True)) == 1:
            deltas.append(c1 + alpha * e1 + beta * w1 - (c0 + alpha * e0 + beta * w0))
    return deltas


@pytest.mark.parametrize("name", ["gen100", "r201"])
def test_a_move_within_a_route_is_taken_only_when_it_improves(
    name: str, request: pytest.FixtureRequest
) -> None:
    # Not R101: its short routes with tight windows see no move within a route at all.
    if name == "gen100":
        inst = request.getfixturevalue("gen100")
    else:
        inst = read_instance(request.getfixturevalue("solomon_dir") / "R201.vrp")
    deltas = _intra_steps(inst, TabuParams(), 400)
    assert len(deltas) > 10
    assert max(deltas) < -1e-9
    # The earlier walk also took worsening moves within a route (and then mostly undid
    # them through other moves of the same route).
    assert max(_intra_steps(inst, TabuParams(intra_descent=False), 400)) > 0
