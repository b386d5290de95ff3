import time

import pytest

from hqts.pipeline.stop import (
    MaxIterations,
    MaxRuntime,
    MultipleCriteria,
    NoImprovement,
    iteration_budget,
)


def test_max_iterations_counts_calls() -> None:
    s = MaxIterations(3)
    s.start()
    assert [s(1.0) for _ in range(4)] == [False, False, False, True]
    s.start()
    assert s.iterations_left() == 3
    assert iteration_budget(s, 100) == 3 and iteration_budget(s, 2) == 2


def test_no_improvement_resets_on_better_cost() -> None:
    s = NoImprovement(2)
    s.start()
    assert not s(10.0) and not s(10.0) and not s(10.0)
    assert s(10.0)
    s.start()
    assert not s(10.0) and not s(10.0) and not s(9.0) and not s(9.0) and not s(9.0)


def test_max_runtime_and_multiple() -> None:
    s = MaxRuntime(0.05)
    m = MultipleCriteria([s, MaxIterations(10**9)])
    m.start()
    assert not m(1.0)
    time.sleep(0.06)
    assert m(1.0) and m.remaining_s() == 0.0
    with pytest.raises(ValueError):
        MaxRuntime(-1)


class StopAfter250:
    """A criterion of a user's own: stops after 250 calls, and says so in advance."""

    def __init__(self) -> None:
        self.calls = 0

    def start(self) -> None:
        self.calls = 0

    def __call__(self, best_cost: float) -> bool:
        self.calls += 1
        return self.calls > 250

    def remaining_s(self) -> float:
        return float("inf")

    def iterations_left(self) -> int | None:
        return max(0, 250 - self.calls)


def test_a_users_own_criterion_stops_at_its_iteration_like_max_iterations() -> None:
    from hqts.io import read_instance
    from hqts.model.generator import demo_instance_path
    from hqts.pipeline.solver import solve

    inst = read_instance(demo_instance_path())
    own = solve(inst, StopAfter250(), seed=3)
    builtin = solve(inst, MaxIterations(250), seed=3)
    # Before iterations_left(), a criterion hqts did not know got chunks of 100 and ran to 300.
    assert own.iterations == builtin.iterations == 250
    assert own.routes == builtin.routes


def test_multiple_criteria_take_the_tightest_iteration_bound() -> None:
    m = MultipleCriteria([MaxRuntime(100.0), MaxIterations(7), NoImprovement(3)])
    m.start()
    assert m.iterations_left() == 4  # NoImprovement(3): 3 - 0 + 1
    assert MultipleCriteria([MaxRuntime(1.0)]).iterations_left() is None
