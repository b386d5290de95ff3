"""Count the cycles of one tabu walk without restarts.

Usage: ``python walk_cycles.py TREE INSTANCE N [PARAMS_JSON]``: the hqts of ``TREE``, a walk
from the Clarke-Wright start with ``TabuParams(restart_after=10**9, trajectories=1,
**PARAMS)``, 2,000 iterations, then ``N`` more one at a time. Prints how many of those
changed one route or two, how many returned to a state seen at most 50 iterations before
(by the kind of the move that closed the cycle), the most frequent cycle lengths, and the
number of distinct states.
"""

import collections
import hashlib
import json
import sys

import numpy as np

sys.path.insert(0, sys.argv[1])
from hqts.construction import clarke_wright  # noqa: E402

from hqts.io.instance import read_instance  # noqa: E402
from hqts.search.tabu import TabuEngine, TabuParams  # noqa: E402

path, n_it = sys.argv[2], int(sys.argv[3])
extra = json.loads(sys.argv[4]) if len(sys.argv) > 4 else {}
inst = read_instance(path)
init = clarke_wright(inst)
params = TabuParams(restart_after=10**9, trajectories=1, **extra)
eng = TabuEngine(inst, init, params, np.random.default_rng(1), max(inst.num_vehicles, len(init)))
eng.run(2000)
seen: dict[str, int] = {}
kinds: collections.Counter[str] = collections.Counter()
closing: collections.Counter[str] = collections.Counter()
lengths: collections.Counter[int] = collections.Counter()
prev, prevl = eng.state.routes.copy(), eng.state.rlen.copy()
for k in range(n_it):
    eng.run(1)
    routes, rlen = eng.state.routes, eng.state.rlen
    changed = [
        r
        for r in range(len(rlen))
        if rlen[r] != prevl[r]
        or not np.array_equal(routes[r, : rlen[r] + 2], prev[r, : prevl[r] + 2])
    ]
    kind = {1: "within", 2: "between"}.get(len(changed), str(len(changed)))
    kinds[kind] += 1
    h = hashlib.md5(routes.tobytes() + rlen.tobytes()).hexdigest()
    if h in seen and k - seen[h] <= 50:
        closing[kind] += 1
        lengths[k - seen[h]] += 1
    seen[h] = k
    prev, prevl = routes.copy(), rlen.copy()
print(
    path.split("/")[-1], dict(kinds), "returns", dict(closing),
    "cycle lengths", sorted(lengths.items())[:10], "distinct", len(seen),
)  # fmt: skip
