"""Exact MIP solution of a linear CQM by HiGHS, the default sampler when no token is set.

The CQM is walked variable by variable and constraint by constraint into a
:class:`highspy.HighsLp` (no LP file in between). CQM constraints may be quadratic; the models
of :mod:`hqts.cqm.models` are linear, and a quadratic term is refused with a clear error.
"""

from __future__ import annotations

import logging
import time
from dataclasses import dataclass
from typing import Any

import dimod
import highspy
import numpy as np

from hqts.base.errors import HQTSError

log = logging.getLogger(__name__)

#: HiGHS treats bounds at or beyond this as infinite; dimod's default real bound is 1e30.
_INF = float(highspy.kHighsInf)


class NonLinearModelError(HQTSError, ValueError):
    """The model has a quadratic (or soft, or spin) part that a MIP solver cannot take."""


@dataclass(frozen=True)
class HighsModel:
    """A CQM translated for HiGHS.

    Attributes
    ----------
    lp
        The model, rows in the order of ``cqm.constraints``.
    labels
        Column ``k`` is the CQM variable ``labels[k]``.
    integer
        Boolean mask of the integer (binary or integer) columns.
    """

    lp: Any
    labels: tuple[object, ...]
    integer: np.ndarray


def _bound(value: float) -> float:
    return value if abs(value) < 1e20 else (np.sign(value) * _INF)


def to_highs(cqm: dimod.ConstrainedQuadraticModel) -> HighsModel:
    """Translate a linear CQM into a HiGHS MIP.

    Raises
    ------
    NonLinearModelError
        For a quadratic objective or constraint, a soft constraint or a spin variable.
    """
    if cqm.objective.num_interactions:
        raise NonLinearModelError(
            f"the objective has {cqm.objective.num_interactions} quadratic terms; the highs "
            "sampler solves linear models only (use leap or anneal)"
        )
    if cqm.num_soft_constraints():
        raise NonLinearModelError("soft constraints are not supported by the highs sampler")
    labels = tuple(cqm.variables)
    col = {v: k for k, v in enumerate(labels)}
    n = len(labels)
    lower = np.empty(n)
    upper = np.empty(n)
    integer = np.zeros(n, dtype=bool)
    for k, v in enumerate(labels):
        vt = cqm.vartype(v)
        if vt is dimod.SPIN:
            raise NonLinearModelError(f"variable {v!r} is a spin; use binary variables")
        if vt is dimod.BINARY:
            lower[k], upper[k] = 0.0, 1.0
        else:
            lower[k] = _bound(float(cqm.lower_bound(v)))
            upper[k] = _bound(float(cqm.upper_bound(v)))
        integer[k] = vt is not dimod.REAL
    cost = np.zeros(n)
    for v, bias in cqm.objective.linear.items():
        cost[col[v]] = float(bias)

    starts = [0]
    index: list[int] = []
    value: list[float] = []
    row_lo: list[float] = []
    row_hi: list[float] = []
    for label, comp in cqm.constraints.items():
        lhs = comp.lhs
        if lhs.num_interactions:
            raise NonLinearModelError(
                f"constraint {label!r} has {lhs.num_interactions} quadratic terms; the highs "
                "sampler solves linear models only"
            )
        for v, bias in lhs.linear.items():
            index.append(col[v])
            value.append(float(bias))
        starts.append(len(index))
        rhs = float(comp.rhs) - float(lhs.offset)
        sense = comp.sense
        row_lo.append(rhs if sense in (dimod.sym.Sense.Eq, dimod.sym.Sense.Ge) else -_INF)
        row_hi.append(rhs if sense in (dimod.sym.Sense.Eq, dimod.sym.Sense.Le) else _INF)

    lp = highspy.HighsLp()
    lp.num_col_ = n
    lp.num_row_ = len(row_lo)
    lp.col_cost_ = cost
    lp.col_lower_ = lower
    lp.col_upper_ = upper
    lp.row_lower_ = np.asarray(row_lo, dtype=float)
    lp.row_upper_ = np.asarray(row_hi, dtype=float)
    lp.offset_ = float(cqm.objective.offset)
    lp.a_matrix_.format_ = highspy.MatrixFormat.kRowwise
    lp.a_matrix_.num_col_ = n
    lp.a_matrix_.num_row_ = len(row_lo)
    lp.a_matrix_.start_ = np.asarray(starts, dtype=np.int32)
    lp.a_matrix_.index_ = np.asarray(index, dtype=np.int32)
    lp.a_matrix_.value_ = np.asarray(value, dtype=float)
    lp.integrality_ = [
        highspy.HighsVarType.kInteger if is_int else highspy.HighsVarType.kContinuous
        for is_int in integer
    ]
    return HighsModel(lp, labels, integer)


