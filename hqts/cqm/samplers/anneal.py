"""Annealing samplers for binary CQMs: simulated annealing here, or a D-Wave QPU.

Both turn the CQM into the penalty QUBO of the original HQTS routing step
(:func:`dimod.cqm_to_bqm`: objective plus ``penalty * (lhs - rhs)^2`` per equality), sample it,
and map every read back to the CQM, so that ``is_feasible`` says whether the one-hot rows and
columns hold.
"""

from __future__ import annotations

import logging
import time
from dataclasses import dataclass
from typing import Any, ClassVar

import dimod

from hqts.base.errors import SolverUnavailableError
from hqts.cqm.qubo import default_penalty
from hqts.cqm.samplers.cloud import require_token, with_retries

log = logging.getLogger(__name__)


def _to_bqm(
    cqm: dimod.ConstrainedQuadraticModel, penalty: float | None
) -> tuple[dimod.BinaryQuadraticModel, Any, float]:
    if any(cqm.vartype(v) is not dimod.BINARY for v in cqm.variables):
        raise SolverUnavailableError("annealing samplers need a model with binary variables only")
    lam = float(penalty) if penalty is not None else default_penalty(cqm)
    bqm, invert = dimod.cqm_to_bqm(cqm, lagrange_multiplier=lam)
    return bqm, invert, lam


def _back_to_cqm(
    raw: dimod.SampleSet,
    invert: Any,
    cqm: dimod.ConstrainedQuadraticModel,
    info: dict[str, object],
) -> dimod.SampleSet:
    samples = [invert(s) for s in raw.samples()]
    if not samples:
        ss = dimod.SampleSet.from_samples_cqm([], cqm)
    else:
        # The penalised (QUBO) energy is kept beside the CQM objective: it is what the
        # annealer minimised, and what ranks infeasible reads.
        ss = dimod.SampleSet.from_samples_cqm(
            samples,
            cqm,
            penalized_energy=raw.record.energy,
            num_occurrences=raw.record.num_occurrences,
        )
    ss.info.update(info)
    return ss


@dataclass
class AnnealSampler:
    """Simulated annealing (``dwave.samplers.SimulatedAnnealingSampler``) on the penalty QUBO.

    Parameters
    ----------
    num_reads, num_sweeps
        Passed to the sampler.
    penalty
        Lagrange multiplier of the one-hot penalties; default :func:`default_penalty`.

    Notes
    -----
    Simulated annealing has no time limit: ``time_limit_s`` is recorded, the work is bounded
    by ``num_reads * num_sweeps``. ``seed`` makes runs repeat exactly.
    """

    num_reads: int = 100
    num_sweeps: int = 1000
    penalty: float | None = None
    name: str = "anneal"

    def sample(
        self,
        cqm: dimod.ConstrainedQuadraticModel,
        time_limit_s: float | None = None,
        seed: int | None = None,
    ) -> dimod.SampleSet:
        from dwave.samplers import SimulatedAnnealingSampler

        bqm, invert, lam = _to_bqm(cqm, self.penalty)
        start = time.perf_counter()
        raw = SimulatedAnnealingSampler().sample(
            bqm,
            num_reads=int(self.num_reads),
            num_sweeps=int(self.num_sweeps),
            seed=None if seed is None else int(seed) % 2**32,
        )
        info: dict[str, object] = {
            "sampler": self.name,
            "status": "sampled",
            "penalty": lam,
            "num_reads": int(self.num_reads),
            "num_sweeps": int(self.num_sweeps),
            "runtime_s": time.perf_counter() - start,
            "time_limit_s": time_limit_s,
            "seed": seed,
        }
        return _back_to_cqm(raw, invert, cqm, info)


def _qpu_sampler(token: str) -> Any:
    try:
        from dwave.system import DWaveSampler, EmbeddingComposite
    except ImportError as exc:  # pragma: no cover - depends on the install
        raise SolverUnavailableError(
            "the qpu sampler needs dwave-system: pip install 'hqts[leap]'"
        ) from exc
    return EmbeddingComposite(DWaveSampler(token=token))


@dataclass
class QPUSampler:
    """A D-Wave QPU through ``EmbeddingComposite(DWaveSampler())`` on the penalty QUBO.

    Needs a token, exactly like :class:`hqts.cqm.samplers.leap.LeapSampler` (same error when
    none is set). The QPU takes no seed; the embedding is heuristic.
    """

    num_reads: int = 100
    penalty: float | None = None
    token: str | None = None
    retries: int = 3
    backoff_s: float = 1.0
    label: str = "hqts"
    name: str = "qpu"
    #: :meth:`sample` takes ``deadline`` (see :func:`hqts.cqm.samplers.protocol.sample`).
    takes_deadline: ClassVar[bool] = True

    def sample(
        self,
        cqm: dimod.ConstrainedQuadraticModel,
        time_limit_s: float | None = None,
        seed: int | None = None,
        deadline: float | None = None,
    ) -> dimod.SampleSet:
        """Sample the penalty QUBO of ``cqm`` on the QPU.

        ``deadline`` (a :func:`time.perf_counter` time) bounds the whole call, retries and
        back-off included (:func:`hqts.cqm.samplers.cloud.with_retries`).
        """
        token = require_token(self.token)
        bqm, invert, lam = _to_bqm(cqm, self.penalty)

        def request() -> dimod.SampleSet:
            ss = _qpu_sampler(token).sample(bqm, num_reads=int(self.num_reads), label=self.label)
            ss.resolve()
            return ss

        start = time.perf_counter()
        raw, attempts = with_retries(
            "the D-Wave QPU",
            request,
            token,
            retries=self.retries,
            backoff_s=self.backoff_s,
            deadline=deadline,
        )
        info: dict[str, object] = {
            "sampler": self.name,
            "status": "sampled",
            "penalty": lam,
            "num_reads": int(self.num_reads),
            "attempts": attempts,
            "runtime_s": time.perf_counter() - start,
            "time_limit_s": time_limit_s,
            "seed": seed,
        }
        return _back_to_cqm(raw, invert, cqm, info)
