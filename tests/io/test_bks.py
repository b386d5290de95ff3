"""The best-known lookup and the gap: one behaviour for solve and bench (hqts.io.bks)."""

from __future__ import annotations

import math
import shutil
from pathlib import Path

import pytest

from hqts.check.evaluation import check_solution, round_cost
from hqts.io import read_instance, read_solution
from hqts.io.bks import find_bks, gap_pct
from tests.conftest import DATA


def _copy_without_cost(tmp_path: Path) -> Path:
    """gen100 and its plan, with the plan's Cost line removed."""
    vrp = tmp_path / "gen100.vrp"
    shutil.copy(DATA / "gen100.vrp", vrp)
    lines = (DATA / "gen100.sol").read_text().splitlines()
    (tmp_path / "gen100.sol").write_text(
        "\n".join(ln for ln in lines if not ln.lower().startswith("cost")) + "\n"
    )
    return vrp


def test_a_sol_without_cost_gives_the_checked_distance(tmp_path: Path) -> None:
    vrp = _copy_without_cost(tmp_path)
    inst = read_instance(vrp)
    plan = read_solution(tmp_path / "gen100.sol", inst)
    assert plan.cost is None
    expected = round_cost(inst, check_solution(inst, plan.routes).distance)
    # solve and bench both ask find_bks: before, solve got None here and bench the distance.
    assert find_bks(vrp) == pytest.approx(expected)
    assert find_bks(vrp) == pytest.approx(read_solution(DATA / "gen100.sol").cost)


def test_an_explicit_value_wins_and_bad_values_are_refused(tmp_path: Path) -> None:
    vrp = _copy_without_cost(tmp_path)
    assert find_bks(vrp, "1234.5") == 1234.5
    for bad in ("0", "-3", "nan", "inf"):
        with pytest.raises(Exception, match="finite number > 0"):
            find_bks(vrp, bad)


def test_gap_is_none_when_either_side_is_unknown() -> None:
    assert gap_pct(110.0, 100.0) == pytest.approx(10.0)
    assert gap_pct(None, 100.0) is None
    assert gap_pct(math.inf, 100.0) is None
    assert gap_pct(100.0, None) is None
    assert gap_pct(100.0, 0.0) is None
