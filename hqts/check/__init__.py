"""The independent checker: it recomputes every route from the instance alone.

:mod:`hqts.check.evaluation` judges whatever produced the routes (hqts, a baseline, a file).
Above :mod:`hqts.model`; this face re-exports nothing.
"""
