"""Shared fixtures: a tiny hand-made instance, the project's own generated instances, and
real Solomon instances with their .sol.

The pipeline tests take ``small`` (40 customers) and ``hundred`` (100 customers), each
parametrized over an instance made by the project's generator, which every checkout has,
and a Solomon one, which is skipped where ``../shared`` is absent.
"""

from __future__ import annotations

import os
from pathlib import Path

import pytest
from hypothesis import settings

from hqts.io import SolutionFile, read_instance, read_solution
from hqts.model.generator import demo_instance_path
from hqts.model.instance import Instance
from tests._paths import SOLOMON as SOLOMON_DIR

DATA = Path(__file__).parent / "data"


@pytest.fixture(scope="session")
def solomon_dir() -> Path:
    """The Solomon instance directory; skips the test when it is absent."""
    if not SOLOMON_DIR.is_dir() or not any(SOLOMON_DIR.glob("*.vrp")):
        pytest.skip(f"Solomon instances not found in {SOLOMON_DIR}")
    return SOLOMON_DIR


@pytest.fixture
def tiny_instance() -> Instance:
    """Five customers around a depot at the origin, capacity 10, three vehicles.

    Distances (DIMACS): every neighbour on the axes is 10 apart, the diagonal 0-5 is 14.1.
    ``[[1, 2, 3], [4, 5]]`` is feasible with distance 40 + 34.1 = 74.1 (customer 5 waits
    from 25 to 30); ``[5, 4]`` reaches customer 4 at 45 > due 40 (late by 5);
    ``[1, 2, 3, 4]`` carries 15 > 10 (overload 5).
    """
    return Instance(
        name="tiny",
        coords=[(0, 0), (0, 10), (10, 10), (10, 0), (-10, 0), (-10, -10)],
        demand=[0, 3, 4, 3, 5, 2],
        ready=[0, 0, 10, 20, 0, 30],
        due=[100, 50, 60, 80, 40, 90],
        service=[0, 5, 5, 5, 5, 5],
        capacity=10,
        num_vehicles=3,
    )


@pytest.fixture(scope="session")
def c101(solomon_dir: Path) -> Instance:
    """Solomon's C101 (DIMACS rounding)."""
    return read_instance(solomon_dir / "C101.vrp")


@pytest.fixture(scope="session")
def c101_solution(solomon_dir: Path, c101: Instance) -> SolutionFile:
    """The best-known solution of C101 (cost 827.3)."""
    return read_solution(solomon_dir / "C101.sol", c101)


@pytest.fixture(scope="session")
def r101(solomon_dir: Path) -> Instance:
    """Solomon's R101 (DIMACS rounding)."""
    return read_instance(solomon_dir / "R101.vrp")


@pytest.fixture(scope="session")
def r101_solution(solomon_dir: Path, r101: Instance) -> SolutionFile:
    """The best-known solution of R101 (cost 1637.7)."""
    return read_solution(solomon_dir / "R101.sol", r101)


@pytest.fixture(scope="session")
def r101_small(r101: Instance) -> Instance:
    """The depot and the first 40 customers of R101."""
    return r101.subset(list(range(1, 41)), name="R101-40")


@pytest.fixture(scope="session")
def demo() -> Instance:
    """The bundled demo instance (40 customers, made by ``hqts generate``)."""
    return read_instance(demo_instance_path())


@pytest.fixture(scope="session")
def gen100() -> Instance:
    """``tests/data/gen100.vrp``: ``hqts generate --customers 100 --kind random --windows tight
    --seed 100``. Its Clarke-Wright start has more routes (16) than vehicles (14)."""
    return read_instance(DATA / "gen100.vrp")


@pytest.fixture(scope="session")
def gen100_plan(gen100: Instance) -> SolutionFile:
    """The feasible plan the generator built gen100's windows around."""
    return read_solution(DATA / "gen100.sol", gen100)


@pytest.fixture(scope="session", params=["demo", "r101_small"])
def small(request: pytest.FixtureRequest) -> Instance:
    """A 40-customer instance: the demo, then R101's first 40 customers."""
    return request.getfixturevalue(request.param)


@pytest.fixture(scope="session", params=["gen100", "r101"])
def hundred(request: pytest.FixtureRequest) -> Instance:
    """A 100-customer instance: gen100, then R101."""
    return request.getfixturevalue(request.param)


@pytest.fixture(scope="session")
def hundred_plan(hundred: Instance, request: pytest.FixtureRequest) -> SolutionFile:
    """A feasible solution of ``hundred``: gen100's plan or R101's best-known solution."""
    name = "gen100_plan" if hundred.name.startswith("HQTS") else "r101_solution"
    return request.getfixturevalue(name)


# CI runs the property-based tests on a fixed sequence of examples, so that a red build
# always reproduces; on a developer machine they explore new examples every run.
settings.register_profile("ci", derandomize=True, print_blob=True)
if os.environ.get("CI"):
    settings.load_profile("ci")
