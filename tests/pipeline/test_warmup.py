"""The warm-up on a cold numba cache: two processes share the first run's compile."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from hqts.pipeline import warmup as warmup_module

# Run in a fresh interpreter with an empty cache folder: what the main process compiled
# itself (cache misses) and what it loaded from the helper's cache entries (hits).
_CHILD = """
import json
from hqts.pipeline.warmup import tabu_kernel_cached, warmup
from hqts.search.kernels import evaluate_moves, tabu_iterations
cold = not tabu_kernel_cached()
warmup()
print(json.dumps({
    "cold": cold,
    "warm_after": tabu_kernel_cached(),
    "tabu_hits": sum(tabu_iterations.stats.cache_hits.values()),
    "tabu_misses": sum(tabu_iterations.stats.cache_misses.values()),
    # Specialisations in the on-disk cache (whichever process compiled them).
    "evaluate_specialisations": len(evaluate_moves._cache._cache_file._load_index()),
}))
"""


def _cold_warmup(tmp_path: Path, helper: str = "1") -> dict[str, object]:
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path / "nbcache"), "HQTS_WARMUP_HELPER": helper}
    out = subprocess.run(
        [sys.executable, "-c", _CHILD], env=env, capture_output=True, text=True, timeout=900
    )
    assert out.returncode == 0, out.stderr[-2000:]
    return json.loads(out.stdout.strip().splitlines()[-1])


@pytest.mark.skipif(warmup_module._cores() < 2, reason="the helper needs a second core")
def test_a_cold_warmup_loads_the_tabu_kernel_its_helper_compiled(tmp_path: Path) -> None:
    r = _cold_warmup(tmp_path, helper="1")
    assert r["cold"] and r["warm_after"]
    # The main process did not compile the tabu kernel: it loaded the helper's.
    assert r["tabu_hits"] >= 1 and r["tabu_misses"] == 0
    # One specialisation of the move evaluation: a literal argument (``False``) made two,
    # each a quarter of the compile (benchmarks/results/first-run/).
    assert r["evaluate_specialisations"] == 1


def test_no_helper_on_a_warm_cache(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(warmup_module, "tabu_kernel_cached", lambda: True)
    assert warmup_module._start_helper() is None


def test_no_helper_on_one_core(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(warmup_module, "tabu_kernel_cached", lambda: False)
    monkeypatch.setattr(warmup_module, "_cores", lambda: 1)
    assert warmup_module._start_helper() is None
