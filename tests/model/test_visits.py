"""Optional visits on the model: defaults are today's problem; every bad field is named."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from hqts.base.errors import InstanceError
from hqts.model.instance import Instance
from hqts.model.visits import (
    ClientGroup,
    Visits,
    default_visits,
    find_visits_problem,
    make_visits,
    validate_visits,
)


def line(n: int = 4) -> Instance:
    """Depot at x=0, clients 1..n at x=10, 20, ..."""
    x = np.arange(n + 1) * 10.0
    return Instance.from_arrays(
        distance=np.abs(x[:, None] - x[None, :]), duration=None, demand=[0] + [1] * n,
        ready=[0] * (n + 1), due=[1000] * (n + 1), service=[0] * (n + 1), capacity=10,
        num_vehicles=2,
    )  # fmt: skip


def test_an_instance_has_no_visits_by_default_and_the_default_is_trivial() -> None:
    inst = line()
    assert inst.visits is None
    v = default_visits(inst.num_nodes)
    assert v.is_trivial and v.required.all() and not v.prize.any() and v.groups == ()
    assert v == make_visits(inst.num_nodes)
    assert v.uncollected([1, 2, 3, 4]) == 0.0


def test_pyvrp_reading_of_required_prize_zero_and_in_no_group() -> None:
    v = make_visits(5, prize=[0, 5, 0, 0, 7], groups=[ClientGroup((2, 3))])
    assert v.required.tolist() == [True, False, False, False, False]
    assert not v.is_trivial
    assert v.group_of() == {2: 0, 3: 0}
    assert v.uncollected([2]) == 12.0  # clients 1 and 4 left out: 5 + 7
    inst = dataclasses.replace(line(), visits=v)
    assert inst.visits == v and line().visits is None


@pytest.mark.parametrize(
    ("kw", "field", "words"),
    [
        (dict(prize=[0, -1, 0, 0, 0]), "prize", "must be finite and >= 0"),
        (dict(prize=[3, 1, 0, 0, 0]), "prize", "depot has a prize"),
        (dict(prize=[0, 1, 0]), "prize", "has 3 values; there are 5 nodes"),
        (dict(groups=[ClientGroup((0, 1))]), "groups[0]", "node 0 is a depot"),
        (dict(groups=[ClientGroup((1, 2)), ClientGroup((2, 3))]), "groups[1]",
         "client 2 is in groups 0 and 1"),
        (dict(groups=[ClientGroup((1, 1))]), "groups[0]", "client 1 is twice"),
        (dict(groups=[ClientGroup(())]), "groups[0]", "is empty"),
        (dict(groups=[ClientGroup((1, 9))]), "groups[0]", "node 9 is not a node"),
        (dict(required=[True] * 5, groups=[ClientGroup((1, 2))]), "groups[0]",
         "client 1 is required on its own"),
        (dict(required=[False] + [True] * 4), "required", "a depot is optional"),
    ],
)  # fmt: skip
def test_a_bad_field_is_named(kw: dict[str, object], field: str, words: str) -> None:
    with pytest.raises(InstanceError) as exc:
        make_visits(5, **kw)  # type: ignore[arg-type]
    assert exc.value.field == field
    assert words in str(exc.value)


def test_validate_and_find_agree() -> None:
    ok = make_visits(5, prize=[0, 1, 1, 1, 1])
    assert find_visits_problem(ok, 5) is None
    validate_visits(ok, 5)
    bad = Visits(np.array([0, 1.0]), np.array([True, False]))
    assert find_visits_problem(bad, 5) is not None
    with pytest.raises(InstanceError):
        validate_visits(bad, 5)


def test_visits_refuse_rounding_changes_and_subsets() -> None:
    inst = dataclasses.replace(line(), visits=make_visits(5, prize=[0, 1, 1, 1, 1]))
    with pytest.raises(ValueError, match="optional visits"):
        inst.subset([1, 2])
