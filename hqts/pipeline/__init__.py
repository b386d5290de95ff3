"""The solve loop of the paper's Fig. 1, with its stopping rules, route cache and result.

:mod:`~hqts.pipeline.solver` runs construction, the assignment phase (:mod:`hqts.search`)
and the routing phase (:mod:`hqts.routing`) under a stopping criterion
(:mod:`~hqts.pipeline.stop`), with the route cache (:mod:`~hqts.pipeline.cache`), and gives a
:mod:`~hqts.pipeline.result`; :mod:`~hqts.pipeline.warmup` compiles the kernels once. This
face re-exports nothing.
"""
