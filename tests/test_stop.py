import time

import pytest

from hqts.stop import MaxIterations, MaxRuntime, MultipleCriteria, NoImprovement, iteration_budget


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
