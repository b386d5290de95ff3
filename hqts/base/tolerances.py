"""Numerical tolerances, in one place.

Times, loads and distances are sums of floats, so "kept" and "shorter" are decided up to a
tolerance. Every module takes it from here, so that the search, the routers, the repair,
the readers and the checker agree on what is feasible and what is an improvement.
"""

from __future__ import annotations

#: A time window, the depot's horizon or the capacity counts as kept when it is exceeded by
#: at most this much, and one solution or route counts as shorter than another only when it
#: is shorter by more than this. Instance data has at most a few decimals, so real
#: differences are orders of magnitude larger; float noise is orders smaller.
FEASIBILITY_TOL = 1e-6
