"""The k nearest / most related nodes without N x N temporaries (hqts.model.nearest and its users).

The granular neighbour lists, the SISR adjacency lists and the compiled distance matrix must
be exactly what the full ``N x N`` computation with a stable sort gives, with shape
``(N, k)``.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from hqts.model.generator import generate_instance
from hqts.model.instance import Instance, distance_matrix
from hqts.search.construction import savings_pairs
from hqts.search.perturb import closest_customers, closest_row
from hqts.search.state import granular_neighbours


def _generated(n: int, seed: int = 7) -> Instance:
    rng = np.random.default_rng(seed)
    return generate_instance(n, "mixed", "tight", rng=rng, name=f"G{n}").instance


def _stable_topk(values: np.ndarray, k: int) -> np.ndarray:
    return np.argsort(values, axis=1, kind="stable")[:, :k]


def test_neighbour_structures_have_shape_n_by_k_and_match_a_full_sort() -> None:
    inst = _generated(300)
    n1 = inst.num_nodes
    g = granular_neighbours(inst, 20)
    assert g.shape == (n1, 20) and g.dtype == np.int64
    c = closest_customers(inst)
    assert c.shape == (n1, 64)
    # The reference: full N x N relatedness and a stable argsort.
    d, ready, due, service = inst.distance, inst.ready, inst.due, inst.service
    arr = ready[:, None] + service[:, None] + d
    wait = np.maximum(ready[None, :] - (due[:, None] + service[:, None] + d), 0.0)
    warp = np.maximum(arr - due[None, :], 0.0)
    cost = d + 0.2 * wait + 1.0 * warp
    rel = np.minimum(cost, cost.T)
    rel[:, 0] = np.inf
    np.fill_diagonal(rel, np.inf)
    assert np.array_equal(g[1:], _stable_topk(rel[1:], 20))
    dd = np.array(d)
    dd[:, 0] = np.inf
    np.fill_diagonal(dd, np.inf)
    assert np.array_equal(c, _stable_topk(dd, 64))
    for node in (0, 1, 150, 300):
        assert np.array_equal(closest_row(inst, node), _stable_topk(dd[node : node + 1], n1 - 2)[0])


def test_ties_go_to_the_lower_node() -> None:
    # Customers on a ring around the depot: many equal distances.
    angles = np.linspace(0, 2 * math.pi, 24, endpoint=False)
    coords = np.r_[[[0.0, 0.0]], np.c_[10 * np.cos(angles), 10 * np.sin(angles)].round()]
    n = len(coords) - 1
    inst = Instance(
        name="ring", coords=coords, demand=np.r_[0, np.ones(n)], ready=np.zeros(n + 1),
        due=np.full(n + 1, 1000.0), service=np.zeros(n + 1), capacity=5, num_vehicles=n,
    )  # fmt: skip
    dd = np.array(inst.distance)
    dd[:, 0] = np.inf
    np.fill_diagonal(dd, np.inf)
    assert np.array_equal(closest_customers(inst, 7), _stable_topk(dd, 7))
    near = savings_pairs(inst, 3)
    assert len(near[0]) > 0


@pytest.mark.parametrize("kind", ["integer", "real"])
def test_distance_matrix_equals_numpy_s_direct_formula_to_the_bit(kind: str) -> None:
    rng = np.random.default_rng(3)
    coords = rng.integers(0, 100, size=(1500, 2)).astype(float)
    if kind == "real":
        coords = rng.uniform(-1e3, 1e3, size=(700, 2))
    diff = coords[:, None, :] - coords[None, :, :]
    direct = np.sqrt((diff**2).sum(axis=-1))
    assert np.array_equal(distance_matrix(coords, "exact"), direct)
    assert np.array_equal(distance_matrix(coords, "dimacs"), np.floor(direct * 10.0 + 1e-7) / 10.0)
    assert np.array_equal(distance_matrix(coords, "round"), np.floor(direct + 0.5))
    # Non-contiguous coordinates (a column slice of a wider table) give the same matrix.
    wide = np.column_stack([coords, np.zeros(len(coords))])
    assert np.array_equal(distance_matrix(wide[:, :2], "exact"), direct)
