"""D-Wave nonlinear (NL) models of the routing phase, and the Leap hybrid NL sampler.

* :mod:`hqts.nl.models`: one route (TSPTW) as a list variable (:func:`build_tsptw_nl`), and the
  package's CVRPTW generator with one vehicle for comparison;
* :mod:`hqts.nl.cvrptw`: the whole CVRPTW of a small instance as disjoint lists;
* :mod:`hqts.nl.sampler`: ``LeapHybridNLSampler`` with the ``leap`` sampler's token, retry
  and deadline rules.

The router is :class:`hqts.routing.nl_router.NLRouter` (``--router nl``).
"""

from __future__ import annotations

from hqts.nl.cvrptw import CVRPTWNLModel, CVRPTWVerdict, build_cvrptw_nl
from hqts.nl.models import (
    NL_FORMULATIONS,
    NLModelSize,
    NLVerdict,
    TSPTWNLModel,
    build_tsptw_nl,
    build_tsptw_nl_generator,
    objective_matches,
)
from hqts.nl.sampler import (
    LeapNLSampler,
    MissingTokenError,
    NLDeadlineError,
    NLSampler,
    NLSampleResult,
)

__all__ = [
    "NL_FORMULATIONS",
    "CVRPTWNLModel",
    "CVRPTWVerdict",
    "LeapNLSampler",
    "MissingTokenError",
    "NLDeadlineError",
    "NLModelSize",
    "NLSampleResult",
    "NLSampler",
    "NLVerdict",
    "TSPTWNLModel",
    "build_cvrptw_nl",
    "build_tsptw_nl",
    "build_tsptw_nl_generator",
    "objective_matches",
]
