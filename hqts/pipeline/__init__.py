"""The solve pipeline (paper Fig. 1): :mod:`~hqts.pipeline.solver` runs construction, the
assignment phase (:mod:`hqts.search`) and the routing phase (:mod:`hqts.routing`) under a
stopping criterion (:mod:`~hqts.pipeline.stop`), with the route cache
(:mod:`~hqts.pipeline.cache`), and gives a :mod:`~hqts.pipeline.result`;
:mod:`~hqts.pipeline.warmup` compiles the kernels once. This face re-exports nothing.
"""
