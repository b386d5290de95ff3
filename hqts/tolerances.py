"""Numerical tolerances, in one place.

Times, loads and distances are sums of floats, so "kept" and "shorter" are decided up to a
tolerance. Every module takes its tolerance from here, so that the search, the routers, the
repair, the readers and the checker agree on what is feasible.
"""

from __future__ import annotations

#: A time window, the depot's horizon or the capacity counts as kept when it is exceeded by
#: at most this much, and one solution or route counts as shorter than another only when it
#: is shorter by more than this.
FEASIBILITY_TOL = 1e-6

#: The same tolerance in the compiled tabu search (its aspiration, new-best and
#: penalty-weight tests).
SEARCH_EPS = 1e-7
