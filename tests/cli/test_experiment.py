"""``hqts experiment`` options (issue #30, item 18)."""

from __future__ import annotations

from pathlib import Path

import pytest

from hqts.cli import main


@pytest.mark.parametrize(
    ("routers", "message"),
    [
        ("bogus", "bogus: unknown router 'bogus'; choose from classical, cqm, qubo, nl"),
        ("classical,cqm:nope", "cqm/nope: unknown formulation 'nope'; choose from tsptw-paper"),
        ("qubo:x", "a formulation is for the cqm router only"),
        ("cqm::anneal", "sampler 'anneal' does not go with the cqm router; choose from"),
    ],
)
def test_experiment_tsptw_names_the_unknown_router_and_the_valid_ones(
    routers: str, message: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    code = main(["experiment", "tsptw", "--routers", routers, "--out", str(tmp_path / "o")])
    err = capsys.readouterr().err.strip()
    assert code == 2 and len(err.splitlines()) == 1, err
    assert err.startswith("hqts: --routers: ") and message in err, err
    assert not (tmp_path / "o").exists()
