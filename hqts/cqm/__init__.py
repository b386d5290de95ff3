"""Constrained quadratic models of the routing problems and the samplers that solve them.

See :mod:`hqts.cqm.models` (builders, paper eqs. 1–7), :mod:`hqts.cqm.qubo` (the position
QUBO of the original HQTS) and :mod:`hqts.cqm.samplers` (highs, leap, anneal, qpu).
"""

from hqts.cqm.models import (
    MODELS,
    TSPTW_FORMULATIONS,
    Formulation,
    build_cvrptw_cqm,
    build_tsptw_cqm,
    cannot_precede,
    cvrptw_sample,
    decode_cvrptw,
    decode_tour,
    route_sample,
)
from hqts.cqm.qubo import build_position_cqm, build_position_qubo, decode_positions
from hqts.cqm.samplers import (
    SAMPLER_NAMES,
    AnnealSampler,
    CQMSampler,
    HighsSampler,
    LeapSampler,
    QPUSampler,
    SolverConnectionError,
    make_sampler,
)

__all__ = [
    "MODELS",
    "SAMPLER_NAMES",
    "TSPTW_FORMULATIONS",
    "AnnealSampler",
    "CQMSampler",
    "Formulation",
    "HighsSampler",
    "LeapSampler",
    "QPUSampler",
    "SolverConnectionError",
    "build_cvrptw_cqm",
    "build_position_cqm",
    "build_position_qubo",
    "build_tsptw_cqm",
    "cannot_precede",
    "cvrptw_sample",
    "decode_cvrptw",
    "decode_positions",
    "decode_tour",
    "make_sampler",
    "route_sample",
]
