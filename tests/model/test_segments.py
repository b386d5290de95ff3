"""The constant-time segment algebra must agree with the independent checker."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from hqts.check.evaluation import evaluate_route
from hqts.model.instance import Instance
from hqts.model.segments import segment_of_route


def _instance(seed: int, n: int) -> Instance:
    rng = np.random.default_rng(seed)
    ready = rng.integers(0, 150, n + 1).astype(float)
    width = rng.integers(5, 80, n + 1)
    ready[0] = 0
    due = ready + width
    due[0] = 400
    return Instance(
        name="rand",
        coords=rng.integers(0, 50, (n + 1, 2)),
        demand=np.r_[0, rng.integers(1, 10, n)],
        ready=ready,
        due=due,
        service=np.r_[0, rng.integers(0, 10, n)],
        capacity=30,
        num_vehicles=n,
    )


@settings(max_examples=150, deadline=None)
@given(seed=st.integers(0, 10_000), n=st.integers(1, 9), data=st.data())
def test_segment_matches_checker(seed: int, n: int, data: st.DataObject) -> None:
    inst = _instance(seed, n)
    route = data.draw(st.permutations(list(range(1, n + 1))))
    seg = segment_of_route(inst, route)
    rep = evaluate_route(inst, route)
    assert abs(seg[4] - rep.distance) < 1e-9
    assert seg[5] == rep.load
    # Time warp is zero exactly when no stop starts late.
    assert (seg[1] <= 1e-7) == rep.time_feasible
