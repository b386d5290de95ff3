"""The problem model: instance data and its checks, routes, distances, time-window segments.

Above :mod:`hqts.base` alone. This face re-exports nothing: import the modules themselves
(``hqts.model.instance``, ...), so that importing one costs only what it uses.
"""
