"""Samplers for the models of :mod:`hqts.cqm`: one protocol, one module per sampler.

``highs`` (exact MIP, local, the default), ``leap`` (Leap hybrid CQM), ``anneal`` (simulated
annealing of the penalty QUBO) and ``qpu`` (the same QUBO on a D-Wave QPU).
"""

from __future__ import annotations

from hqts.base.errors import InputError
from hqts.cqm.samplers.anneal import AnnealSampler, QPUSampler
from hqts.cqm.samplers.cloud import (
    NO_TOKEN_MESSAGE,
    SolverConnectionError,
    resolve_token,
)
from hqts.cqm.samplers.highs import HighsSampler, NonLinearModelError, to_highs
from hqts.cqm.samplers.leap import LeapSampler
from hqts.cqm.samplers.leap_sim import SimLeapSampler
from hqts.cqm.samplers.protocol import CQMSampler

#: Names accepted by :func:`make_sampler`.
SAMPLER_NAMES: tuple[str, ...] = ("highs", "leap", "leap-sim", "anneal", "qpu")


def make_sampler(name: str, **options: object) -> CQMSampler:
    """A sampler by name (``highs``, ``leap``, ``leap-sim``, ``anneal``, ``qpu``), with options.

    ``leap-sim`` is the latency double of :mod:`hqts.cqm.samplers.leap_sim` (HiGHS answers,
    marked SIMULATED), never a Leap result.

    Raises
    ------
    InputError
        For an unknown name.
    """
    classes: dict[str, type] = {
        "highs": HighsSampler,
        "leap": LeapSampler,
        "leap-sim": SimLeapSampler,
        "anneal": AnnealSampler,
        "qpu": QPUSampler,
    }
    if name not in classes:
        raise InputError(f"unknown sampler {name!r}; choose from {SAMPLER_NAMES}")
    sampler: CQMSampler = classes[name](**options)
    return sampler


__all__ = [
    "NO_TOKEN_MESSAGE",
    "SAMPLER_NAMES",
    "AnnealSampler",
    "CQMSampler",
    "HighsSampler",
    "LeapSampler",
    "NonLinearModelError",
    "QPUSampler",
    "SimLeapSampler",
    "SolverConnectionError",
    "make_sampler",
    "resolve_token",
    "to_highs",
]
