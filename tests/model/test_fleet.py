"""The fleet model: vehicle types, depots, multi-dimensional demand, and their validation."""

from __future__ import annotations

import math

import numpy as np
import pytest

from hqts.base.errors import InstanceError
from hqts.model.fleet import Depot, Fleet, VehicleType, default_fleet
from hqts.model.instance import Instance

#: Two depots (nodes 0, 1) and three clients (nodes 2..4) on a line, 10 apart.
X = np.array([0.0, 100.0, 10.0, 20.0, 90.0])
DIST = np.abs(X[:, None] - X[None, :])


def build(**kw: object) -> Instance:
    """A two-depot instance with two load dimensions; ``kw`` overrides the arguments."""
    args: dict[str, object] = dict(
        distance=DIST, duration=None,
        demand=[[0, 0], [0, 0], [3, 1], [4, 0], [5, 2]],
        ready=[0, 0, 0, 0, 0], due=[500, 500, 400, 400, 400], service=[0, 0, 1, 1, 1],
        capacity=0, num_vehicles=0, num_depots=2,
        vehicle_types=[
            VehicleType(num_available=2, capacity=(10, 3), start_depot=0, end_depot=0,
                        fixed_cost=100, name="van"),
            VehicleType(num_available=1, capacity=(20, 0), start_depot=1, end_depot=1,
                        unit_distance_cost=2, allowed_clients=frozenset({3, 4}), name="truck"),
        ],
    )  # fmt: skip
    args.update(kw)
    return Instance.from_arrays(**args)  # type: ignore[arg-type]


def test_homogeneous_instance_has_no_fleet_and_today_numbering() -> None:
    inst = Instance.from_arrays(
        distance=DIST[:3, :3], duration=None, demand=[0, 1, 2], ready=[0, 0, 0],
        due=[100, 50, 50], service=[0, 1, 1], capacity=5, num_vehicles=2,
    )  # fmt: skip
    assert inst.fleet is None
    assert inst.num_depots == 1 and inst.num_customers == 2 and inst.num_nodes == 3
    # The default fleet spells today's problem out: one depot, one plain type.
    fleet = default_fleet(inst.capacity, inst.num_vehicles, inst.demand, (0.0, 100.0))
    assert fleet.is_homogeneous and fleet.num_vehicles == 2 and fleet.num_dimensions == 1


def test_from_arrays_takes_vehicle_types_and_depots() -> None:
    inst = build()
    fleet = inst.fleet
    assert fleet is not None
    assert inst.num_depots == 2 and inst.num_customers == 3
    assert fleet.num_vehicles == 3 == inst.num_vehicles
    assert fleet.num_dimensions == 2
    assert fleet.demand[4].tolist() == [5.0, 2.0]
    assert fleet.vehicle_types_per_vehicle() == [0, 0, 1]
    assert [fleet.vehicle_type_of(k) for k in range(3)] == [0, 0, 1]
    with pytest.raises(IndexError):
        fleet.vehicle_type_of(3)
    assert fleet.depots == (Depot(0.0, 500.0), Depot(0.0, 500.0))
    assert not fleet.is_homogeneous
    assert inst.capacity == 20.0  # the largest capacity in dimension 1: summaries only
    assert fleet.vehicle_types[1].may_serve(3) and not fleet.vehicle_types[1].may_serve(2)


def test_fleet_equality_is_by_value() -> None:
    a, b = build().fleet, build().fleet
    assert a == b and a is not b
    other = build(demand=[[0, 0], [0, 0], [3, 1], [4, 0], [5, 1]]).fleet
    assert a != other


@pytest.mark.parametrize(
    ("change", "field", "phrase"),
    [
        ({"vehicle_types": [VehicleType(1, (10, 3), start_depot=2)]},
         "vehicle_types[0].start_depot", "not a depot"),
        ({"vehicle_types": [VehicleType(1, (10, 3), fixed_cost=-1)]},
         "vehicle_types[0].fixed_cost", ">= 0"),
        ({"vehicle_types": [VehicleType(1, (10, 3), max_duration=-5)]},
         "vehicle_types[0].max_duration", ">= 0"),
        ({"vehicle_types": [VehicleType(1, (10, 3), unit_distance_cost=math.nan)]},
         "vehicle_types[0].unit_distance_cost", "finite"),
        ({"vehicle_types": [VehicleType(1, (10,))]}, "vehicle_types[0].capacity",
         "load dimension"),
        ({"vehicle_types": [VehicleType(1, (10, 3), allowed_clients=frozenset({1, 2}))]},
         "vehicle_types[0].allowed_clients", "depot"),
        ({"vehicle_types": [VehicleType(0, (10, 3))]}, "vehicle_types[0].num_available",
         "positive integer"),
        ({"vehicle_types": [VehicleType(1, (10, 0))]}, "demand", "no vehicle type has capacity"),
        ({"vehicle_types": [VehicleType(1, (10, 3), allowed_clients=frozenset({2, 3}))]},
         "allowed_clients", "no vehicle may serve client node 4"),
        ({"vehicle_types": [VehicleType(1, (4, 3))]}, "demand", "fits no vehicle type"),
        ({"demand": [[0, 0], [1, 0], [3, 1], [4, 0], [5, 2]]}, "demand", "depot"),
        ({"num_depots": 5}, "num_depots", "1..4"),
    ],
)  # fmt: skip
def test_bad_fleet_field_is_named(change: dict[str, object], field: str, phrase: str) -> None:
    with pytest.raises(InstanceError) as info:
        build(**change)
    assert info.value.field == field
    assert phrase in info.value.message


def test_fleet_instances_refuse_what_is_not_supported_yet() -> None:
    inst = build()
    with pytest.raises(ValueError, match="fleet"):
        inst.subset([2, 3])
    with pytest.raises(ValueError, match="fleet"):
        inst.with_rounding("dimacs")


def test_fleet_keeps_demand_read_only() -> None:
    fleet = build().fleet
    assert isinstance(fleet, Fleet)
    with pytest.raises(ValueError):
        fleet.demand[2, 0] = 99
