"""The ground floor: errors, float tolerances, atomic writes, JSON with line numbers, redaction.

What every layer may use; it knows nothing of routing and imports nothing of hqts outside
itself. This face re-exports nothing: import the modules themselves (``hqts.base.errors``, ...).
"""
