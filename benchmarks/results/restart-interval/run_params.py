"""One hqts run with ``TabuParams`` overrides; prints one JSON line (the restart-interval sweep).

Usage: ``python run_params.py INSTANCE SECONDS SEED '{"restart_after": 400}'``. The kernels
are loaded (``warmup``) before the clock starts; the gap is to the ``.sol`` beside the file.
"""

import json
import sys
import time
from pathlib import Path

from hqts.bks import find_bks
from hqts.cli.warmup import warmup
from hqts.stop import MaxRuntime

import hqts
from hqts.io import read_instance
from hqts.search.tabu import TabuParams

path, seconds, seed = sys.argv[1], float(sys.argv[2]), int(sys.argv[3])
overrides = json.loads(sys.argv[4])
inst = read_instance(path)
w0 = time.perf_counter()
warmup()
wu = time.perf_counter() - w0
t0 = time.perf_counter()
res = hqts.solve(inst, MaxRuntime(seconds), seed=seed, params=TabuParams(**overrides))
bks = find_bks(path)
gap = (res.distance / bks - 1) * 100 if bks else None
print(json.dumps(dict(
    inst=Path(path).stem, cfg=overrides, seed=seed, dist=res.distance, routes=len(res.routes),
    feasible=res.feasible, gap=gap, iters=res.iterations, restarts=None,
    wall=time.perf_counter() - t0, warmup=wu,
)), flush=True)  # fmt: skip
