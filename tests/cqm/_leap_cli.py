"""What the Leap tests share: one ``hqts solve`` in this process, timed after the warm-up."""

from __future__ import annotations

import json
import time
from pathlib import Path
from typing import Any

import pytest

#: ``hqts solve`` options of a CQM run on Leap; the time limit follows.
LEAP = ["--router", "cqm", "--sampler", "leap", "--time-limit"]


def leap_config(monkeypatch: pytest.MonkeyPatch, tmp_path: Path, token: str) -> None:
    """An empty dwave config file and ``token`` in the environment, for this test only."""
    conf = tmp_path / "dwave.conf"
    conf.write_text("")
    monkeypatch.setenv("DWAVE_CONFIG_FILE", str(conf))
    monkeypatch.setenv("DWAVE_API_TOKEN", token)


def solve_cli(
    argv: list[str], out: Path, capsys: pytest.CaptureFixture[str]
) -> tuple[int, float, dict[str, Any], str]:
    """Exit code, wall seconds, the JSON written and the text printed of ``hqts solve``."""
    from hqts.cli import main
    from hqts.pipeline.warmup import warmup

    warmup()  # compiled kernels: the time limit below is then the whole command's
    t0 = time.perf_counter()
    code = main(["solve", *argv, "--quiet", "--json", str(out)])
    elapsed = time.perf_counter() - t0
    captured = capsys.readouterr()
    return code, elapsed, json.loads(out.read_text()), captured.out + captured.err
