"""The independent checker (:mod:`hqts.check.evaluation`): it recomputes every route from the
instance alone, whatever produced it. Above :mod:`hqts.model`; this face re-exports nothing.
"""
