"""What a CQM sampler must do: model, time limit, seed in; a :class:`dimod.SampleSet` out."""

from __future__ import annotations

from typing import Protocol, cast, runtime_checkable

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


@runtime_checkable
class DeadlineSampler(CQMSampler, Protocol):
    """A sampler (a cloud one) that keeps a whole call, retries included, before a deadline.

    ``takes_deadline`` is ``True``; ``sample`` takes ``deadline``, a
    :func:`time.perf_counter` time.
    """

    takes_deadline: bool

    def sample(
        self,
        cqm: dimod.ConstrainedQuadraticModel,
        time_limit_s: float | None = None,
        seed: int | None = None,
        deadline: float | None = None,
    ) -> dimod.SampleSet: ...


def sample(
    sampler: CQMSampler,
    cqm: dimod.ConstrainedQuadraticModel,
    time_limit_s: float | None,
    seed: int | None,
    deadline: float | None,
    call: object | None = None,
) -> dimod.SampleSet:
    """``sampler.sample``, passing ``deadline`` to the samplers that take one.

    A local sampler has none to keep: its ``time_limit_s`` bounds it. ``call`` (a
    :class:`hqts.cqm.samplers.pending.RemoteCall`) goes to the samplers that take it
    (``takes_call``): the cloud ones, whose problems can then be cancelled.
    """
    if call is not None and getattr(sampler, "takes_call", False):
        return sampler.sample(  # type: ignore[call-arg]
            cqm, time_limit_s=time_limit_s, seed=seed, deadline=deadline, call=call
        )
    if deadline is not None and getattr(sampler, "takes_deadline", False):
        return cast(DeadlineSampler, sampler).sample(
            cqm, time_limit_s=time_limit_s, seed=seed, deadline=deadline
        )
    return sampler.sample(cqm, time_limit_s=time_limit_s, seed=seed)
