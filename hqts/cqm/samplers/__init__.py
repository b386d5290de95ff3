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
from hqts.cqm.samplers.protocol import CQMSampler

#: Names accepted by :func:`make_sampler`.
SAMPLER_NAMES: tuple[str, ...] = ("highs", "leap", "anneal", "qpu")


def make_sampler(name: str, **options: object) -> CQMSampler:
    """A sampler by name (``highs``, ``leap``, ``anneal``, ``qpu``), options passed on.

    Raises
    ------
    InputError
        For an unknown name.
    """
    classes: dict[str, type] = {
        "highs": HighsSampler,
        "leap": LeapSampler,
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
    "SolverConnectionError",
    "make_sampler",
    "resolve_token",
    "to_highs",
]