def _new_highs() -> Any:
    # highspy.Highs() prints a banner on stdout when it is built (it installs Python-side
    # logging callbacks first); the library never prints, so use the bare C++ binding, which
    # honours output_flag from the start. Fall back to the public class if it moves.
    try:
        from highspy._core import _Highs

        return _Highs()
    except ImportError:  # pragma: no cover - depends on the highspy version
        return highspy.Highs()


@dataclass
class HighsSampler:
    """Exact MIP by HiGHS (branch and bound), as a :class:`CQMSampler`.

    Parameters
    ----------
    mip_rel_gap
        Relative optimality gap at which HiGHS stops (its default 1e-4 would allow a route
        0.1 too long on Solomon costs; exactness matters here).
    threads
        Threads HiGHS may use (the machines this runs on are shared).

    Notes
    -----
    ``info`` of the returned sample set: ``sampler`` (``"highs"``), ``status`` (HiGHS model
    status, e.g. ``"Optimal"``, ``"Infeasible"``, ``"Time limit reached"``), ``mip_gap``,
    ``objective``, ``dual_bound``, ``nodes``, ``runtime_s``, ``time_limit_s``, ``seed``. The
    set holds the incumbent (one sample) or is empty when HiGHS found none.
    """

    mip_rel_gap: float = 1e-7
    threads: int = 1
    name: str = "highs"

    def sample(
        self,
        cqm: dimod.ConstrainedQuadraticModel,
        time_limit_s: float | None = None,
        seed: int | None = None,
    ) -> dimod.SampleSet:
        model = to_highs(cqm)
        h = _new_highs()
        h.setOptionValue("output_flag", False)
        h.setOptionValue("mip_rel_gap", float(self.mip_rel_gap))
        h.setOptionValue("threads", int(self.threads))
        if time_limit_s is not None:
            h.setOptionValue("time_limit", max(1e-3, float(time_limit_s)))
        if seed is not None:
            h.setOptionValue("random_seed", int(seed) % 2**31)
        start = time.perf_counter()
        h.passModel(model.lp)
        h.run()
        runtime = time.perf_counter() - start
        status = h.modelStatusToString(h.getModelStatus())
        info = h.getInfo()
        has_solution = int(info.primal_solution_status) == int(highspy.kSolutionStatusFeasible)
        meta: dict[str, object] = {
            "sampler": self.name,
            "status": status,
            "mip_gap": float(info.mip_gap) if has_solution else None,
            "objective": float(info.objective_function_value) if has_solution else None,
            "dual_bound": float(info.mip_dual_bound),
            "nodes": int(info.mip_node_count),
            "runtime_s": runtime,
            "time_limit_s": time_limit_s,
            "seed": seed,
        }
        log.debug("highs: %s in %.3fs, gap %s", status, runtime, meta["mip_gap"])
        if not has_solution:
            ss = dimod.SampleSet.from_samples_cqm([], cqm)
            ss.info.update(meta)
            return ss
        values = np.asarray(h.getSolution().col_value, dtype=float)
        values[model.integer] = np.round(values[model.integer])
        sample = dict(zip(model.labels, values.tolist(), strict=True))
        if not cqm.check_feasible(sample):
            # Rounding an integer that HiGHS left at 0.9999999 can push a big-M row out of
            # tolerance; re-solve the continuous part with the integers fixed.
            values = _polish(model, values)
            sample = dict(zip(model.labels, values.tolist(), strict=True))
        ss = dimod.SampleSet.from_samples_cqm(sample, cqm)
        ss.info.update(meta)
        return ss


def _polish(model: HighsModel, values: np.ndarray) -> np.ndarray:
    """The continuous columns re-optimised with the integer columns fixed at ``values``."""
    lp = model.lp
    lower = np.asarray(lp.col_lower_, dtype=float).copy()
    upper = np.asarray(lp.col_upper_, dtype=float).copy()
    lower[model.integer] = values[model.integer]
    upper[model.integer] = values[model.integer]
    h = _new_highs()
    h.setOptionValue("output_flag", False)
    h.passModel(lp)
    n = len(values)
    h.changeColsBounds(n, np.arange(n, dtype=np.int32), lower, upper)
    h.changeColsIntegrality(
        n,
        np.arange(n, dtype=np.int32),
        np.full(n, highspy.HighsVarType.kContinuous),
    )
    h.run()
    if int(h.getInfo().primal_solution_status) != int(highspy.kSolutionStatusFeasible):
        return values
    out = np.asarray(h.getSolution().col_value, dtype=float)
    out[model.integer] = values[model.integer]
    return out
