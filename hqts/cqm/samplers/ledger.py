"""The Leap ledger of a run: problems sent, the time Leap ran and charged, and a budget cap
(issue #33, item 3).

Kept free of dimod and the cloud client, so that a classical run's report imports nothing
heavy. The ledger is shared by the routing phase (main thread) and the threads that wait for
remote answers: every update holds its lock.
"""

from __future__ import annotations

import math
import threading
from collections.abc import Mapping
from dataclasses import dataclass, field

__all__ = ["LeapBudgetSpent", "LeapLedger", "info_seconds"]

#: Leap's timing fields in a sample set's ``info``, in microseconds.
_TIMING_FIELDS = ("run_time", "charge_time", "qpu_access_time")


class LeapBudgetSpent(Exception):
    """A problem was not submitted: its time limit could take the run past ``--leap-budget``."""


def info_seconds(info: Mapping[str, object], key: str) -> float:
    """A Leap timing field of ``info`` (Leap gives microseconds) in seconds; 0 if absent."""
    value = info.get(key)
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        return 0.0
    return float(value) / 1e6


@dataclass
class LeapLedger:
    """What a run asked of Leap and what Leap reported back.

    Attributes
    ----------
    budget_s
        ``--leap-budget``: cap on the charge time of the run (``None``: no cap). A problem
        is submitted only when the charge time so far, plus the time limits of the problems
        still pending, plus its own time limit, stays within it: Leap charges about the time
        limit of a hybrid problem, so no answer can take the run past the cap.
    problems
        Problems submitted to the sampler (answered, failed, pending or cancelled).
    answered
        Problems whose sample set came back.
    run_time_s, charge_time_s, qpu_access_time_s
        Sums of ``run_time``, ``charge_time`` and ``qpu_access_time`` over the answers'
        ``info`` (Leap gives microseconds; these are seconds).
    pending_at_end
        Problems still pending when the run ended (cancelled where the API allows).
    pending_limit_s
        The time limits sent for those problems: what Leap may still charge for them.
    pending_wall_s
        Wall time those problems had been pending when the run ended.
    cancelled
        Pending problems whose cancellation the client accepted.
    refused_budget
        Problems not submitted because of ``budget_s``.
    wall_waiting_s
        Wall time the search was blocked waiting for answers.
    simulated
        The answers came from the latency double (``--sampler leap-sim``), not from Leap.
    """

    budget_s: float | None = None
    problems: int = 0
    answered: int = 0
    run_time_s: float = 0.0
    charge_time_s: float = 0.0
    qpu_access_time_s: float = 0.0
    pending_at_end: int = 0
    pending_limit_s: float = 0.0
    pending_wall_s: float = 0.0
    cancelled: int = 0
    refused_budget: int = 0
    wall_waiting_s: float = 0.0
    simulated: bool = False
    _reserved_s: float = field(default=0.0, repr=False)
    _lock: threading.Lock = field(default_factory=threading.Lock, repr=False, compare=False)

    @property
    def exhausted(self) -> bool:
        """Whether a problem was already refused for the budget (no more are tried)."""
        return self.refused_budget > 0

    def reserve(self, limit_s: float) -> float:
        """Count a problem about to be submitted with time limit ``limit_s``; return it.

        Raises
        ------
        LeapBudgetSpent
            When the problem could take the run's charge time past :attr:`budget_s`.
        """
        with self._lock:
            if self.budget_s is not None:
                committed = self.charge_time_s + self._reserved_s
                if committed + limit_s > self.budget_s + 1e-9:
                    self.refused_budget += 1
                    raise LeapBudgetSpent(
                        f"Leap budget: {committed:.1f} s of {self.budget_s:g} s charged or "
                        f"pending; a {limit_s:g} s problem could pass it, so it was not sent"
                    )
            self._reserved_s += limit_s
            self.problems += 1
            return limit_s

    def settle(self, reserved_s: float, info: Mapping[str, object] | None) -> None:
        """A problem reserved with ``reserved_s`` ended: add its answer's timing (``None``:
        it failed, and Leap charged nothing for it)."""
        with self._lock:
            self._reserved_s = max(0.0, self._reserved_s - reserved_s)
            if info is None:
                return
            self.answered += 1
            self.run_time_s += info_seconds(info, "run_time")
            self.charge_time_s += info_seconds(info, "charge_time")
            self.qpu_access_time_s += info_seconds(info, "qpu_access_time")

    def waited(self, seconds: float) -> None:
        """The search was blocked ``seconds`` waiting for answers."""
        with self._lock:
            self.wall_waiting_s += max(0.0, seconds)

    def ended_pending(self, limit_s: float, wall_s: float, cancelled: bool) -> None:
        """A problem was still pending at the end of the run."""
        with self._lock:
            self.pending_at_end += 1
            self.pending_limit_s += limit_s
            self.pending_wall_s += wall_s
            self.cancelled += int(cancelled)

    def to_dict(self) -> dict[str, object]:
        """The ledger for the solve JSON and the bench rows (``leap.*``)."""
        with self._lock:
            out: dict[str, object] = {
                "problems": self.problems,
                "answered": self.answered,
                "run_time_s": round(self.run_time_s, 6),
                "charge_time_s": round(self.charge_time_s, 6),
                "qpu_access_time_s": round(self.qpu_access_time_s, 6),
                "pending_at_end": self.pending_at_end,
                "pending_limit_s": round(self.pending_limit_s, 6),
                "pending_wall_s": round(self.pending_wall_s, 6),
                "cancelled": self.cancelled,
                "refused_budget": self.refused_budget,
                "budget_s": self.budget_s,
                "wall_waiting_s": round(self.wall_waiting_s, 6),
                "simulated": self.simulated,
            }
        if self.simulated:
            out["note"] = "SIMULATED latency (leap-sim): HiGHS answers, no Leap time was used"
        return out
