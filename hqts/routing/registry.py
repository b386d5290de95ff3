"""Routers by name, with the valid combinations of formulation and sampler.

This is the one list of router, formulation and sampler names, and the one parser of router
specs such as ``cqm:tsptw-arrival:highs`` (:class:`RouterSpec`). :func:`make_router` is what
the CLI and the experiments call; the tuples below are the argparse choices.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from hqts.base.errors import InputError
from hqts.model.formulations import FORMULATIONS as FORMULATIONS
from hqts.model.formulations import MODELS as MODELS
from hqts.model.formulations import Formulation as Formulation
from hqts.routing.protocol import Router

#: Router names.
ROUTERS: tuple[str, ...] = ("classical", "cqm", "qubo", "nl")
#: Every sampler name; which router takes which is in :data:`ROUTER_SAMPLERS`.
SAMPLERS: tuple[str, ...] = ("highs", "leap", "leap-sim", "anneal", "qpu", "nl")
#: Samplers accepted per router, the first being the default.
ROUTER_SAMPLERS: dict[str, tuple[str, ...]] = {
    "classical": (),
    "cqm": ("highs", "leap", "leap-sim"),
    "qubo": ("anneal", "qpu"),
    "nl": ("nl",),
}
#: Fallback samplers a ``cqm`` or ``nl`` router may use when its sampler cannot be reached.
FALLBACKS: tuple[str, ...] = ("highs",)
#: Routers that take a fallback sampler.
FALLBACK_ROUTERS: tuple[str, ...] = ("cqm", "nl")
#: Samplers that run in D-Wave's cloud (they need a token).
CLOUD_SAMPLERS: tuple[str, ...] = ("leap", "qpu", "nl")
#: The latency double of Leap (:mod:`hqts.cqm.samplers.leap_sim`): HiGHS behind a simulated
#: delay, for tests and benchmarks of the routing phase; never reported as a quantum result.
SIMULATED_SAMPLERS: tuple[str, ...] = ("leap-sim",)


@dataclass(frozen=True)
class RouterSpec:
    """A router by name: router, formulation, sampler and routing mode (``None``: default).

    Written ``name[:formulation[:sampler[:mode]]]`` or with ``/``: ``cqm:tsptw-arrival:highs``,
    ``qubo::anneal``, ``cqm/tsptw-paper/highs``, ``classical``,
    ``cqm:tsptw-arrival:leap:concurrent``. The sampler ``leap-sim@S`` is the latency double
    answering after ``S`` seconds (``leap-sim`` alone: 5 s). The mode (``sequential``,
    ``concurrent``, ``async``; :mod:`hqts.routing.modes`) is for remote samplers only.
    """

    router: str
    formulation: str | None = None
    sampler: str | None = None
    mode: str | None = None
    sim_latency_s: float | None = None

    @classmethod
    def parse(cls, text: str) -> RouterSpec:
        """Read a spec; the names themselves are checked by :meth:`build`.

        Raises
        ------
        InputError
            When ``text`` is not of the form ``name[:formulation[:sampler[:mode]]]``, or the
            latency of ``leap-sim@S`` is not a number >= 0.
        """
        parts = [p.strip() or None for p in text.replace("/", ":").split(":")]
        if not parts or parts[0] is None or len(parts) > 4:
            raise InputError(
                f"router {text!r} is not of the form name[:formulation[:sampler[:mode]]]"
            )
        parts += [None] * (4 - len(parts))
        sampler, latency = parts[2], None
        if sampler is not None and sampler.startswith("leap-sim@"):
            sampler, _, given = sampler.partition("@")
            try:
                latency = float(given)
            except ValueError:
                latency = math.nan
            if not (math.isfinite(latency) and latency >= 0):
                raise InputError(f"router {text!r}: leap-sim@S needs S, seconds >= 0")
        return cls(str(parts[0]), parts[1], sampler, parts[3], latency)

    @property
    def label(self) -> str:
        """``cqm/tsptw-arrival/highs``: the names that were given, joined by ``/``."""
        sampler = self.sampler
        if sampler is not None and self.sim_latency_s is not None:
            sampler = f"{sampler}@{self.sim_latency_s:g}"
        return "/".join(p for p in (self.router, self.formulation, sampler, self.mode) if p)

    @property
    def needs_cloud(self) -> bool:
        """Whether the sampler it runs (given or default) is a cloud one."""
        default = ROUTER_SAMPLERS.get(self.router, (None,))[:1]
        sampler = self.sampler or (default[0] if default else None)
        return sampler in CLOUD_SAMPLERS

    def check(self) -> None:
        """Check the names without building the router (no import, no token needed).

        Raises
        ------
        InputError
            Naming the unknown router, formulation or sampler and the valid ones.
        """
        _check_combination(self.router, self.formulation, self.sampler, None, None)
        if self.formulation is not None and self.formulation not in FORMULATIONS:
            raise InputError(
                f"unknown formulation {self.formulation!r}; choose from {', '.join(FORMULATIONS)}"
            )

    @property
    def simulated(self) -> bool:
        """Whether its sampler is the latency double (results are SIMULATED)."""
        return self.sampler in SIMULATED_SAMPLERS

    def build(self, fallback: str | None = None, time_limit_s: float | None = None) -> Router:
        """:func:`make_router` of this spec."""
        return make_router(
            self.router, self.formulation, self.sampler, fallback, time_limit_s,
            mode=self.mode, sim_latency_s=self.sim_latency_s,
        )  # fmt: skip


def all_specs(cloud: bool = False) -> list[RouterSpec]:
    """Every router, formulation and sampler combination (cloud samplers only if ``cloud``)."""
    out: list[RouterSpec] = []
    for name in ROUTERS:
        samplers = ROUTER_SAMPLERS[name]
        if not samplers:
            out.append(RouterSpec(name))
        for sampler in samplers:
            if (sampler in CLOUD_SAMPLERS and not cloud) or sampler in SIMULATED_SAMPLERS:
                continue  # the latency double is for measuring the routing phase only
            if name == "cqm":
                out.extend(RouterSpec(name, f, sampler) for f in FORMULATIONS)
            else:
                out.append(RouterSpec(name, None, sampler))
    return out


def make_router(
    router: str = "classical",
    formulation: str | None = None,
    sampler: str | None = None,
    fallback: str | None = None,
    time_limit_s: float | None = None,
    *,
    mode: str | None = None,
    concurrency: int | None = None,
    budget_s: float | None = None,
    sim_latency_s: float | None = None,
) -> Router:
    """Build a router from names, checking that the combination makes sense.

    Parameters
    ----------
    router
        ``"classical"`` (exact DP / local search), ``"cqm"``, ``"qubo"`` or ``"nl"`` (the
        list-variable model of :mod:`hqts.nl` on Leap's hybrid NL solver).
    formulation
        ``cqm`` only: one of :data:`FORMULATIONS`, default ``"tsptw-arrival"``.
    sampler
        ``cqm``: ``"highs"`` (default) or ``"leap"``; ``qubo``: ``"anneal"`` (default) or
        ``"qpu"``; ``nl``: ``"nl"`` (``LeapHybridNLSampler``, the only one).
    fallback
        ``cqm`` with ``leap``, or ``nl``: ``"highs"`` to solve locally when Leap cannot be
        reached (``nl``: also when no token is set; it then solves the ``tsptw-arrival`` CQM).
    time_limit_s
        Default time limit per route (``cqm``; ``nl``: the solver time asked for); must be
        positive.
    mode, concurrency, budget_s
        ``cqm`` on a remote sampler (``leap``, ``leap-sim``): routing mode (``sequential``,
        ``concurrent``, ``async``; default ``async``), problems in flight at once (default
        :data:`hqts.routing.modes.DEFAULT_CONCURRENCY`) and the cap on the run's Leap charge
        time in seconds (issue #33).
    sim_latency_s
        ``leap-sim`` only: seconds before each simulated answer (default 5).

    Returns
    -------
    Router

    Raises
    ------
    InputError
        For an unknown name or a combination that does not exist (a formulation for the
        classical router, ``anneal`` for ``cqm``, ...), with the valid choices in the message.
    """
    _check_combination(router, formulation, sampler, fallback, time_limit_s)
    remote_opts = {"mode": mode, "concurrency": concurrency, "budget_s": budget_s,
                   "sim_latency_s": sim_latency_s}  # fmt: skip
    given = [k for k, v in remote_opts.items() if v is not None]
    if given and router != "cqm":
        raise InputError(
            f"{', '.join(given)}: for the cqm router on leap or leap-sim, not the {router} router"
        )
    if sim_latency_s is not None and sampler not in SIMULATED_SAMPLERS:
        raise InputError(f"--sim-latency is for --sampler leap-sim (got sampler {sampler!r})")
    if router == "classical":
        # The classical router belongs to another module (and pulls in numba); import lazily.
        from hqts.routing.classical import ClassicalRouter

        return ClassicalRouter()
    if router == "cqm":
        from hqts.routing.cqm_router import CQMRouter

        form = formulation or "tsptw-arrival"
        if form not in FORMULATIONS:
            raise InputError(f"unknown formulation {form!r}; choose from {', '.join(FORMULATIONS)}")
        from hqts.routing.modes import DEFAULT_CONCURRENCY

        return CQMRouter(
            formulation=form,  # type: ignore[arg-type]
            sampler=sampler or "highs",
            time_limit_s=time_limit_s,
            fallback=fallback,
            mode=mode,  # type: ignore[arg-type]
            concurrency=DEFAULT_CONCURRENCY if concurrency is None else concurrency,
            budget_s=budget_s,
            sim_latency_s=sim_latency_s,
        )
    if router == "nl":
        from hqts.routing.nl_router import NLRouter

        return NLRouter(time_limit_s=time_limit_s, fallback=fallback)
    from hqts.routing.cqm_router import QUBORouter

    return QUBORouter(sampler=sampler or "anneal")


def _check_combination(
    router: str,
    formulation: str | None,
    sampler: str | None,
    fallback: str | None,
    time_limit_s: float | None,
) -> None:
    """Raise :class:`InputError` unless the names go together (see :func:`make_router`)."""
    if router not in ROUTERS:
        raise InputError(f"unknown router {router!r}; choose from {', '.join(ROUTERS)}")
    if time_limit_s is not None and not time_limit_s > 0:
        raise InputError(f"time limit must be > 0 seconds, got {time_limit_s!r}")
    allowed = ROUTER_SAMPLERS[router]
    if sampler is not None and sampler not in allowed:
        if not allowed:
            raise InputError(f"the {router} router takes no sampler (got {sampler!r})")
        raise InputError(
            f"sampler {sampler!r} does not go with the {router} router; choose from "
            f"{', '.join(allowed)}"
        )
    if formulation is not None and router != "cqm":
        raise InputError(
            f"a formulation is for the cqm router only; the {router} router takes none "
            f"(got {formulation!r})"
        )
    if fallback is not None:
        if router not in FALLBACK_ROUTERS:
            raise InputError(
                f"a fallback sampler is for the {' and '.join(FALLBACK_ROUTERS)} routers only "
                f"(got {fallback!r})"
            )
        if fallback not in FALLBACKS:
            raise InputError(f"fallback {fallback!r} unknown; choose from {', '.join(FALLBACKS)}")
        if (sampler or allowed[0]) == fallback:
            raise InputError(f"fallback {fallback!r} is already the sampler")
