"""The names of the CQM formulations, apart from the models that build them.

Both :mod:`hqts.cqm.models` (which builds them) and :mod:`hqts.routing.registry` (which
offers them as router specs and CLI choices) import these names from here, so the models
never import the router registry above them and the CLI's choices do not import dimod.
"""

from __future__ import annotations

from typing import Literal, get_args

#: A TSPTW formulation of the ``cqm`` router (paper §III-A; ``hqts.cqm.models``).
Formulation = Literal["tsptw-paper", "tsptw-corrected", "tsptw-arrival"]
#: Formulations of the ``cqm`` router, in the paper's order.
FORMULATIONS: tuple[Formulation, ...] = get_args(Formulation)
#: Every model of :mod:`hqts.cqm.models`, ``cvrptw`` included (for ``hqts cqm export``);
#: named here so that the CLI's choices do not import dimod.
MODELS: tuple[str, ...] = (*FORMULATIONS, "cvrptw")
