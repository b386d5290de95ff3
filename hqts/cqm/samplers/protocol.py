"""What a CQM sampler must do: model, time limit, seed in; a :class:`dimod.SampleSet` out."""

from __future__ import annotations

from typing import Protocol, runtime_checkable

import dimod


@runtime_checkable
class CQMSampler(Protocol):
    """One interface for every way of solving a model (exact MIP, Leap, annealing).

    ``sample`` returns a :class:`dimod.SampleSet` over the model's variables with the
    ``is_feasible`` field (as :meth:`dimod.SampleSet.from_samples_cqm` computes it), possibly
    empty when nothing was found. ``info`` holds at least ``"sampler"`` (what actually ran)
    and ``"status"``.
    """

    name: str

    def sample(
        self,
        cqm: dimod.ConstrainedQuadraticModel,
        time_limit_s: float | None = None,
        seed: int | None = None,
    ) -> dimod.SampleSet: ...
