"""``solve --workers N``: repeatable by seed, N and budget; worker 0 is the single process."""

from __future__ import annotations

import math
import threading
import time

import pytest

from hqts.check.evaluation import check_solution
from hqts.model.instance import Instance
from hqts.pipeline import crews, solver, workers
from hqts.pipeline.search_worker import SearchWorker
from hqts.pipeline.stop import MaxIterations, MaxRuntime, MultipleCriteria, NoImprovement
from hqts.routing.classical import ClassicalRouter
from hqts.search.tabu import TabuParams


@pytest.mark.slow
def test_same_seed_and_budget_give_the_same_routes(gen100: Instance) -> None:
    budget = workers.EXCHANGE_EVERY + 500  # one exchange, then half an epoch
    a = workers.solve(gen100, MaxIterations(budget), seed=5, workers=2)
    b = workers.solve(gen100, MaxIterations(budget), seed=5, workers=2)
    assert a.routes == b.routes and a.distance == b.distance
    assert a.parallel is not None and a.parallel.exchanges == 1 and not a.parallel.lost
    assert a.parallel.iterations == [budget, budget] and a.iterations == 2 * budget
    assert a.feasible and check_solution(gen100, a.routes).cost == pytest.approx(a.distance)
    # The best of the two workers, as each reported it.
    assert a.distance == pytest.approx(min(a.parallel.best_distances))


def test_worker_zero_without_elites_is_the_single_process_run(gen100: Instance) -> None:
    single = solver.solve(gen100, MaxIterations(1500), seed=7)
    start = solver._start_routes(gen100, None)
    worker = SearchWorker(gen100, start, 7, 0, TabuParams(), ClassicalRouter())
    for until in (600, 1200, 1500):  # epochs cut anywhere on the routing period
        report = worker.epoch(until, math.inf)
    assert report.iteration == 1500
    assert sorted(report.routes) == sorted(single.routes)
    assert report.best_distance == pytest.approx(single.distance)


def test_one_worker_is_solver_solve(demo: Instance, monkeypatch: pytest.MonkeyPatch) -> None:
    calls: list[int] = []
    real = solver.solve

    def spy(*args: object, **kwargs: object) -> object:
        calls.append(1)
        return real(*args, **kwargs)  # type: ignore[arg-type]

    monkeypatch.setattr(solver, "solve", spy)
    res = workers.solve(demo, MaxIterations(200), seed=1, workers=1)
    assert calls == [1] and res.parallel is None


def test_what_it_does_not_support_is_refused(demo: Instance) -> None:
    assert workers.unsupported(demo, None, MaxIterations(5), 2) is None
    assert "NoImprovement" in str(workers.unsupported(demo, None, NoImprovement(5), 2))
    both = MultipleCriteria([MaxRuntime(1), NoImprovement(5)])
    assert "NoImprovement" in str(workers.unsupported(demo, None, both, 2))
    assert "classical" in str(workers.unsupported(demo, _OtherRouter(), MaxIterations(5), 2))
    with pytest.raises(ValueError, match="NoImprovement"):
        workers.solve(demo, NoImprovement(5), workers=2)


def test_optional_visits_are_refused_not_searched_in_one_process_silently() -> None:
    from hqts.pipeline.solver_visits import tiny_visits_instance

    inst = tiny_visits_instance()
    assert "optional visits" in str(workers.unsupported(inst, None, MaxIterations(5), 2))
    with pytest.raises(ValueError, match="optional visits"):
        workers.solve(inst, MaxIterations(5), workers=2)


class _OtherRouter(ClassicalRouter):
    name: str = "other"


@pytest.mark.slow
def test_time_limit_ends_on_time_with_a_checked_answer(gen100: Instance) -> None:
    t0 = time.perf_counter()
    res = workers.solve(gen100, MaxRuntime(8.0), seed=2, workers=2)
    took = time.perf_counter() - t0
    assert took < 8.0 + 2.5, took  # the children's start-up is inside the limit
    assert res.feasible and res.iterations > 0
    assert check_solution(gen100, res.routes).feasible
    assert res.history and res.history[-1][2] == pytest.approx(res.distance)


@pytest.mark.slow
def test_a_killed_child_is_reported_lost_and_the_run_ends_on_time(
    gen100: Instance, monkeypatch: pytest.MonkeyPatch
) -> None:
    made: list[crews.ProcessCrew] = []
    real_init = crews.ProcessCrew.__init__

    def init(self: crews.ProcessCrew, *args: object) -> None:
        real_init(self, *args)  # type: ignore[arg-type]
        made.append(self)

    monkeypatch.setattr(crews.ProcessCrew, "__init__", init)

    def kill_one() -> None:
        while not made:
            time.sleep(0.05)
        time.sleep(6.0)
        made[0]._procs[1].kill()

    killer = threading.Thread(target=kill_one, daemon=True)
    killer.start()
    t0 = time.perf_counter()
    res = workers.solve(gen100, MaxRuntime(12.0), seed=2, workers=2)
    assert time.perf_counter() - t0 < 12.0 + 2.5
    assert res.parallel is not None and list(res.parallel.lost) == [1]
    assert "exit code" in res.parallel.lost[1]
    assert res.feasible and check_solution(gen100, res.routes).feasible
    assert not made[0]._procs[0].is_alive()  # the survivor was ended too
