"""The problem model: instance data, its checks, routes, distances and time-window segments.

The ground floor of the package: it imports nothing of hqts but itself. Import the modules
themselves (``hqts.model.instance``, ...); this face re-exports nothing, so that importing one
of them costs only what it uses.
"""
