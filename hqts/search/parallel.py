"""Trajectories that take in elite solutions from other searches, for the crossover.

``hqts solve --workers N`` (:mod:`hqts.pipeline.workers`) runs N searches in parallel, one
:class:`ExchangingMultiStart` each, with their own random streams. At fixed iteration
counts (the *exchanges*) each search is handed the best solution of the others (the
*elite*). A search that is behind the elite starts a new challenger trajectory from an SREX
offspring (:func:`hqts.search.crossover.srex`) of the elite and its own best solution, the
better of the two as the first parent. The elite's routes are brought in by the crossover,
never copied whole, so that the searches do not all collapse into one basin; a search's
own best solution is never lost, because only a challenger is ever replaced. A search that
holds the elite, or one as short, goes on unchanged.

Between exchanges a search is exactly :class:`hqts.search.multistart.MultiStart`: with no
elite received it is the single-process search, iteration for iteration.

This is our addition to the paper's assignment phase (§IV); each trajectory is still its
tabu search unchanged.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

from hqts.base.tolerances import FEASIBILITY_TOL
from hqts.search.crossover import srex
from hqts.search.multistart import MultiStart
from hqts.search.tabu import TabuEngine


class ExchangingMultiStart(MultiStart):
    """:class:`MultiStart` that also starts challengers from other searches' elites.

    Attributes
    ----------
    received
        Elites taken in: challengers started from a crossover with another search's best.
    """

    received: int = 0

    def receive(self, elite: Sequence[Sequence[int]], elite_distance: float) -> bool:
        """Take in another search's best solution; return whether the incumbent changed.

        Parameters
        ----------
        elite
            The other search's best feasible routes.
        elite_distance
            Their total distance (``inf``: none feasible, and nothing is done).

        Returns
        -------
        bool
            True when the new challenger's start is shorter than this search's best: it is
            then the incumbent, whose routes the routing phase has not seen yet.

        Notes
        -----
        Called between two runs, at an iteration count that is a multiple of the turn
        (the caller's exchange period is), so turns and stalls go on as in
        :meth:`MultiStart.run`. With ``params.trajectories == 1`` there is no challenger
        to replace and the elite is ignored (each search then runs alone).
        """
        if self.params.trajectories < 2 or not math.isfinite(elite_distance):
            return False
        if elite_distance >= self.best_distance - FEASIBILITY_TOL:
            return False  # this search holds the elite, or one as short: go on unchanged
        theirs = [tuple(int(c) for c in r) for r in elite if len(r)]
        child = self.rng.spawn(1)[0]
        if math.isfinite(self.best_distance):
            # The elite is the first parent: the offspring keeps most of its routes.
            start = srex(self.instance, theirs, self.best_routes, child)
            self.crossovers += 1
        else:
            start = theirs  # nothing feasible here yet: start from the elite itself
        self.started += 1
        self.received += 1
        fresh = TabuEngine(self.instance, start, self.params, child, self.slots)
        slot = self._challenger_slot()
        if slot == len(self.engines):
            self.engines.append(fresh)
        else:
            self._retired_star_moves += self.engines[slot].swap_star_moves
            self.engines[slot] = fresh
        self._last_global = self.iteration
        if fresh.best_distance < self.best_distance:
            self.incumbent = slot
            return True
        return False

    def _challenger_slot(self) -> int:
        """Where the new challenger goes: a free place while there is one, else the
        challenger with the longest best solution (the earliest on ties)."""
        if len(self.engines) < self.params.trajectories:
            return len(self.engines)
        others = [k for k in range(len(self.engines)) if k != self.incumbent]
        return max(others, key=lambda k: (self.engines[k].best_distance, -k))
